/// @file load_stepping.cpp
/// @brief The stages of one load step: save and pick the load, move the tool, solve, cut or keep
/// the attempt, check its stability, accept and record it, and choose the next increment.

#include "engine/contact/load_stepping.hpp"

#include "engine/contact/contact_memory.hpp"
#include "engine/contact/coulomb_pgs.hpp"
#include "engine/contact/plausibility.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

namespace cisim::contact_step {
namespace {

/// Creep: this many accepted load steps in a row, each below the nominal increment divided by
/// kCreepCut, end a solve as failed. Every other attempt converging at a tiny increment and the
/// next failing would otherwise run for hours.
constexpr int kCreepSteps = 16;
constexpr int kCreepCut = 64;
/// A quasi-static step cut this many times goes dynamic (when the scene allows it): by then no
/// equilibrium is within a sixteenth of the nominal increment.
constexpr int kCutsBeforeDynamics = 4;
/// Shortest dynamic time step, relative to the first: below it the episode fails.
constexpr double kShortestTimeStep = 1.0 / 1024.0;
/// A dynamic episode that has not settled after this many time steps tries an equilibrium step
/// all the same (a stick-slip feed may never be slow): if there is none, another episode follows.
constexpr int kMaxEpisodeSteps = 2000;
/// An episode that starts within this many nominal increments of the last one's end doubles the
/// time the motion must stay slow before it counts as settled: in a stick-slip regime the
/// equilibrium steps fail again at once, and the motion is then followed in time, not bounced
/// between the two modes. A quasi-static stretch longer than this resets the settle time.
constexpr double kRelapseIncrements = 4.0;
/// A solve that has taken more time steps than this many per nominal load step ends as failed
/// (each is a full Newton-contact solve; the bound stops a motion followed in ever-shorter steps).
constexpr int kDynamicStepsPerLoadStep = 32;
/// ... and at least this many in all, whatever the number of load steps.
constexpr int kMinDynamicStepBudget = 6000;
/// A loss of stability is located to within the nominal increment over this (bisections of the
/// step in which the equilibrium found was unstable).
constexpr double kStabilityBisections = 1024.0;
/// A step past the tool's force cap is halved down to this fraction of the nominal increment
/// (0.24 um at the built-in 0.25 mm): a stiff array jammed at 60 deg, mu 1.5 still rose 380 mN in
/// a 64th (4 um) of it.
constexpr double kCapBisections = 1024.0;
/// An equilibrium step whose state holds more energy than the ledger says was put in is halved
/// down to this fraction of the nominal increment before the state is refused (accept_step).
constexpr double kEnergyBisections = 64.0;
/// The state is pushed along the falling mode by this fraction of the implant's length.
constexpr double kModePush = 1e-3;

/// A point whose wall lies ahead may close on it this step by at most this fraction of its
/// radius beyond the gap it had: its centre then stays outside the wall, on the side it came
/// from, so the closest feature found after the move is still the wall it met.
constexpr double kRadiusFractionPastWall = 0.9;

/// The longest rigid move of the tool, along `direction`, after which no collision point free of
/// the walls (gap above `touching_mm`) has gone past the wall it last found closest: its gap to
/// that wall, less the move's part along the wall's normal, stays above -kRadiusFractionPastWall
/// of its radius. A longer predictor step carries a tip that stood 0.05 mm before a wall into it,
/// by 0.4 mm at the CT cochlea's 0.58 mm step, where the closest feature is another facet with
/// the point on its free side: the tip has tunnelled through and a state no push could make
/// follows (the 1024-run CT stress map's implausible energies). Points pressing a wall are the
/// contact solve's: they keep their planes (ContactMemory) and their side (ProximityCache).
double wall_safe_move_mm(const CollisionPoints& points, std::span<const Eigen::Vector3d> at_mm,
                         const ProximityCache& cache, const Eigen::Vector3d& direction, double touching_mm) {
  double longest_mm = std::numeric_limits<double>::infinity();
  for (int k = 0; k < points.count(); ++k) {
    const Eigen::Vector3d& n = cache.clearance_normal[k];
    const double approach = -n.dot(direction);  // how fast the move closes on that wall, per mm
    if (approach < 1e-3) continue;              // none found, or the move runs along or away from it
    const double gap_mm = cache.clearance_mm[k] - (at_mm[k] - cache.queried_at_mm[k]).norm();
    if (gap_mm <= touching_mm) continue;
    longest_mm = std::min(longest_mm, (gap_mm + kRadiusFractionPastWall * points.radius_mm[k]) / approach);
  }
  return longest_mm;
}

/// The pressing contacts' forces of the state just accepted, into `out` (its capacity reused).
void keep_contact_forces(const StepContext& ctx, const ContactWorkspace& cw, double friction,
                         std::vector<ContactForce>& out) {
  out.clear();
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    const double* lambda = cw.force.data() + i * ctx.rows_per_contact;
    if (!(lambda[0] > 0.0)) continue;
    ContactForce f;
    f.point = c.point;
    f.position_mm = cw.positions_mm[c.point];
    f.normal = c.normal;
    f.force_N = contact_force(c, lambda, ctx.rows_per_contact);
    f.normal_force_N = lambda[0];
    f.gap_mm = true_gap_mm(cw, i);
    const double tangential = ctx.rows_per_contact == 3 ? std::hypot(lambda[1], lambda[2]) : 0.0;
    f.slipping = contact::classify_contact(lambda[0], tangential, friction) == contact::ContactStatus::slip;
    f.surface = c.surface;
    out.push_back(f);
  }
}

}  // namespace

