/// @file solve_failure.cpp
/// @brief A solve's failure in words.

#include "engine/beam/solve_failure.hpp"

#include <fmt/format.h>

namespace cisim {

const char* failure_kind_name(SolveFailureKind kind) {
  switch (kind) {
    case SolveFailureKind::none: return "none";
    case SolveFailureKind::newton_failed: return "newton_failed";
    case SolveFailureKind::no_equilibrium: return "no_equilibrium";
    case SolveFailureKind::no_dynamic_step: return "no_dynamic_step";
    case SolveFailureKind::dynamic_budget: return "dynamic_budget";
    case SolveFailureKind::creep: return "creep";
    case SolveFailureKind::implausible_state: return "implausible_state";
    case SolveFailureKind::work_budget: return "work_budget";
  }
  return "none";
}

std::string describe(const SolveFailure& f) {
  switch (f.kind) {
    case SolveFailureKind::none: return {};
    case SolveFailureKind::newton_failed:
      return fmt::format("Newton failed at load factor {:.6g} after {} step cuts (last increment {:.3g}): {}",
                         f.load_factor, f.step_cuts, f.increment, f.last_attempt);
    case SolveFailureKind::no_equilibrium:
      return fmt::format("no equilibrium at load factor {:.6g} after {} step cuts (last increment {:.3g}): {}",
                         f.load_factor, f.step_cuts, f.increment, f.last_attempt);
    case SolveFailureKind::no_dynamic_step:
      return fmt::format("no dynamic step at load factor {:.6g}: time step cut to {:.3g} s without convergence: {}",
                         f.load_factor, f.time_step_s, f.last_attempt);
    case SolveFailureKind::dynamic_budget:
      return fmt::format(
          "{} time steps in {} dynamic episodes by load factor {:.6g} (at most {} a solve): the load is followed "
          "only in time steps this small; the last quasi-static attempt failed with: {}",
          f.dynamic_steps, f.dynamic_episodes, f.load_factor, f.dynamic_step_budget, f.last_attempt);
    case SolveFailureKind::creep:
      return fmt::format(
          "creep at load factor {:.6g}: the last {} load steps each advanced it less than 1/{} of the nominal "
          "increment {:.3g}, so the solver cannot follow the load; the last attempt that was cut failed with: {}",
          f.load_factor, f.creeping_steps, f.creep_cut, f.nominal_increment, f.last_attempt);
    case SolveFailureKind::implausible_state:
      if (!(f.imbalance == f.imbalance))
        return fmt::format("the state converged at load factor {:.6g} is not finite (a NaN or an infinity in its "
                           "positions or forces): no physical state, refused",
                           f.load_factor);
      if (f.energy)
        return fmt::format("the state converged at load factor {:.6g} holds {:.4g} mJ of elastic and kinetic energy "
                           "beyond the start's, more than {:.3g} times the {:.4g} mJ that the tool and the loads have put "
                           "in (the walls do no work, friction only takes): no push could make it, the state is refused",
                           f.load_factor, f.stored_energy_mJ, f.energy_limit, f.input_work_mJ);
      return fmt::format("the state converged at load factor {:.6g} is out of balance: the sum of its {} is {:.3g} "
                         "of its largest (limit {:.3g}): a force is miscounted, the state is refused",
                         f.load_factor, f.moment ? "moments" : "forces", f.imbalance, f.balance_limit);
    case SolveFailureKind::work_budget:
      return fmt::format(
          "work budget spent at load factor {:.6g}: {} Newton iterations over every attempt (at most {}: the scene's "
          "solver.newton_budget_per_step times its load steps, or newton_budget_min), so the solver cannot follow the load at a bounded "
          "cost; the last attempt that failed: {}",
          f.load_factor, f.newton_iterations, f.newton_budget, f.last_attempt.empty() ? "none" : f.last_attempt);
  }
  return {};
}

}  // namespace cisim
