/// @file test_plausibility.cpp
/// @brief Tests of engine/contact/plausibility: states that break the checks (not finite, forces
/// or moments out of balance, more energy held than put in) are named, a balanced one passes, and
/// the failure's words say so.

#include "engine/contact/plausibility.hpp"

#include <catch2/catch.hpp>

#include <limits>

using cisim::Implausibility;

namespace {

/// A balanced accepted state: the solver's own are balanced to about 1e-6.
cisim::ContactStepRecord balanced() {
  cisim::ContactStepRecord rec;
  rec.tip_position_mm = {1.0, 2.0, 3.0};
  rec.base_reaction_force_N = {-0.05, 0.0, 0.0};
  rec.wall_normal_force_N = 0.07;
  rec.force_balance = 2e-6;
  rec.moment_balance = 1e-6;
  rec.input_work_mJ = 0.4;     // the built-in insertion's states hold at most 0.74 of their work
  rec.stored_energy_mJ = 0.3;
  return rec;
}

}  // namespace

TEST_CASE("A balanced state passes, and one out of balance or not finite is named", "[contact][plausibility]") {
  const double limit = cisim::balance_limit(1e-6);
  CHECK(limit == cisim::kBalanceLimit);
  CHECK(cisim::balance_limit(1e-4) == Approx(1e-2));  // a looser Newton: a looser balance
  CHECK(cisim::implausible_state(balanced(), limit, 0.0) == Implausibility::none);
  auto rec = balanced();
  rec.force_balance = 2e-3;  // a miscounted force
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::force_imbalance);
  rec = balanced();
  rec.moment_balance = 0.5;
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::moment_imbalance);
  rec = balanced();
  rec.tip_position_mm.y() = std::numeric_limits<double>::quiet_NaN();  // a NaN no norm would show
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::non_finite);
  rec = balanced();
  rec.wall_normal_force_N = std::numeric_limits<double>::infinity();
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::non_finite);
}

TEST_CASE("An implausible state's failure says what was out of balance, and by how much", "[contact][plausibility]") {
  cisim::SolveFailure f{.kind = cisim::SolveFailureKind::implausible_state, .load_factor = 0.25, .imbalance = 0.03,
                        .balance_limit = 1e-3, .moment = false};
  CHECK(std::string(cisim::failure_kind_name(f.kind)) == "implausible_state");
  CHECK_THAT(cisim::describe(f), Catch::Contains("at load factor 0.25 is out of balance: the sum of its forces is "
                                                 "0.03 of its largest (limit 0.001)"));
  f.imbalance = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(cisim::describe(f), Catch::Contains("is not finite"));
}

TEST_CASE("A state holding more energy than the tool put in is refused, but not for the start's energy or round-off",
          "[contact][plausibility]") {
  const double limit = cisim::balance_limit(1e-6);
  auto rec = balanced();
  CHECK(cisim::energy_ratio(rec) == Approx(0.75));
  // A squeeze of 74.6 N under a push of a mN (issue 18): the state holds far more than was put in.
  rec.stored_energy_mJ = 2.0;
  CHECK(cisim::energy_ratio(rec) == Approx(5.0));
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::energy_excess);
  // Just over the limit, and just under it.
  rec.stored_energy_mJ = cisim::kEnergyLimit * rec.input_work_mJ * (1.0 + 1e-9);
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::energy_excess);
  rec.stored_energy_mJ = cisim::kEnergyLimit * rec.input_work_mJ * (1.0 - 1e-9);
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::none);
  // What a pre-curved array held straight in its tube at the start is not counted against the work.
  rec.initial_energy_mJ = 5.0;
  rec.stored_energy_mJ = 5.3;
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::none);
  // Before any work (the first, unloaded increments) only an excess above the floor counts.
  rec = balanced();
  rec.input_work_mJ = 0.0;
  rec.stored_energy_mJ = 1e-12;
  CHECK(cisim::implausible_state(rec, limit, 1e-9) == Implausibility::none);
  CHECK(cisim::implausible_state(rec, limit, 1e-13) == Implausibility::energy_excess);
  // One linearisation a step (an infinite balance limit) is checked for finiteness only.
  rec.stored_energy_mJ = 1.0;
  CHECK(cisim::implausible_state(rec, std::numeric_limits<double>::infinity(), 0.0) == Implausibility::none);
  rec.stored_energy_mJ = std::numeric_limits<double>::quiet_NaN();
  CHECK(cisim::implausible_state(rec, limit, 0.0) == Implausibility::non_finite);
}

TEST_CASE("An energy excess's failure says how much was held against how much was put in", "[contact][plausibility]") {
  const cisim::SolveFailure f{.kind = cisim::SolveFailureKind::implausible_state, .load_factor = 0.5,
                              .energy = true, .stored_energy_mJ = 2.0, .input_work_mJ = 0.4, .energy_limit = 1.5};
  CHECK_THAT(cisim::describe(f), Catch::Contains("at load factor 0.5 holds 2 mJ of elastic and kinetic energy beyond "
                                                 "the start's, more than 1.5 times the 0.4 mJ"));
}
