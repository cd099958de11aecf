// Block-tridiagonal (6x6 blocks) factorisation and solve against block rows.
#include "kernels/block_tridiagonal.hpp"

#include "tests/support/block_tridiagonal_fixtures.hpp"

#include <benchmark/benchmark.h>

#include <random>

namespace {

using cisim::test::diagonally_dominant;

void BM_Factorize(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto a = diagonally_dominant(n);
  cisim::kernels::BlockTridiagonalFactor f;
  f.reserve(n);
  for (auto _ : state) {
    benchmark::DoNotOptimize(cisim::kernels::factorize(a, f));
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetComplexityN(n);
}

void BM_Solve(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto a = diagonally_dominant(n);
  cisim::kernels::BlockTridiagonalFactor f;
  cisim::kernels::factorize(a, f);
  std::vector<double> b(6 * n, 1.0);
  for (auto _ : state) {
    cisim::kernels::solve_in_place(f, b.data());
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetComplexityN(n);
}

}  // namespace

BENCHMARK(BM_Factorize)->Name("block_tridiagonal/factorize")->RangeMultiplier(4)->Range(8, 512)->Complexity(benchmark::oN);
BENCHMARK(BM_Solve)->Name("block_tridiagonal/solve")->RangeMultiplier(4)->Range(8, 512)->Complexity(benchmark::oN);
