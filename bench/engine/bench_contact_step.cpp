// One quasi-static contact step against the number of contacts and the beam size: a rod wrapped
// round a post (every collision point in contact, all sliding), pulled back 1 mm in 10 load
// steps against a tip load, mu = 0.3. Reported per load step, with the contacts it carried.
#include "engine/contact/contact_static_solver.hpp"
#include "tests/support/test_meshes.hpp"

#include <benchmark/benchmark.h>

#include <numbers>

namespace {

void BM_ContactStep(benchmark::State& state) {
  const int elements = static_cast<int>(state.range(0));
  const double post_radius = 5.0, d = 0.1, rho = post_radius + 0.5 * d, theta = 0.5 * std::numbers::pi;
  const cisim::SurfaceIndex wall(cisim::test::cylinder_mesh(post_radius, -2, 2, 720, 4, false, 2));
  cisim::ImplantSpec implant;
  implant.elements = elements;
  implant.sections.push_back({rho * theta, d, d, 100.0, 0.3, 1100.0, Eigen::Vector3d(0, 0, 1.0 / rho)});
  cisim::BaseSpec base;
  base.position_mm = {rho, 0, 0};
  base.axis = {0, 1, 0};
  base.normal = {-1, 0, 0};
  const cisim::BeamModel model = cisim::build_beam_model(implant, base);
  cisim::LoadSpec load;
  load.tip_force_N = {-0.024 * 100.0 * std::numbers::pi * d * d / 4.0, 0, 0};
  load.base_displacement_mm = {0, -1.0, 0};
  load.steps = 10;
  cisim::ContactSpec contact;
  contact.friction = 0.3;
  double contacts = 0, newton = 0, sweeps = 0, steps = 0;
  for (auto _ : state) {
    const auto r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, contact, wall);
    if (!r.converged) state.SkipWithError(r.failure_reason.c_str());
    contacts = r.steps.back().contacts;
    newton = sweeps = 0;
    for (const auto& s : r.steps) {
      newton += s.newton_iterations;
      sweeps += s.contact_iterations;
    }
    steps = static_cast<double>(r.steps.size());
    benchmark::DoNotOptimize(r.final_state.position_mm.data());
  }
  state.counters["contacts"] = contacts;
  state.counters["newton_per_step"] = newton / steps;
  state.counters["sweeps_per_step"] = sweeps / steps;
  state.counters["steps"] = steps;
}

}  // namespace

// Time per iteration is the whole 10-step solve; divide by 10 for one step.
BENCHMARK(BM_ContactStep)->Name("contact_step/capstan_10_steps")->Arg(10)->Arg(20)->Arg(40)->Arg(80)
    ->Unit(benchmark::kMillisecond);