LoadStepping::LoadStepping(const BeamModel& model, const LoadSpec& load_spec, const SolverSpec& solver_spec,
                           const ContactSpec& contact_spec, const SurfaceIndex& wall, const MembraneGeometry* membrane,
                           const GuideTube* guide)
    : start(std::chrono::steady_clock::now()),
      load(load_spec),
      solver(solver_spec),
      ws(model.rest_state, model.elements.count()),
      cw(model, contact_spec, membrane),
      ctx{model, contact_spec, wall, solver_spec, Vector6::Zero(), 0.0, contact_spec.friction > 0.0 ? 3 : 1,
          contact::PgsOptions{}, 0.0, guide, 1e3 * stiffest_element_N_mm(model.elements), 0.0},
      nominal_increment(1.0 / load_spec.steps),
      increment(nominal_increment),
      inertia(lumped_inertia(model)),
      velocity(6 * static_cast<std::size_t>(model.elements.count()), 0.0),
      time_step{solver_spec.time_step_s, 1.0 / solver_spec.damping_time_s},
      longest_step_s(solver_spec.duration_s * nominal_increment),
      feed_speed_mm_s(solver_spec.duration_s > 0.0 ? load_spec.base_displacement_mm.norm() / solver_spec.duration_s : 0.0),
      settle_time_s(5.0 * solver_spec.damping_time_s),
      dynamic_step_budget(std::max(kMinDynamicStepBudget, kDynamicStepsPerLoadStep * load_spec.steps)),
      newton_budget(std::max<long long>(solver_spec.newton_budget_min,
                                        static_cast<long long>(solver_spec.newton_budget_per_step) * load_spec.steps)),
      // One linearisation a step carries its residual forward by design: only finiteness is checked.
      balance_limit(contact_spec.mode == "single_linearisation" ? std::numeric_limits<double>::infinity()
                                                                : cisim::balance_limit(solver_spec.residual_tolerance)) {
  ctx.tip_load << load.tip_force_N, load.tip_moment_N_mm;
  // The residual's force scale: the tip load, or the force that bends the stiffest element by a
  // radian over the implant's length, whichever is larger (a push has no tip load).
  double ei = 0.0;
  for (double v : model.elements.bending_stiffness_N_mm2) ei = std::max(ei, v);
  ctx.force_scale_N = std::max(load.tip_force_N.norm() + load.tip_moment_N_mm.norm() / model.length_mm,
                               ei / (model.length_mm * model.length_mm));
  ctx.pgs.tolerance = contact_spec.tolerance;
  ctx.pgs.max_iterations = contact_spec.max_iterations;
  ctx.pgs.force_floor_N = 1e-6 * ctx.force_scale_N;
  ctx.pgs.polish_max_rows = 600;  // an implant lying along a wall has hundreds of active points
  // ... and Newton first up to as many rows: the sweeps alone stall a few times above the
  // tolerance, and so does the outer Newton (a soft array along the wall at mu = 0.1, 81 contacts
  // solved, 243 rows: residual 2e-4 for 30 iterations with the 240-row default).
  ctx.pgs.newton_max_rows = 600;
  double radius_max = 0.0;
  for (double r : cw.points.radius_mm) radius_max = std::max(radius_max, r);
  ctx.skin_mm = std::max(contact_spec.margin_mm, radius_max);
  // The search margin; with no margin no step is safe from unseen walls, and the thinnest
  // radius is then the scale.
  double radius_min = radius_max;
  for (double r : cw.points.radius_mm) radius_min = std::min(radius_min, r);
  ctx.step_limit_mm = contact_spec.margin_mm > 0.0 ? contact_spec.margin_mm : radius_min;
  result.collision_points = cw.points.count();
  collision_point_positions(cw.points, ws.x.data(), ws.y.data(), ws.z.data(), cw.step_start_mm);
  // The walls around the start, for the first step's predictor (shorten_before_walls): a thick
  // array set down 0.06 mm before a wall at the CT map's run 349 went 0.41 mm into it in one step.
  detect_contacts(cw.points, cw.step_start_mm, wall, contact_spec.margin_mm, ctx.skin_mm, cw.cache, cw.wall_detected);
  if (cw.membrane)
    detect_contacts(cw.points, cw.step_start_mm, cw.membrane->index, contact_spec.margin_mm, ctx.skin_mm,
                    cw.membrane_cache, cw.membrane_detected, ContactSurface::membrane, 0.0);
  result.start_queries = cw.cache.queries_made + cw.membrane_cache.queries_made;
  evaluate_elements(model, ws, false);  // the start's energy and clamp force, for the energy audit
  start_ledger(ledger, ctx, ws);
  // Energies below a millionth of the force scale's over the implant's length are round-off.
  energy_floor_mJ = 1e-6 * ctx.force_scale_N * model.length_mm;
}

