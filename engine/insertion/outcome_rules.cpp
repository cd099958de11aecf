/// @file outcome_rules.cpp
/// @brief How an insertion ends: the stop rules after each increment, the outcome at the target
/// depth, and the reading of a solve that failed.

#include "engine/insertion/insertion_run.hpp"

#include <fmt/format.h>

#include <limits>

namespace cisim::insertion_run {
namespace {

/// The longest last stretch of tool advance X (mm) over which the tip moved less than
/// `fraction` X; 0 if there is none of at least 1 um (shorter ones are too short to judge: the
/// cut increments before a failure are that small).
double trailing_stall_mm(const std::vector<InsertionIncrement>& increments, double fraction) {
  constexpr double shortest_mm = 1e-3;
  if (increments.size() < 2) return 0.0;
  const InsertionIncrement& last = increments.back();
  double stalled = 0.0;
  for (std::size_t k = increments.size() - 1; k-- > 0;) {
    const double tool = last.depth_mm - increments[k].depth_mm;
    if (tool >= shortest_mm && (last.tip_position_mm - increments[k].tip_position_mm).norm() < fraction * tool)
      stalled = tool;
  }
  return stalled;
}

}  // namespace

void apply_stop_rules(const InsertionModel& model, InsertionState& state, const AcceptedStep&) {
  const InsertionSpec& spec = model.spec;
  if (!spec.stop_rules) return;  // no rule stops the run early: it goes to its depth or fails
  const InsertionIncrement& inc = state.result.increments.back();
  const double d = inc.depth_mm;
  const MembraneSpec& ms = model.scene.membrane;
  const bool membrane = model.membrane != nullptr;
  if (membrane && inc.membrane_max_contact_force_N > ms.rupture_force_N) {
    decide(state, InsertionStatus::membrane_rupture,
           fmt::format("a membrane contact carries {:.3f} mN (rupture at {:.3f} mN)",
                       1e3 * inc.membrane_max_contact_force_N, 1e3 * ms.rupture_force_N), d);
  } else if (membrane && ms.rupture_stress_MPa > 0.0 && inc.membrane_max_stress_MPa > ms.rupture_stress_MPa) {
    decide(state, InsertionStatus::membrane_rupture,
           fmt::format("the membrane's von Mises stress reached {:.3f} kPa (rupture at {:.3f} kPa)",
                       1e3 * inc.membrane_max_stress_MPa, 1e3 * ms.rupture_stress_MPa), d);
  } else if (membrane && ms.rupture_deflection_mm > 0.0 && inc.membrane_max_deflection_mm > ms.rupture_deflection_mm) {
    decide(state, InsertionStatus::membrane_rupture,
           fmt::format("the membrane deflected {:.1f} um (rupture at {:.1f} um: the implant has gone through it)",
                       1e3 * inc.membrane_max_deflection_mm, 1e3 * ms.rupture_deflection_mm), d);
  } else if (inc.tip_turn_deg > spec.fold_angle_deg) {
    decide(state, InsertionStatus::fold_over,
           fmt::format("the tip turned back by {:.1f} deg within its last {:.2f} mm (limit {:.1f} deg)",
                       inc.tip_turn_deg, spec.fold_length_mm, spec.fold_angle_deg), d);
  } else if (inc.outside_deflection_mm > spec.buckle_deflection_mm) {
    decide(state, InsertionStatus::buckled_outside,
           fmt::format("the implant outside the cochlea strayed {:.3f} mm off the insertion axis (limit {:.3f} mm)",
                       inc.outside_deflection_mm, spec.buckle_deflection_mm), d);
  } else if (inc.insertion_force_N > spec.force_limit_N) {
    decide(state, InsertionStatus::blocked,
           fmt::format("insertion force {:.3f} mN exceeds the limit {:.3f} mN", 1e3 * inc.insertion_force_N,
                       1e3 * spec.force_limit_N), d);
  } else if (const double out_mm = outside_box_mm(inc.tip_position_mm, model.wall_low_mm, model.wall_high_mm);
             out_mm > model.tip_start_outside_mm + 2.0 * model.tip_radius_mm) {
    // The lumen lies inside the wall mesh's bounds. A tip that has gone a diameter farther from
    // them than it started has missed the entrance, or left through an opening of a cropped
    // mesh, into what the scene leaves out: the bone (or the middle ear). No push brings it in,
    // and the walls it meets there face away from it (the CT map's failures at 81-85 deg).
    decide(state, InsertionStatus::blocked,
           fmt::format("the tip has left the cochlea: it lies {:.3f} mm outside the wall mesh's bounds, more than "
                       "its diameter ({:.3f} mm) beyond where it started ({:.3f} mm outside)",
                       out_mm, 2.0 * model.tip_radius_mm, model.tip_start_outside_mm), d);
  } else if (d >= spec.stall_window_mm - 1e-12) {
    // The increment at (or just before) one window back.
    const std::vector<InsertionIncrement>& increments = state.result.increments;
    const InsertionIncrement* back = nullptr;
    for (auto it = increments.rbegin(); it != increments.rend(); ++it)
      if (it->depth_mm <= d - spec.stall_window_mm + 1e-12) { back = &*it; break; }
    const Eigen::Vector3d back_tip = back ? back->tip_position_mm : model.tip_start_mm;
    const double tool = d - (back ? back->depth_mm : 0.0);
    const double tip = (inc.tip_position_mm - back_tip).norm();
    if (tip < spec.stall_fraction * tool)
      decide(state, InsertionStatus::blocked,
             fmt::format("the tip moved {:.4f} mm while the tool advanced {:.3f} mm (stall below {:.0f} %)", tip,
                         tool, 100.0 * spec.stall_fraction), d);
  }
}

void decide_at_depth(const InsertionModel& model, InsertionState& state, const AcceptedStep& step) {
  if (state.decided || step.record.load_factor < 1.0) return;
  const InsertionSpec& spec = model.spec;
  const InsertionIncrement& inc = state.result.increments.back();
  const double d = inc.depth_mm;
  // With no anatomy outside the entry, a steep tool can slide the tip off the rim instead of
  // into the lumen: reaching the depth is complete only with the tip inside.
  // Inside: in front of the entry plane and on the lumen side of the nearest wall (a tip that
  // passed the open entrance lies behind the bone's outer face).
  const SurfaceHit hit = model.wall.closest_point(inc.tip_position_mm, std::numeric_limits<double>::infinity());
  const bool in_front = (inc.tip_position_mm - model.cochlea.entry_point_mm).dot(model.cochlea.entry_tangent) > 0.0;
  // A tip that arrives folded back (stop rules off, or folded from the start, as the seed's
  // preplaced fold) is a fold-over, not a complete insertion.
  if (inc.tip_turn_deg > spec.fold_angle_deg)
    decide(state, InsertionStatus::fold_over,
           fmt::format("reached the target depth {:.3f} mm with the tip folded back by {:.1f} deg within its "
                       "last {:.2f} mm (limit {:.1f} deg)",
                       spec.target_depth_mm, inc.tip_turn_deg, spec.fold_length_mm, spec.fold_angle_deg),
           d);
  else if (!in_front || (hit.found && hit.signed_distance_mm < 0.0))
    decide(state, InsertionStatus::blocked,
           fmt::format("the tool reached the target depth but the tip is not inside the cochlea ({})",
                       !in_front ? "behind the entry plane"
                                 : fmt::format("{:.3f} mm behind the nearest wall", -hit.signed_distance_mm)),
           d);
  else
    decide(state, InsertionStatus::complete, fmt::format("reached the target depth {:.3f} mm", spec.target_depth_mm), d);
}

void decide_after_solve(const InsertionModel& model, InsertionState& state) {
  const InsertionSpec& spec = model.spec;
  InsertionResult& result = state.result;
  if (!state.decided && !result.solve.converged && spec.stop_rules) {
    // A tip held by friction makes the implant behind it bend or buckle, which is where
    // equilibria become hard to find: a failure right after the tip stopped is a blocked
    // insertion, and the solver's reason is kept.
    const double stalled_mm = trailing_stall_mm(result.increments, spec.stall_fraction);
    if (stalled_mm > 0.0) {
      const InsertionIncrement& last = result.increments.back();
      decide(state, InsertionStatus::blocked,
             fmt::format("the tip stopped (it moved less than {:.0f} % of the tool's last {:.4f} mm of advance), "
                         "and then no equilibrium was found: {}",
                         100.0 * spec.stall_fraction, stalled_mm, describe(result.solve.failure)),
             last.depth_mm);
    }
  }
  if (!state.decided) {
    decide(state, InsertionStatus::failed, result.solve.failure.failed() ? describe(result.solve.failure)
                                                                         : "the solve ended without an outcome",
           result.increments.empty() ? 0.0 : result.increments.back().depth_mm);
  }
}

}  // namespace cisim::insertion_run
