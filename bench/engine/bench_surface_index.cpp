// Surface index: closest-point queries per second against mesh size (1k to 1M triangles), the
// Embree BVH against the brute-force SIMD scan, on one and two threads; and the build time.
// The mesh is a cochlea-scale torus (major radius 4 mm, tube radius 1 mm, a little wavy), the
// queries lie inside the tube 0.05-0.6 mm from its wall, the search radius is 0.5 mm.
#include "engine/geometry/surface_index.hpp"
#include "kernels/closest_point_triangle.hpp"

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <vector>

namespace {

constexpr double kMajorRadiusMm = 4.0;
constexpr double kTubeRadiusMm = 1.0;
constexpr double kSearchRadiusMm = 0.5;

/// Tube radius at (u, v): a small ripple so that the surface is not a surface of revolution.
double tube_radius(double u, double v) { return kTubeRadiusMm * (1.0 + 0.05 * std::sin(5.0 * u) * std::sin(3.0 * v)); }

/// Point of the torus at (u, v) (u around the big circle, v around the tube).
Eigen::Vector3d torus_point(double u, double v, double r) {
  return {(kMajorRadiusMm + r * std::cos(v)) * std::cos(u), (kMajorRadiusMm + r * std::cos(v)) * std::sin(u), r * std::sin(v)};
}

/// A closed torus of about `triangles` triangles (2 nu nv with nu = 2 nv), wound inward.
cisim::TriangleMesh torus(int triangles) {
  const int nv = std::max(3, static_cast<int>(std::lround(std::sqrt(triangles / 4.0))));
  const int nu = std::max(3, static_cast<int>(std::lround(triangles / (2.0 * nv))));
  cisim::TriangleMesh m;
  m.name = "torus";
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2.0 * std::numbers::pi * i / nu, v = 2.0 * std::numbers::pi * j / nv;
      m.vertices_mm.push_back(torus_point(u, v, tube_radius(u, v)));
    }
  const auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      m.triangles.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  return m;
}

/// One index per mesh size, built once and shared by the query benchmarks.
const cisim::SurfaceIndex& index_for(int triangles) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<cisim::SurfaceIndex>> cache;
  const std::lock_guard lock(mutex);
  auto& slot = cache[triangles];
  if (!slot) slot = std::make_unique<cisim::SurfaceIndex>(torus(triangles));
  return *slot;
}

/// Collision-point-like queries: inside the tube, 0.05-0.6 mm from the wall (seeded).
std::vector<Eigen::Vector3d> queries(int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), depth(0.05, 0.6);
  std::vector<Eigen::Vector3d> q(n);
  for (auto& p : q) {
    const double u = angle(rng), v = angle(rng);
    p = torus_point(u, v, tube_radius(u, v) - depth(rng));
  }
  return q;
}

/// Queries per iteration: enough work per iteration for both methods, at most 4096.
int batch_for(int triangles, bool brute) {
  return brute ? std::clamp(40'000'000 / triangles, 16, 4096) : 4096;
}

template <bool Brute>
void BM_SurfaceQuery(benchmark::State& state) {
  const int triangles = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const cisim::SurfaceIndex& index = index_for(triangles);
  const auto q = queries(batch_for(triangles, Brute));
  std::vector<cisim::SurfaceHit> hits(q.size());
  tbb::task_arena arena(threads);
  for (auto _ : state) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i)
          hits[i] = Brute ? index.closest_point_brute_force(q[i], kSearchRadiusMm) : index.closest_point(q[i], kSearchRadiusMm);
      });
    });
    benchmark::DoNotOptimize(hits.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(q.size()));
  int found = 0;
  for (const auto& h : hits) found += h.found;
  state.counters["triangles"] = index.mesh().triangle_count();
  state.counters["found_pct"] = 100.0 * found / static_cast<double>(q.size());
  state.counters["threads"] = threads;
}

void BM_SurfaceBuild(benchmark::State& state) {
  const cisim::TriangleMesh mesh = torus(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    cisim::SurfaceIndex index(mesh);  // the copy of the mesh is part of the cost a caller pays
    benchmark::DoNotOptimize(&index);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(mesh.triangles.size()));
  state.counters["triangles"] = mesh.triangle_count();
}

/// The closest-point kernel alone: one point against the 4k-triangle torus, scalar or SIMD.
template <bool Simd>
void BM_SurfaceKernel(benchmark::State& state) {
  const cisim::TriangleMesh mesh = torus(4096);
  const int n = mesh.triangle_count();
  std::vector<double> v[3][3];
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) v[k][j].push_back(mesh.vertices_mm[t[k]][j]);
  cisim::kernels::TrianglesView view;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j) view.v[k][j] = v[k][j].data();
  std::vector<double> d2(n);
  std::vector<std::uint8_t> region(n);
  const Eigen::Vector3d p = queries(1)[0];
  for (auto _ : state) {
    if constexpr (Simd) {
      cisim::kernels::closest_points_to_point_simd(n, p.data(), view, {nullptr, nullptr, nullptr, d2.data(), region.data()});
    } else {
      for (int i = 0; i < n; ++i) {
        const double a[3] = {v[0][0][i], v[0][1][i], v[0][2][i]}, b[3] = {v[1][0][i], v[1][1][i], v[1][2][i]},
                     c[3] = {v[2][0][i], v[2][1][i], v[2][2][i]};
        const auto r = cisim::kernels::closest_point_triangle(p.data(), a, b, c);
        d2[i] = r.squared_distance;
        region[i] = static_cast<std::uint8_t>(r.region);
      }
    }
    benchmark::DoNotOptimize(d2.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}

/// Best of the repetitions: on a shared 2-core VM, interference only ever adds time.
double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

}  // namespace

BENCHMARK(BM_SurfaceKernel<false>)->Name("SurfaceKernel/closest_point_triangle/scalar")->ComputeStatistics("min", min_of);
BENCHMARK(BM_SurfaceKernel<true>)->Name("SurfaceKernel/closest_point_triangle/simd")->ComputeStatistics("min", min_of);
BENCHMARK(BM_SurfaceBuild)->Name("SurfaceIndex/build")->Arg(1'000)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)
    ->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK(BM_SurfaceQuery<false>)->Name("SurfaceIndex/query_bvh")
    ->ArgsProduct({{1'000, 10'000, 100'000, 1'000'000}, {1, 2}})->ArgNames({"tris", "threads"})
    ->Unit(benchmark::kMicrosecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK(BM_SurfaceQuery<true>)->Name("SurfaceIndex/query_brute")
    ->ArgsProduct({{1'000, 10'000, 100'000}, {1, 2}})->ArgNames({"tris", "threads"})
    ->Unit(benchmark::kMicrosecond)->UseRealTime()->ComputeStatistics("min", min_of);