namespace {

/// Shortens the quasi-static step's target so that its rigid predictor carries no point through a
/// wall it has seen ahead (wall_safe_move_mm; the membrane too), and counts it.
void shorten_before_walls(LoadStepping& s) {
  const double move_mm = (s.target - s.load_factor) * s.load.base_displacement_mm.norm();
  if (!(move_mm > 0.0)) return;
  const Eigen::Vector3d direction = s.load.base_displacement_mm.normalized();
  const double touching_mm = s.ctx.spec.penetration_tolerance_mm;
  double safe_mm = wall_safe_move_mm(s.cw.points, s.cw.step_start_mm, s.cw.cache, direction, touching_mm);
  if (s.cw.membrane)
    safe_mm = std::min(safe_mm, wall_safe_move_mm(s.cw.points, s.cw.step_start_mm, s.cw.membrane_cache, direction,
                                                  touching_mm));
  if (safe_mm >= move_mm) return;
  s.target = s.load_factor + (s.target - s.load_factor) * safe_mm / move_mm;
  ++s.result.steps_shortened_before_walls;
}

}  // namespace

void begin_attempt(LoadStepping& s) {
  s.attempt_start = std::chrono::steady_clock::now();
  if (s.dynamic) s.increment = s.time_step.h_s / s.solver.duration_s;  // the tool moves on in time
  s.target = s.load_factor + s.increment;
  if (s.target > 1.0 - 1e-12) s.target = 1.0;
  if (!s.dynamic) shorten_before_walls(s);  // no point carried through a wall it has seen ahead
  s.ws.save();
  s.cw.memory.copy_to(s.cw.saved_memory);
  s.cw.memory.start_step();
  s.queries_made0 = s.cw.cache.queries_made;
  s.queries_skipped0 = s.cw.cache.queries_skipped;
  s.membrane_made0 = s.cw.membrane_cache.queries_made;
  s.membrane_skipped0 = s.cw.membrane_cache.queries_skipped;
}

