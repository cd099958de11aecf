// Beam element kernels: SIMD against the scalar reference, forces alone and with tangents.
#include "bench/bench_chain.hpp"
#include "kernels/beam_element.hpp"

#include <benchmark/benchmark.h>

namespace {

template <bool Simd, bool Tangent>
void BM_BeamElements(benchmark::State& state) {
  cisim::bench::BentChain chain(static_cast<int>(state.range(0)));
  const auto sections = cisim::sections_view(chain.model.elements);
  const auto out = chain.out(Tangent);
  const int n = chain.model.elements.count();
  for (auto _ : state) {
    if constexpr (Simd) {
      cisim::kernels::beam_elements_simd(n, chain.nodes(), sections, out);
    } else {
      cisim::kernels::beam_elements_scalar(n, chain.nodes(), sections, out);
    }
    benchmark::DoNotOptimize(chain.force.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["lanes"] = Simd ? cisim::kernels::simd_lane_count() : 1;
}

}  // namespace

BENCHMARK(BM_BeamElements<false, false>)->Name("beam_force/scalar")->Arg(256);
BENCHMARK(BM_BeamElements<true, false>)->Name("beam_force/simd")->Arg(256);
BENCHMARK(BM_BeamElements<false, true>)->Name("beam_force_tangent/scalar")->Arg(256);
BENCHMARK(BM_BeamElements<true, true>)->Name("beam_force_tangent/simd")->Arg(256);
