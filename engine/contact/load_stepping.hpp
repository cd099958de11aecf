#pragma once
/// @file load_stepping.hpp
/// @brief The stages of one load step (internal to engine/contact): the run's stepping state and
/// one function per stage. `solve_contact_static` (contact_static_solver.cpp) calls them in order.

#include "engine/contact/contact_step.hpp"
#include "engine/contact/energy_ledger.hpp"

#include "engine/beam/beam_workspace.hpp"
#include "engine/beam/inertia.hpp"

#include <chrono>
#include <string>
#include <vector>

namespace cisim::contact_step {

/// What a stage tells the step loop: go on to the next stage, try the step again, or stop.
enum class Next { proceed, retry, stop };

/// One solve's stepping state: the read-only scene, the run's preallocated workspaces, and where
/// the load (or time) stepping stands.
struct LoadStepping {
  std::chrono::steady_clock::time_point start;  ///< the solve's, for its wall time
  const LoadSpec& load;
  const SolverSpec& solver;
  BeamWorkspace ws;
  ContactWorkspace cw;
  StepContext ctx;
  ContactStaticResult result;
  std::chrono::steady_clock::time_point attempt_start;

  double nominal_increment;
  double increment;
  double load_factor = 0.0;
  double target = 0.0;         ///< the load factor this attempt aims at
  double accepted_increment = 0.0;
  int cuts = 0;
  int creeping = 0;            ///< consecutive accepted steps below nominal_increment / kCreepCut
  std::string last_failure;    ///< why the last attempt that was cut failed
  long long queries_made0 = 0, queries_skipped0 = 0, membrane_made0 = 0, membrane_skipped0 = 0;

  // Dynamic episodes: the implant's inertia, its velocities and the current time step.
  NodalInertia inertia;
  std::vector<double> velocity;
  TimeStep time_step;
  double longest_step_s;
  double feed_speed_mm_s;
  bool dynamic = false;
  bool settled = false;        ///< the accepted time step ends its episode
  double episode_time_s = 0.0;
  int episode_steps = 0;
  double episode_start = 0.0;  ///< load factor where the episode began
  double episode_end = -1.0;   ///< load factor where the last episode settled
  double settle_time_s;        ///< slow this long to count as settled
  int dynamic_step_budget;
  long long newton_budget;     ///< Newton iterations the whole solve may spend (every attempt's)
  double balance_limit;        ///< an accepted state out of balance beyond this is refused (plausibility.hpp)
  double unstable_at = -1.0;   ///< while locating a loss of stability: the lowest unstable load factor found
  double overshoot_at = -1.0;  ///< while landing on the tool's force cap: the lowest load factor found past it
  EnergyLedger ledger;         ///< work in against energy held (energy_ledger.hpp)
  double energy_floor_mJ = 0.0;  ///< energies below this are round-off (plausibility.hpp)

  LoadStepping(const BeamModel& model, const LoadSpec& load, const SolverSpec& solver, const ContactSpec& contact_spec,
               const SurfaceIndex& wall, const MembraneGeometry* membrane, const GuideTube* guide);
};

/// Saves the accepted state and picks the attempt's load factor (in a time step, the tool's move).
void begin_attempt(LoadStepping& s);
/// The predictor: the clamp moves to its new place and the implant with it (or at its velocities).
void advance_tool(LoadStepping& s);
/// Newton coupled with the contact solve at the attempt's load (and inertia, in a time step).
NewtonOutcome solve_equilibrium(LoadStepping& s);
/// A failed attempt: undo it, then a shorter step, a dynamic episode, or the solve's failure.
Next cut_step(LoadStepping& s, const NewtonOutcome& o);
/// An unstable equilibrium is not kept: again without exact steps, bisect toward the loss, or
/// record it and follow the fall dynamically.
Next keep_stable(LoadStepping& s, const NewtonOutcome& o);
/// Counts the attempt's Newton iterations; past the solve's budget, undoes it and ends the solve
/// as failed (work_budget): a deterministic bound on a run's time, whatever its path.
Next spend_work_budget(LoadStepping& s, const NewtonOutcome& o);
/// A step whose tool force overshoots the load's cap by more than kToolForceCapTolerance is cut
/// in half (retry), down to kCapBisections of the nominal increment: the run lands on its force
/// limit instead of far past it.
Next land_on_force_cap(LoadStepping& s);
/// Accepts the attempt: its record, its contact forces, and in a time step the velocities; stops
/// the solve when the state is implausible (plausibility.hpp: not finite, or out of balance).
Next accept_step(LoadStepping& s, const NewtonOutcome& o);
/// The next increment: grow, close in on a stability loss, or settle back to equilibrium steps.
void choose_next_increment(LoadStepping& s, const NewtonOutcome& o);
/// Hands the accepted step to the caller's observer; false when it stops the solve.
bool report(LoadStepping& s, const StepObserver& observer);
/// Creep, or the dynamic budget spent: go dynamic, or end the solve as failed.
Next check_progress(LoadStepping& s);
/// The solve's result, once the stepping has ended.
ContactStaticResult finish(LoadStepping& s);

}  // namespace cisim::contact_step