void advance_tool(LoadStepping& s) {
  // In a time step the free nodes move on at their velocities: a rigid shift of an implant
  // wrapped in the cochlea would push it into the walls and against its own inertia.
  const Eigen::Vector3d move_mm = (s.target - s.load_factor) * s.load.base_displacement_mm;
  if (s.dynamic) {
    translate_base_node(s.ws, move_mm);
    apply_increment(s.ws, s.velocity, s.time_step.h_s);
  } else {
    translate_all_nodes(s.ws, move_mm);
  }
}

NewtonOutcome solve_equilibrium(LoadStepping& s) {
  // Updates move no node farther than the margin beyond the clamp's move (contact_newton_update).
  const double update_limit_mm = s.ctx.step_limit_mm + (s.target - s.load_factor) * s.load.base_displacement_mm.norm();
  s.ctx.inertia = s.dynamic ? &s.inertia : nullptr;  // inertia in this step?
  s.ctx.time_step = s.dynamic ? &s.time_step : nullptr;
  s.ctx.velocity = s.dynamic ? &s.velocity : nullptr;
  const NewtonOutcome o = newton_with_contact(s.ctx, s.ws, s.cw, s.target, update_limit_mm, s.result.residual_history);
  if (s.dynamic)
    s.result.dynamic_time_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s.attempt_start).count();
  return o;
}

namespace {

/// Back to the configuration and contact memory of the last accepted step.
void undo_step(LoadStepping& s) {
  s.ws.restore();
  s.cw.saved_memory.copy_to(s.cw.memory);
  s.cw.cache.reset(s.cw.points.count());
  if (s.cw.membrane) s.cw.membrane_cache.reset(s.cw.points.count());
}

/// A dynamic episode from the current configuration, at rest.
void start_episode(LoadStepping& s) {
  const bool relapse = s.episode_end >= 0.0 && s.load_factor - s.episode_end < kRelapseIncrements * s.nominal_increment;
  s.settle_time_s = relapse ? std::min(2.0 * s.settle_time_s, s.solver.duration_s) : 5.0 * s.solver.damping_time_s;
  s.dynamic = true;
  ++s.result.dynamic_episodes;
  s.episode_time_s = 0.0;
  s.episode_steps = 0;
  s.episode_start = s.load_factor;
  s.time_step.h_s = s.solver.time_step_s;
  std::fill(s.velocity.begin(), s.velocity.end(), 0.0);
  s.cuts = 0;
}

/// The loss of stability just located, with its load and the node that falls fastest.
StabilityLoss stability_loss(const LoadStepping& s, const StabilityCheck& sc, double& largest) {
  StabilityLoss loss;
  loss.load_factor = s.target;
  loss.stable_load_factor = s.load_factor;
  if (!s.result.steps.empty()) {
    loss.base_reaction_force_N = s.result.steps.back().base_reaction_force_N;
    loss.wall_normal_force_N = s.result.steps.back().wall_normal_force_N;
  }
  loss.lowest_pivot = sc.inertia.lowest_pivot;
  largest = 0.0;
  const int n = s.ctx.model.elements.count();
  for (int node = 1; node <= n; ++node) {
    const std::vector<double>& mode = s.cw.mode;
    const Eigen::Vector3d d(mode[6 * (node - 1)], mode[6 * (node - 1) + 1], mode[6 * (node - 1) + 2]);
    if (d.norm() > largest) {
      largest = d.norm();
      loss.mode_node = node;
      loss.mode_direction = d.normalized();
    }
  }
  return loss;
}

}  // namespace

