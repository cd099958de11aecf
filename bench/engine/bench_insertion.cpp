// One whole insertion on one core, through the same path as `cisim run` (the geometry built once,
// the membrane with it when the scene has one): the built-in insertion (theta = 0, mu = 0.25, to
// 20 mm, through the tool's guide: complete, the calibrated 10 MPa array of the README's "The
// built-in array"), the same without its membrane (which it does not touch: the membrane's cost),
// frictionless to 9 mm, and to 4 mm (before the tip meets a wall: the cost of the free push); and
// SOFA BeamAdapter's scene (studies/scenes/, the shared real wall) at mu = 0 and 0.3, both complete
// to 20 mm; and the built-in insertion at 100 and 200 elements. Reported per insertion, with
// increments, ms per increment, the solver work, and the split between equilibrium and dynamic
// increments (count and wall time).
#include "engine/geometry/cochlea.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/insertion/insertion.hpp"
#include "engine/insertion/scene_geometry.hpp"
#include "engine/scene/scene.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <regex>
#include <string>

namespace {

std::string with(std::string text, const std::string& key, const std::string& value) {
  return std::regex_replace(text, std::regex("\n" + key + " = [^\n]*"), "\n" + key + " = " + value);
}

void run(benchmark::State& state, const cisim::BeamScene& scene) {
  const cisim::SceneGeometry geometry = cisim::build_scene_geometry(scene);  // shared by every run
  double increments = 0, newton = 0, sweeps = 0, depth = 0, ms_per_increment = 0;
  double quasi_static = 0, dynamic = 0, dynamic_ms = 0, losses = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const cisim::InsertionResult r =
        cisim::run_insertion(scene, geometry.cochlea, geometry.wall, false, geometry.membrane.get());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ms_per_increment = ms / static_cast<double>(std::max<std::size_t>(1, r.increments.size()));
    if (r.status == cisim::InsertionStatus::failed) state.SkipWithError(r.reason.c_str());
    increments = static_cast<double>(r.increments.size());
    depth = r.depth_mm;
    quasi_static = r.solve.quasi_static_steps;
    dynamic = r.solve.dynamic_steps;
    dynamic_ms = r.solve.dynamic_time_ms;
    losses = static_cast<double>(r.solve.stability_losses.size());
    newton = sweeps = 0;
    for (const auto& i : r.increments) {
      newton += i.newton_iterations;
      sweeps += i.contact_iterations;
    }
    benchmark::DoNotOptimize(r.peak_insertion_force_N);
  }
  state.counters["increments"] = increments;
  state.counters["depth_mm"] = depth;
  state.counters["newton"] = newton;
  state.counters["pgs_sweeps"] = sweeps;
  state.counters["ms_per_increment"] = ms_per_increment;  // of the last run
  state.counters["quasi_static_increments"] = quasi_static;
  state.counters["dynamic_increments"] = dynamic;
  state.counters["dynamic_ms"] = dynamic_ms;              // wall time in dynamic steps, of the last run
  state.counters["stability_losses"] = losses;
}

void run(benchmark::State& state, const std::string& text) { run(state, cisim::parse_scene_text(text, "bench")); }

void BM_DefaultInsertion(benchmark::State& state) { run(state, cisim::default_insertion_toml()); }

/// The built-in insertion with `[membrane] enabled = false`: no membrane index, shell or queries.
void BM_DefaultWithoutMembrane(benchmark::State& state) {
  run(state, with(cisim::default_insertion_toml(), "enabled", "false"));
}

/// SOFA's scene as shipped, with its friction replaced; skipped without ../shared.
void BM_SofaScene(benchmark::State& state, double friction) {
  cisim::BeamScene scene;
  try {
    scene = cisim::parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/sofa_beamadapter_scene.toml");
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    for (auto _ : state) {
    }
    return;
  }
  scene.contact.friction = friction;
  run(state, scene);
}

/// The built-in insertion with `elements` beam elements (the default has 50): the contact solve's
/// growth with the resolution (200 elements take the banded Newton step, coulomb_newton_banded.cpp).
void BM_DefaultWithElements(benchmark::State& state) {
  run(state, with(cisim::default_insertion_toml(), "elements", std::to_string(state.range(0))));
}

void BM_FrictionlessTo9mm(benchmark::State& state) {
  run(state, with(with(cisim::default_insertion_toml(), "friction", "0.0"), "target_depth_mm", "9.0"));
}

void BM_FreePushTo4mm(benchmark::State& state) {
  run(state, with(cisim::default_insertion_toml(), "target_depth_mm", "4.0"));
}

}  // namespace

BENCHMARK(BM_DefaultInsertion)->Name("insertion/default_mu0.25")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_DefaultWithoutMembrane)->Name("insertion/default_mu0.25_no_membrane")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_DefaultWithElements)->Name("insertion/default_elements")->Arg(100)->Arg(200)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FrictionlessTo9mm)->Name("insertion/mu0_to_9mm_complete")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreePushTo4mm)->Name("insertion/free_push_to_4mm")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SofaScene, mu0, 0.0)->Name("insertion/sofa_scene_mu0")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_SofaScene, mu03, 0.3)->Name("insertion/sofa_scene_mu0.3")->Unit(benchmark::kMillisecond)->Iterations(1);
