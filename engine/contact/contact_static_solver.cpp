/// @file contact_static_solver.cpp
/// @brief Load steps of the implant against rigid walls: Newton coupled with frictional contact.
/// The step, as its stages (load_stepping.hpp; the contact solve's own in contact_step.hpp).

#include "engine/contact/contact_static_solver.hpp"

#include "engine/contact/load_stepping.hpp"

namespace cisim {

ContactStaticResult solve_contact_static(const BeamModel& model, const LoadSpec& load, const SolverSpec& solver,
                                         const ContactSpec& contact_spec, const SurfaceIndex& wall,
                                         const StepObserver& observer, const MembraneGeometry* membrane,
                                         const GuideTube* guide) {
  using namespace contact_step;
  LoadStepping s(model, load, solver, contact_spec, wall, membrane, guide);
  while (s.load_factor < 1.0) {
    begin_attempt(s);                                // save the accepted state; pick the load (or the time step)
    advance_tool(s);                                 // predictor: the clamp moves, the implant with it
    const NewtonOutcome o = solve_equilibrium(s);    // Newton with contact: detect, linearise, Delassus, Coulomb
    if (spend_work_budget(s, o) == Next::stop) break;  // the solve's Newton budget spent: fail, typed, not crawl
    if (!o.converged) {                              // undo: a shorter step, a dynamic episode, or the failure
      if (cut_step(s, o) == Next::stop) break;
      continue;
    }
    if (keep_stable(s, o) == Next::retry) continue;  // unstable: bisect toward the loss, or follow the fall
    if (land_on_force_cap(s) == Next::retry) continue;  // past the tool's force limit: a shorter step
    const Next kept = accept_step(s, o);             // record the state (if plausible), its forces, velocities
    if (kept == Next::stop) break;                   // implausible: the solve fails, typed
    if (kept == Next::retry) continue;               // more energy than the work in: the step at half its length
    choose_next_increment(s, o);                     // grow, close in on a stability loss, or settle back
    if (!report(s, observer)) break;                 // the caller's rules: an insertion's outcome
    if (check_progress(s) == Next::stop) break;      // creep or the dynamic budget: go dynamic, or fail
  }
  return finish(s);
}

}  // namespace cisim