Next spend_work_budget(LoadStepping& s, const NewtonOutcome& o) {
  s.result.newton_iterations_attempted += o.iterations;
  if (s.result.newton_iterations_attempted <= s.newton_budget) return Next::proceed;
  undo_step(s);
  s.result.failure = SolveFailure{.kind = SolveFailureKind::work_budget, .load_factor = s.target,
                                  .newton_iterations = s.result.newton_iterations_attempted,
                                  .newton_budget = s.newton_budget,
                                  .last_attempt = o.converged ? s.last_failure : o.reason};
  return Next::stop;
}

Next cut_step(LoadStepping& s, const NewtonOutcome& o) {
  s.last_failure = o.reason;
  undo_step(s);
  if (s.dynamic) {  // a shorter time step, down to a floor
    s.time_step.h_s *= 0.5;
    if (s.time_step.h_s < kShortestTimeStep * s.solver.time_step_s) {
      s.result.failure = SolveFailure{.kind = SolveFailureKind::no_dynamic_step, .load_factor = s.target,
                                      .time_step_s = s.time_step.h_s, .last_attempt = o.reason};
      return Next::stop;
    }
    return Next::retry;
  }
  ++s.cuts;
  if (s.solver.dynamics && s.cuts >= kCutsBeforeDynamics) {  // no equilibrium near: follow the motion
    spdlog::debug("load {:.6g}: no equilibrium within {} cuts; going dynamic ({})", s.target, s.cuts, o.reason);
    start_episode(s);
    return Next::retry;
  }
  if (s.cuts > s.solver.max_step_cuts) {
    s.result.failure = SolveFailure{.kind = SolveFailureKind::no_equilibrium, .load_factor = s.target,
                                    .step_cuts = s.cuts - 1, .increment = s.increment, .last_attempt = o.reason};
    return Next::stop;
  }
  s.increment *= 0.5;
  return Next::retry;
}

Next keep_stable(LoadStepping& s, const NewtonOutcome& o) {
  if (s.dynamic || !s.solver.stability_check) return Next::proceed;
  const bool locate = s.increment > s.nominal_increment / kStabilityBisections;
  const StabilityCheck sc = check_stability(s.ctx, s.ws, s.cw, locate ? nullptr : &s.cw.mode);
  ++s.result.stability_checks;
  if (sc.stable) return Next::proceed;
  if (o.exact_steps > 0) {
    // Exact Newton steps converge to any equilibrium near, unstable ones too, where the
    // stabilised iterates keep to the branch they start from: the step again without them.
    spdlog::debug("load {:.9g}: unstable after {} exact steps; again without them", s.target, o.exact_steps);
    undo_step(s);
    s.ctx.exact_steps = false;
    return Next::retry;
  }
  if (locate) {  // not an equilibrium to keep: bisect toward the loss of stability
    spdlog::debug("load {:.9g}: unstable (lowest pivot {:.3e} N/mm); bisecting from {:.9g}", s.target,
                  sc.inertia.lowest_pivot, s.load_factor);
    undo_step(s);
    s.unstable_at = s.target;
    s.increment = 0.5 * (s.target - s.load_factor);
    return Next::retry;
  }
  // Located: record it, push the state along the falling mode, and follow the fall.
  double largest = 0.0;
  const StabilityLoss loss = stability_loss(s, sc, largest);
  s.result.stability_losses.push_back(loss);
  spdlog::debug("load {:.6g}: the equilibrium is unstable (lowest pivot {:.3e} N/mm, node {} falls); "
                "following the fall", s.target, loss.lowest_pivot, loss.mode_node);
  if (largest > 0.0 && std::isfinite(largest))
    apply_increment(s.ws, s.cw.mode, kModePush * s.ctx.model.length_mm / largest);
  s.load_factor = s.target;  // the clamp is there
  collision_point_positions(s.cw.points, s.ws.x.data(), s.ws.y.data(), s.ws.z.data(), s.cw.step_start_mm);
  s.unstable_at = -1.0;
  start_episode(s);
  return Next::retry;
}

