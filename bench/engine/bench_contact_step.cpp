// One quasi-static contact step against the number of contacts and the beam size: a rod wrapped
// round a post (every collision point in contact, all sliding), pulled back 1 mm in 10 load
// steps against a tip load, mu = 0.3. Reported per load step, with the contacts it carried.
// The ridge capstan: the same rod in the V-shaped channel of a waisted post (faces 10 deg off the
// radial direction), so every collision point presses two faces along a ridge of vertices.
#include "engine/contact/contact_static_solver.hpp"
#include "tests/support/capstan_scene.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

namespace {

void solve_capstan(benchmark::State& state, double channel_slope_deg) {
  const cisim::test::CapstanScene c = cisim::test::capstan_scene(0.024, 0.3, static_cast<int>(state.range(0)),
                                                                 channel_slope_deg * std::numbers::pi / 180.0);
  double contacts = 0, newton = 0, sweeps = 0, steps = 0, law_error = 0;
  for (auto _ : state) {
    const auto r = cisim::solve_contact_static(c.model, c.load, cisim::SolverSpec{}, c.contact, c.wall);
    if (!r.converged) state.SkipWithError(cisim::describe(r.failure).c_str());
    contacts = r.steps.back().contacts;
    newton = sweeps = 0;
    for (const auto& s : r.steps) {
      newton += s.newton_iterations;
      sweeps += s.contact_iterations;
    }
    steps = static_cast<double>(r.steps.size());
    // Against the capstan law with the channel's friction mu / cos(slope) (capstan_scene.hpp).
    const Eigen::Vector3d tip = r.steps.back().tip_position_mm;
    const double tip_angle = std::atan2(tip.y(), tip.x()), delta = 0.5 * std::numbers::pi - tip_angle;
    const double mu = c.contact.friction / std::cos(channel_slope_deg * std::numbers::pi / 180.0);
    const double law = (std::cos(delta) + mu * std::sin(delta)) * std::exp(mu * tip_angle);
    law_error = -r.steps.back().base_reaction_force_N.y() / c.tip_load_N / law - 1.0;
    benchmark::DoNotOptimize(r.final_state.position_mm.data());
  }
  state.counters["law_error"] = law_error;
  state.counters["contacts"] = contacts;
  state.counters["newton_per_step"] = newton / steps;
  state.counters["sweeps_per_step"] = sweeps / steps;
  state.counters["steps"] = steps;
}

void BM_ContactStep(benchmark::State& state) { solve_capstan(state, 0.0); }
void BM_RidgeCapstan(benchmark::State& state) { solve_capstan(state, 10.0); }

}  // namespace

// Time per iteration is the whole 10-step solve; divide by 10 for one step.
BENCHMARK(BM_ContactStep)->Name("contact_step/capstan_10_steps")->Arg(10)->Arg(20)->Arg(40)->Arg(80)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RidgeCapstan)->Name("contact_step/ridge_capstan_10_steps")->Arg(10)->Arg(20)->Arg(40)->Arg(80)
    ->Unit(benchmark::kMillisecond);
