#pragma once
/// @file solve_failure.hpp
/// @brief Why a solve ended before its last load step: a kind and its numbers. The words are made
/// where it is printed (describe), so that a study can count failures by kind.

#include <string>

namespace cisim {

/// The ways a static or contact solve fails.
enum class SolveFailureKind : int {
  none = 0,
  newton_failed,    ///< the free beam's Newton: no step converged after the step cuts
  no_equilibrium,   ///< against the walls: no equilibrium after the step cuts (dynamics off)
  no_dynamic_step,  ///< a time step cut to its floor without convergence
  dynamic_budget,   ///< the load followed only in ever more time steps: the solve's budget spent
  creep,            ///< accepted steps each far below the nominal increment, for too long
  implausible_state,  ///< a converged state that no push could make: not finite, out of balance, or
                      ///< holding more energy than was put in
  work_budget,        ///< the solve's Newton iterations (every attempt's) passed its budget
};

/// The last kind, for range checks and listings.
inline constexpr SolveFailureKind kLastSolveFailureKind = SolveFailureKind::work_budget;

/// The kind's name in the output ("no_equilibrium"; "none" when the solve converged).
const char* failure_kind_name(SolveFailureKind kind);

/// A solve's failure and the numbers that say where and how.
struct SolveFailure {
  SolveFailureKind kind = SolveFailureKind::none;
  double load_factor = 0.0;        ///< the load factor of the last attempt (0..1)
  int step_cuts = 0;               ///< newton_failed, no_equilibrium: halvings of the increment
  double increment = 0.0;          ///< ... and the last increment tried (load factor)
  double time_step_s = 0.0;        ///< no_dynamic_step: the step it was cut to
  int dynamic_steps = 0;           ///< dynamic_budget: time steps taken
  int dynamic_episodes = 0;        ///< ... in this many episodes
  int dynamic_step_budget = 0;     ///< ... of at most this many
  int creeping_steps = 0;          ///< creep: accepted steps in a row below ...
  int creep_cut = 0;               ///< ... the nominal increment divided by this
  double nominal_increment = 0.0;  ///< creep: the scene's increment (load factor)
  double imbalance = 0.0;          ///< implausible_state: the balance found (NaN: not finite) ...
  double balance_limit = 0.0;      ///< ... against this limit
  bool moment = false;             ///< ... of the moments (else of the forces)
  bool energy = false;             ///< implausible_state: more energy held than put in (below) ...
  double stored_energy_mJ = 0.0;   ///< ... held beyond the start's, N mm ...
  double input_work_mJ = 0.0;      ///< ... against the work put in ...
  double energy_limit = 0.0;       ///< ... times at most this
  long long newton_iterations = 0; ///< work_budget: Newton iterations spent, every attempt's ...
  long long newton_budget = 0;     ///< ... of at most this many
  std::string last_attempt;        ///< why the last Newton attempt failed (the iterate's words)

  bool failed() const { return kind != SolveFailureKind::none; }
};

/// The failure in words, with its numbers ("no equilibrium at load factor 0.48 after 12 step cuts
/// ..."); empty when the solve converged.
std::string describe(const SolveFailure& failure);

}  // namespace cisim