Next land_on_force_cap(LoadStepping& s) {
  if (s.dynamic || !std::isfinite(s.load.tool_force_cap_N)) return Next::proceed;
  evaluate_elements(s.ctx.model, s.ws, false);
  const double force_N = tool_reaction_force_N(s.ws, s.cw, s.ctx.rows_per_contact).dot(s.load.tool_force_axis);
  if (!(force_N > s.load.tool_force_cap_N * (1.0 + kToolForceCapTolerance))) return Next::proceed;
  const double bracket = s.target - s.load_factor;
  if (bracket <= s.nominal_increment / kCapBisections) return Next::proceed;  // as close as it gets (a jump)
  spdlog::debug("load {:.9g}: tool force {:.4g} mN past the cap {:.4g} mN; halving the step", s.target, 1e3 * force_N,
                1e3 * s.load.tool_force_cap_N);
  undo_step(s);
  ++s.result.force_cap_cuts;
  s.overshoot_at = s.target;
  s.increment = 0.5 * bracket;
  return Next::retry;
}

Next accept_step(LoadStepping& s, const NewtonOutcome& o) {
  const double from = s.load_factor;
  const long long squeezes_before = s.result.squeezes_released;  // restored if the step is retried
  const double largest_squeeze_before_N = s.result.largest_squeeze_N;
  s.load_factor = s.target;
  s.ctx.exact_steps = true;
  ContactStepRecord rec;
  rec.load_factor = s.load_factor;
  rec.newton_iterations = o.iterations;
  rec.stabilised_iterations = o.stabilised_iterations;
  s.result.squeezes_released += o.squeezes_released;
  s.result.largest_squeeze_N = std::max(s.result.largest_squeeze_N, o.largest_squeeze_N);
  rec.final_residual = o.residual;
  rec.cuts_before = s.cuts;
  rec.contact_iterations = o.contact_iterations;
  rec.contact_converged = o.contact_converged;
  rec.contact_residual = o.contact_residual;
  rec.queries_made = s.cw.cache.queries_made - s.queries_made0;
  rec.queries_skipped = s.cw.cache.queries_skipped - s.queries_skipped0;
  rec.membrane_queries_made = s.cw.membrane_cache.queries_made - s.membrane_made0;
  rec.membrane_queries_skipped = s.cw.membrane_cache.queries_skipped - s.membrane_skipped0;
  record_diagnostics(s.ctx, s.ws, s.cw, s.load_factor, rec);  // (with v_n: the step's inertia forces)
  s.settled = false;
  if (s.dynamic) {
    update_velocity(s.time_step, s.ws, s.velocity);  // v = dq / h
    rec.dynamic = true;
    rec.time_step_s = s.time_step.h_s;
    rec.kinetic_energy_mJ = kinetic_energy_mJ(s.inertia, s.velocity);
    rec.max_speed_mm_s = largest_speed_mm_s(s.velocity);
    s.episode_time_s += s.time_step.h_s;
    ++s.result.dynamic_steps;
    // Settled: no node faster than the tool's feed plus the settle speed (an array sliding in
    // with the tool moves at the feed), after the settle time (five damping times, doubled at
    // each relapse; a fall that has begun is faster than that well before then), and the time
    // step back up to a sixteenth of the push increment's: where it cannot grow, Newton still
    // needs the inertia to converge. After 100 slow time steps that could not grow, and after
    // kMaxEpisodeSteps in any case, an equilibrium step is tried all the same.
    s.settled = (rec.max_speed_mm_s < s.solver.settle_speed_mm_s + s.feed_speed_mm_s &&
                 s.episode_time_s >= s.settle_time_s &&
                 (s.time_step.h_s >= s.longest_step_s / 16.0 || s.episode_steps + 1 >= 100)) ||
                s.episode_steps + 1 >= kMaxEpisodeSteps;
  } else {
    ++s.result.quasi_static_steps;
  }
  const double limit = s.balance_limit;
  const EnergyLedger ledger_before = s.ledger;
  audit_step(s.ledger, s.ctx, s.ws, s.cw, s.load_factor, rec);  // work in, energy held
  const Implausibility why = implausible_state(rec, limit, s.energy_floor_mJ);
  // The ledger's work is the trapezoid of the clamp's wrench over the step, and the predictor may
  // carry a point into a wall that then pushes it out: both err by about the step's change of
  // force times its length (a contact that hands over to the next point as the array slides on
  // a rim, 0.13 mN over 0.2 mm at the CT map's run 207: 1.3e-5 mJ, as much as the energies
  // audited). An excess over an equilibrium step is retried at half the length, down to
  // 1/kEnergyBisections of the nominal increment, and refused only if it holds there.
  if (why == Implausibility::energy_excess && !s.dynamic &&
      s.target - from > s.nominal_increment / kEnergyBisections * (1.0 + 1e-9)) {
    spdlog::debug("load {:.9g}: {:.4g} mJ held beyond {:.4g} mJ put in; the step again at half its length",
                  s.target, rec.stored_energy_mJ - rec.initial_energy_mJ, rec.input_work_mJ);
    s.ledger = ledger_before;
    s.load_factor = from;
    s.result.squeezes_released = squeezes_before;
    s.result.largest_squeeze_N = largest_squeeze_before_N;
    --s.result.quasi_static_steps;
    undo_step(s);
    s.increment = 0.5 * (s.target - from);
    ++s.result.energy_cuts;
    return Next::retry;
  }
  ++s.result.energy_checks;
  s.result.max_energy_ratio = std::max(s.result.max_energy_ratio, energy_ratio(rec));
  if (why != Implausibility::none) {
    s.result.failure = SolveFailure{.kind = SolveFailureKind::implausible_state, .load_factor = s.load_factor,
                                    .imbalance = why == Implausibility::non_finite
                                                     ? std::numeric_limits<double>::quiet_NaN()
                                                     : (why == Implausibility::moment_imbalance ? rec.moment_balance
                                                                                                : rec.force_balance),
                                    .balance_limit = limit,
                                    .moment = why == Implausibility::moment_imbalance,
                                    .energy = why == Implausibility::energy_excess,
                                    .stored_energy_mJ = rec.stored_energy_mJ - rec.initial_energy_mJ,
                                    .input_work_mJ = rec.input_work_mJ,
                                    .energy_limit = kEnergyLimit,
                                    .last_attempt = {}};
    return Next::stop;
  }
  s.result.steps.push_back(rec);
  keep_contact_forces(s.ctx, s.cw, s.ctx.spec.friction, s.result.final_contacts);
  if (s.cw.membrane)
    s.result.membrane_displacement.assign(s.cw.membrane_state->displacement.begin(),
                                          s.cw.membrane_state->displacement.end());
  collision_point_positions(s.cw.points, s.ws.x.data(), s.ws.y.data(), s.ws.z.data(), s.cw.step_start_mm);
  s.cuts = 0;
  s.accepted_increment = s.increment;
  return Next::proceed;
}

