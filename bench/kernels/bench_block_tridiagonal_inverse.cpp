// Translational blocks of a block-tridiagonal inverse between k selected rows (what the Delassus
// operator of k/2 contacts needs), against the naive 3k full solves, one per translational column.
#include "kernels/block_tridiagonal_inverse.hpp"

#include "tests/support/block_tridiagonal_fixtures.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

namespace {

using cisim::test::diagonally_dominant;

/// k selected rows (k even, k <= n) as k/2 contacts on segments (s, s+1) spread evenly along the beam.
std::vector<int> contact_rows(int n, int k) {
  const int contacts = k / 2;
  std::vector<int> rows;
  for (int j = 0; j < contacts; ++j) {
    const int s = static_cast<int>(static_cast<long>(j) * n / contacts);
    rows.push_back(s);
    rows.push_back(s + 1);
  }
  return rows;
}

/// The (n, k) pairs benchmarked: k <= n.
void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {32, 64, 128, 256})
    for (int k : {2, 10, 40, 100, 200, 400})
      if (k <= n) b->Args({n, k});
}

void BM_InverseBlocks(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int k = static_cast<int>(state.range(1));
  cisim::kernels::BlockTridiagonalFactor f;
  cisim::kernels::factorize(diagonally_dominant(n), f);
  const std::vector<int> rows = contact_rows(n, k);
  cisim::kernels::InverseBlocksWorkspace ws;
  ws.reserve(k);
  std::vector<double> out(9 * k * k);
  for (auto _ : state) {
    cisim::kernels::translational_inverse_blocks(f, rows, ws, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

void BM_NaiveSolves(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int k = static_cast<int>(state.range(1));
  cisim::kernels::BlockTridiagonalFactor f;
  cisim::kernels::factorize(diagonally_dominant(n), f);
  const std::vector<int> rows = contact_rows(n, k);
  std::vector<double> column(6 * n);
  std::vector<double> out(9 * k * k);
  for (auto _ : state) {
    // One full solve per translational column of each selected row, then gather the 3x3 blocks.
    for (int b = 0; b < k; ++b)
      for (int c = 0; c < 3; ++c) {
        std::fill(column.begin(), column.end(), 0.0);
        column[6 * rows[b] + c] = 1.0;
        cisim::kernels::solve_in_place(f, column.data());
        for (int a = 0; a < k; ++a)
          for (int r = 0; r < 3; ++r) out[9 * (a * k + b) + 3 * r + c] = column[6 * rows[a] + r];
      }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

}  // namespace

BENCHMARK(BM_InverseBlocks)
    ->Name("BlockTridiagonalInverse/translational_blocks")
    ->ArgNames({"n", "k"})
    ->Apply(sizes)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NaiveSolves)
    ->Name("BlockTridiagonalInverse/naive_3k_solves")
    ->ArgNames({"n", "k"})
    ->Apply(sizes)
    ->Unit(benchmark::kMicrosecond);