void choose_next_increment(LoadStepping& s, const NewtonOutcome& o) {
  if (s.dynamic) {
    if (o.iterations <= 6) s.time_step.h_s = std::min(2.0 * s.time_step.h_s, s.longest_step_s);
    if (s.settled) {  // back to equilibrium steps, from a small increment
      s.dynamic = false;
      s.episode_end = s.load_factor;
      s.increment = std::max(s.nominal_increment / 16.0,
                             std::min(s.nominal_increment, s.time_step.h_s / s.solver.duration_s));
    }
  } else if (s.unstable_at > s.load_factor + 1e-12) {  // halve the bracket, or step onto its unstable end once tight
    const double bracket = s.unstable_at - s.load_factor;
    s.increment = bracket <= s.nominal_increment / kStabilityBisections ? bracket : 0.5 * bracket;
  } else if (s.unstable_at > 0.0) {  // reached the bracket's end by another path, stable there: go on
    s.unstable_at = -1.0;
    s.increment = s.nominal_increment / 16.0;
  } else if (s.overshoot_at > s.load_factor + 1e-12) {  // close in on the force cap the same way
    const double bracket = s.overshoot_at - s.load_factor;
    s.increment = bracket <= s.nominal_increment / kCapBisections ? bracket : 0.5 * bracket;
  } else {
    s.increment = std::min(s.nominal_increment, 2.0 * s.increment);
  }
}

bool report(LoadStepping& s, const StepObserver& observer) {
  const std::span<const double> membrane_field =
      s.cw.membrane ? std::span<const double>(s.cw.membrane_state->displacement) : std::span<const double>();
  if (observer && !observer(AcceptedStep{s.result.steps.back(), s.ws.x, s.ws.y, s.ws.z, membrane_field})) {
    s.result.stopped = s.load_factor < 1.0;
    return false;
  }
  return true;
}

Next check_progress(LoadStepping& s) {
  if (s.unstable_at > 0.0) return Next::proceed;  // short steps toward a loss of stability are no creep
  const bool was_dynamic = s.result.steps.back().dynamic;
  if (was_dynamic && s.result.dynamic_steps >= s.dynamic_step_budget && s.load_factor < 1.0) {
    s.result.failure = SolveFailure{.kind = SolveFailureKind::dynamic_budget, .load_factor = s.load_factor,
                                    .dynamic_steps = s.result.dynamic_steps,
                                    .dynamic_episodes = s.result.dynamic_episodes,
                                    .dynamic_step_budget = s.dynamic_step_budget, .last_attempt = s.last_failure};
    return Next::stop;
  }
  if (was_dynamic) {  // time steps are short by design: no creep (the step budget bounds the work)
    ++s.episode_steps;
    return Next::proceed;
  }
  s.creeping = s.accepted_increment < s.nominal_increment / kCreepCut ? s.creeping + 1 : 0;
  if (s.creeping >= kCreepSteps && s.load_factor < 1.0 && s.solver.dynamics) {  // no equilibrium path near
    spdlog::debug("load {:.6g}: {} creeping steps; going dynamic", s.load_factor, s.creeping);
    s.creeping = 0;
    start_episode(s);
    return Next::proceed;
  }
  if (s.creeping >= kCreepSteps && s.load_factor < 1.0) {
    s.result.failure = SolveFailure{.kind = SolveFailureKind::creep, .load_factor = s.load_factor,
                                    .creeping_steps = s.creeping, .creep_cut = kCreepCut,
                                    .nominal_increment = s.nominal_increment, .last_attempt = s.last_failure};
    return Next::stop;
  }
  return Next::proceed;
}

ContactStaticResult finish(LoadStepping& s) {
  s.result.converged = !s.result.failure.failed();
  s.result.newton_budget = s.newton_budget;
  spdlog::debug("solve: {} Newton iterations over every attempt ({} per nominal load step; budget {})",
                s.result.newton_iterations_attempted,
                static_cast<double>(s.result.newton_iterations_attempted) * s.nominal_increment, s.newton_budget);
  s.result.final_state = s.ws.state();
  if (s.cw.membrane) {
    s.result.has_membrane = true;
    s.result.membrane_counters = s.cw.membrane_state->counters;
  }
  // final_contacts and membrane_displacement are the last accepted state's (kept at each
  // acceptance): a failed attempt's forces, undone with its step, are no state of the implant.
  s.result.solve_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s.start).count();
  return std::move(s.result);
}

}  // namespace cisim::contact_step
