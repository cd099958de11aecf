/// @file contact_newton.cpp
/// @brief One Newton iterate of a contact load step: the check (queries, contact set, residual)
/// and the update with the contact solve.
#include "engine/contact/contact_step.hpp"
#include "engine/contact/coulomb_detail.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cisim::contact_step {

/// Merges two contact lists in point order (wall first for the same point) into `out`.
void merge_by_point(const std::vector<Contact>& a, const std::vector<Contact>& b, std::vector<Contact>& out) {
  out.clear();
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i].point <= b[j].point))
      out.push_back(a[i++]);
    else
      out.push_back(b[j++]);
  }
}

/// For every membrane contact j, the gap its membrane's deflection under the current forces
/// closes: -n_j . u_j with u_j = -sum_i G_ji f_i (f_i the force on the implant, -f_i on the
/// membrane); the gap of the deflected membrane is gap_mm + shift (>= gap_mm: pushed away).
void membrane_gap_shifts(ContactWorkspace& cw, int rows_per_contact) {
  const int m = static_cast<int>(cw.contacts.size());
  for (int j = 0; j < m; ++j) {
    const Contact& cj = cw.contacts[j];
    cw.membrane_gap_shift[j] = 0.0;
    if (cj.surface != ContactSurface::membrane) continue;
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int i = 0; i < m; ++i) {
      const Contact& ci = cw.contacts[i];
      if (ci.surface != ContactSurface::membrane || !(cw.force[i * rows_per_contact] > 0.0)) continue;
      u -= membrane_point_compliance(*cw.membrane_state, cj, ci) *
           contact_force(ci, cw.force.data() + i * rows_per_contact, rows_per_contact);
    }
    cw.membrane_gap_shift[j] = -cj.normal.dot(u);
  }
}

/// Contact i's gap to its surface as it is now: a membrane's deflection included.
double true_gap_mm(const ContactWorkspace& cw, std::size_t i) {
  const Contact& c = cw.contacts[i];
  return c.surface == ContactSurface::membrane ? c.gap_mm + cw.membrane_gap_shift[i] : c.gap_mm;
}

/// Queries the walls at the iterate and forms r - H^T lambda with the remembered forces.
IterateCheck check_iterate(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor) {
  evaluate_elements(ctx.model, ws, false);                                   // element forces
  assemble_residual(ws, ctx.tip_load, load_factor);                           // r without contact
  if (ctx.guide) add_guide_residual(*ctx.guide, ws);                          // + the guide tube's hold
  if (ctx.time_step) add_inertia_residual(*ctx.inertia, *ctx.time_step, *ctx.velocity, ws);  // + inertia
  collision_point_positions(cw.points, ws.x.data(), ws.y.data(), ws.z.data(), cw.positions_mm);
  detect_contacts(cw.points, cw.positions_mm, ctx.wall, ctx.spec.margin_mm, ctx.skin_mm, cw.cache,
                  cw.wall_detected);                                          // proximity queries
  if (cw.membrane)
    detect_contacts(cw.points, cw.positions_mm, cw.membrane->index, ctx.spec.margin_mm, ctx.skin_mm,
                    cw.membrane_cache, cw.membrane_detected, ContactSurface::membrane,
                    cw.membrane_state->max_deflection_mm);                    // ... of the membrane
  merge_by_point(cw.wall_detected, cw.membrane_detected, cw.detected);       // (empty without one)
  cw.memory.merge(cw.detected, cw.positions_mm, ctx.spec.margin_mm, cw.contacts, &ctx.wall,
                  cw.membrane ? &cw.membrane->index : nullptr,
                  ctx.spec.penetration_tolerance_mm);               // + features met this step
  cw.ensure_capacity(static_cast<int>(cw.contacts.size()));
  cw.memory.gather(cw.force, ctx.rows_per_contact);                           // warm start
  if (cw.membrane) membrane_gap_shifts(cw, ctx.rows_per_contact);             // deflection closes gaps
  IterateCheck check;
  for (std::size_t i = 0; i < cw.contacts.size(); ++i)
    check.max_penetration_mm = std::max(check.max_penetration_mm, -true_gap_mm(cw, i));
  if (spdlog::should_log(spdlog::level::trace))  // every contact of the iterate, to trace a cycle
    for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
      const Contact& c = cw.contacts[i];
      spdlog::trace("  contact {}: point {} {} feature {} #{}, gap {:.4e} mm (deflected {:.4e}), force {:.4e} N "
                    "(tangential {:.4e} N), normal [{:.3f}, {:.3f}, {:.3f}]",
                    i, c.point, c.surface == ContactSurface::membrane ? "membrane" : "wall", int(c.feature),
                    c.feature_index, c.gap_mm, true_gap_mm(cw, i), cw.force[i * ctx.rows_per_contact],
                    ctx.rows_per_contact == 3 ? std::hypot(cw.force[i * 3 + 1], cw.force[i * 3 + 2]) : 0.0,
                    c.normal.x(), c.normal.y(), c.normal.z());
    }
  // The residual with the contact forces: r - H^T lambda, in ws.residual's scaling.
  add_contact_forces(cw, ctx.rows_per_contact, -1.0, ws.residual);
  check.residual = relative_residual(ws, ctx.model.length_mm, ctx.force_scale_N);
  if (spdlog::should_log(spdlog::level::trace)) {  // where the imbalance is
    std::size_t worst = 0;
    for (std::size_t i = 0; i < ws.residual.size(); ++i)
      if (std::abs(ws.residual[i]) > std::abs(ws.residual[worst])) worst = i;
    spdlog::trace("  largest imbalance {:.4e} at node {} dof {}", ws.residual[worst], worst / 6 + 1, worst % 6);
  }
  add_contact_forces(cw, ctx.rows_per_contact, +1.0, ws.residual);            // back to r
  return check;
}

/// Adds eps n n^T (`normal`) or eps (I - n n^T) to the tangent at every contact, or only at those
/// the warm start presses (`pressed_only`), distributed to the contact's two nodes;
/// contact_newton_update does so when W has a non-positive normal or tangential diagonal.
///
/// The beam's tangent knows nothing of the walls: an implant pushed against them carries an
/// axial force above the buckling load of the same implant with no walls (a 25 mm cantilever
/// buckles at a few mN), so K loses definiteness although the walls hold the mode, and
/// W = H K^-1 H^T with it. Adding eps n n^T at the contacts is the standard remedy, and it costs
/// nothing in accuracy: for a contact that stays closed the constrained step is unchanged (H dq
/// is prescribed, so the added energy is a constant); the force the solve returns is the wall's
/// force plus eps times the contact's normal motion in the step, which vanishes as Newton
/// converges; and convergence is judged on the true residual r - H^T lambda. eps grows tenfold
/// from the implant's force scale over its length until W's diagonal is positive.
///
/// It reaches as few contacts as will do, widening in three stages (StiffnessReach): at a contact
/// left open within the margin, or along a slipping one, the added stiffness holds back motion
/// the step needs, and Newton falls to a linear rate. With it at every contact the built-in
/// insertion took 20 iterations an increment and 17 step cuts; at the pressed ones, 1-11 and none.
/// Tangential stiffness at the slipping contacts too made the seed's array at mu = 0.05 converge
/// at a rate of 0.74 an iteration with its tip slipping in a crease of the wall, then fail after
/// 30 iterations and go dynamic: 3130 time steps, 73 s, where the sticking-only reach needs none.
void add_point_stiffness(const Contact& c, const Eigen::Matrix3d& nn, kernels::BlockTridiagonal& k) {
  const double wa = 1.0 - c.xi, wb = c.xi;
  const int ra = c.element - 1, rb = c.element;  // block rows of the two nodes (-1: the clamp)
  if (ra >= 0) k.diagonal[ra].topLeftCorner<3, 3>() += wa * wa * nn;
  k.diagonal[rb].topLeftCorner<3, 3>() += wb * wb * nn;
  if (ra >= 0) {
    k.upper[ra].topLeftCorner<3, 3>() += wa * wb * nn;
    k.lower[ra].topLeftCorner<3, 3>() += wa * wb * nn;
  }
}

/// Does the stiffness (normal or tangential) reach contact i, by its warm-start force?
static bool stiffness_reaches(const ContactWorkspace& cw, std::size_t i, bool normal, StiffnessReach reach,
                              int rows_per_contact, double friction) {
  if (reach == StiffnessReach::all) return true;
  const double* lambda = cw.force.data() + i * rows_per_contact;
  if (!(lambda[0] > 0.0)) return false;  // open in the warm start
  if (normal || reach == StiffnessReach::pressed) return true;
  // Tangential, sticking only: a slipping contact's tangential motion is free in the step.
  const double tangential = rows_per_contact == 3 ? std::hypot(lambda[1], lambda[2]) : 0.0;
  return contact::classify_contact(lambda[0], tangential, friction) == contact::ContactStatus::stick;
}

void add_contact_stiffness(const ContactWorkspace& cw, double eps_N_mm, bool normal, StiffnessReach reach,
                           int rows_per_contact, double friction, kernels::BlockTridiagonal& k) {
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    if (!stiffness_reaches(cw, i, normal, reach, rows_per_contact, friction)) continue;
    const Contact& c = cw.contacts[i];
    // Normal: eps n n^T. Tangential: eps (I - n n^T) (the tangential motion of a Newton step
    // vanishes at convergence just as the normal one does).
    const Eigen::Matrix3d n_nt = c.normal * c.normal.transpose();
    add_point_stiffness(c, eps_N_mm * (normal ? n_nt : Eigen::Matrix3d(Eigen::Matrix3d::Identity() - n_nt)), k);
  }
}

/// The step's exact tangent: the beam's, the guide tube's and, in a time step, M (1/h^2 + c/h).
void assemble_step_tangent(const StepContext& ctx, BeamWorkspace& ws) {
  evaluate_elements(ctx.model, ws, true);
  assemble_tangent(ws);
  if (ctx.guide) add_guide_stiffness(*ctx.guide, ws);
  if (ctx.time_step) add_inertia_stiffness(*ctx.inertia, *ctx.time_step, ws);
}

/// b of the contact problem for a free update: each contact's normal gap after it, and its
/// slip since the step started.
void fill_free_displacement(ContactWorkspace& cw, const std::vector<double>& free_increment, int k) {
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    const Eigen::Vector3d du = point_increment(c, free_increment);
    const Eigen::Vector3d slip = cw.positions_mm[c.point] - cw.step_start_mm[c.point] + du;
    cw.free_displacement[i * k] = c.gap_mm + c.normal.dot(du);
    if (k == 3) {
      // Slip relative to the surface: a membrane's own motion since the step started (its
      // motion from the new forces is in W) is taken off.
      const Eigen::Vector3d rel = c.surface == ContactSurface::membrane
                                      ? Eigen::Vector3d(slip + membrane_point_displacement(c, cw.membrane_state->displacement))
                                      : slip;
      cw.free_displacement[i * k + 1] = c.tangent1.dot(rel);
      cw.free_displacement[i * k + 2] = c.tangent2.dot(rel);
    }
  }
}

/// The Newton step of the true tangent for the contact states that the solve on the stabilised
/// tangent found: each contact open or pressed, sticking, or slipping along its force. The walls'
/// stiffness makes that solve well posed, but along a slip it holds back motion the step needs,
/// and Newton falls to a linear rate (0.94 an iteration for a soft array pressed along the wall,
/// which then went dynamic for its last 0.4 mm). The exact solve for fixed states is the contact
/// solver's polish, on W and b of the true tangent. Taken only when it solves the whole contact
/// problem of the true tangent to `tolerance` (no open contact closed, every force in its cone):
/// then cw.force, cw.exact_factor and cw.exact_free_increment hold the step, and true is returned.
bool exact_step_for_states(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, int k,
                           double tolerance, double& residual_out) {
  constexpr int kSlipRealignments = 3;
  constexpr double kLargestForceGrowth = 4.0;  // the largest normal force, against the stabilised solve's
  const int m = static_cast<int>(cw.contacts.size());
  const std::size_t rows = static_cast<std::size_t>(m) * k;
  auto problem = [&] {
    return contact::ContactProblem{m, k, std::span<const double>(cw.delassus.data(), rows * rows),
                                   std::span<const double>(cw.free_displacement.data(), rows),
                                   std::span<const double>(cw.friction.data(), m)};
  };
  bool any_pressed = false;
  for (int i = 0; i < m; ++i) any_pressed = any_pressed || cw.force[static_cast<std::size_t>(i) * k] > 0.0;
  if (!any_pressed) return false;
  const contact::detail::ResidualScales scales = contact::detail::residual_scales(problem());  // W_nn > 0 here
  std::copy(cw.force.begin(), cw.force.begin() + rows, cw.stabilised_force.begin());
  assemble_step_tangent(ctx, ws);                                             // K, exact
  if (!kernels::factorize(ws.stiffness, cw.exact_factor)) return false;
  for (std::size_t i = 0; i < ws.residual.size(); ++i) cw.exact_free_increment[i] = -ws.residual[i];
  kernels::solve_in_place(cw.exact_factor, cw.exact_free_increment.data());
  assemble_delassus(cw, cw.exact_factor, k);                                  // W and b of K
  fill_free_displacement(cw, cw.exact_free_increment, k);
  const contact::ContactProblem exact = problem();
  contact::PgsWorkspace& pws = cw.pgs;  // within the capacity reserved for m contacts
  pws.displacement_mm.resize(rows);
  pws.polish_matrix.resize(std::min<std::size_t>(rows * rows, static_cast<std::size_t>(ctx.pgs.polish_max_rows) *
                                                                  ctx.pgs.polish_max_rows));
  for (auto* v : {&pws.polish_rhs, &pws.polish_force, &pws.polish_displacement}) v->resize(rows);
  pws.polish_unknown_row.resize(rows);
  pws.polish_state.resize(m);
  pws.polish_direction.resize(2 * static_cast<std::size_t>(m));
  double* u = pws.displacement_mm.data();
  contact::detail::displacement_into(exact, cw.force.data(), u);
  const double before = contact::detail::residual_with_scales(exact, scales, cw.force.data(), u, ctx.pgs.force_floor_N, nullptr);
  auto residual = [&] {
    return contact::detail::residual_with_scales(exact, scales, cw.force.data(), u, ctx.pgs.force_floor_N, nullptr);
  };
  bool polished = contact::detail::polish_active_set(exact, ctx.pgs, scales, before, cw.force.data(), u, pws);
  double after = residual();
  // The slips' directions came from the stabilised solve: turn each slipping force against its
  // contact's slip in this solution, and solve again (a few rounds).
  for (int round = 0; polished && after > tolerance && k == 3 && round < kSlipRealignments; ++round) {
    for (int i = 0; i < m; ++i) {
      double* l = cw.force.data() + static_cast<std::size_t>(i) * 3;
      const double* ui = u + static_cast<std::size_t>(i) * 3;
      const double t = std::hypot(l[1], l[2]), slip = std::hypot(ui[1], ui[2]);
      if (contact::classify_contact(l[0], t, cw.friction[i]) != contact::ContactStatus::slip || !(slip > 0.0)) continue;
      l[1] = -cw.friction[i] * l[0] * ui[1] / slip;
      l[2] = -cw.friction[i] * l[0] * ui[2] / slip;
    }
    contact::detail::displacement_into(exact, cw.force.data(), u);
    polished = contact::detail::polish_active_set(exact, ctx.pgs, scales, 2.0 * after, cw.force.data(), u, pws);
    after = residual();
  }
  // Two planes facing each other at one point (a pinch) or the planes of a crease make W of the
  // true tangent singular along their difference: the polish's forces are then one of many, and
  // can be far larger than the stabilised solve's for the same states. Such a step is not taken.
  double largest_stabilised = 0.0, largest_exact = 0.0;
  for (std::size_t r = 0; r < rows; r += k) {
    largest_stabilised = std::max(largest_stabilised, cw.stabilised_force[r]);
    largest_exact = std::max(largest_exact, cw.force[r]);
  }
  const bool bounded = largest_exact <= kLargestForceGrowth * largest_stabilised;
  spdlog::debug("the true tangent's step: contact residual {:.3e} -> {:.3e} ({}), tolerance {:.3e}", before, after,
                polished && after <= tolerance && bounded ? "taken" : "not taken", tolerance);
  if (polished && after <= tolerance && bounded) {
    residual_out = after;
    return true;
  }
  std::copy(cw.stabilised_force.begin(), cw.stabilised_force.begin() + rows, cw.force.begin());
  return false;
}

/// Solves the contact problem of the current linearisation and applies the Newton update, moving
/// no node farther than `update_limit_mm`.
bool contact_newton_update(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double update_limit_mm,
                           ContactTolerance contact_tolerance, NewtonOutcome& out) {
  constexpr double max_rotation_step_rad = 1.0;
  assemble_step_tangent(ctx, ws);                                             // K, exact
  if (!kernels::factorize(ws.stiffness, ws.factor)) {                         // O(n) block LU
    out.reason = "singular tangent";
    return false;
  }
  const int m = static_cast<int>(cw.contacts.size());
  const int k = ctx.rows_per_contact;
  // The free update and W from this factor. Where W has a non-positive diagonal the tangent has
  // lost definiteness that the walls supply: their stiffness is added and both made again.
  // Normal and tangential stiffness grow separately: the tangential rows are the usual soft ones
  // (a pushed implant buckles sideways), and stiffening the normal with them slows Newton.
  // The reach starts at the sticking contacts' tangents when any contact is pressed in the warm
  // start (the last solve's or remembered forces), and widens when that is not enough.
  bool any_pressed = false;
  for (int i = 0; i < m; ++i) any_pressed = any_pressed || cw.force[static_cast<std::size_t>(i) * k] > 0.0;
  StiffnessReach reach = any_pressed ? StiffnessReach::sticking : StiffnessReach::all;
  bool stabilised = false;
  double added_normal = 0.0, added_tangent = 0.0;
  for (;;) {
    for (std::size_t i = 0; i < ws.residual.size(); ++i) cw.free_increment[i] = -ws.residual[i];
    kernels::solve_in_place(ws.factor, cw.free_increment.data());             // free update
    if (m == 0) break;
    select_rows(cw);
    prepare_delassus(cw, ws.factor);                                          // W = H K^-1 H^T, by columns
    delassus_diagonal(cw, k);                                                 // its diagonal, membrane's included
    int soft_normal = -1, soft_tangent = -1;
    for (int i = 0; i < m; ++i)
      for (int r = 0; r < k; ++r)
        if (!(cw.delassus[static_cast<std::size_t>(i * k + r) * (m * k) + i * k + r] > 0.0))
          (r == 0 ? soft_normal : soft_tangent) = i;
    if (soft_normal < 0 && soft_tangent < 0) break;
    if (!stabilised) ++out.stabilised_iterations;
    stabilised = true;
    const double first = ctx.force_scale_N / ctx.model.length_mm;
    // A soft tangent is often a mode that the pressed contacts' normals hold (the tip slipping in a
    // crease of two facets is free along the crease only): at the sticking reach the normal
    // stiffness, exact for a contact that stays closed, grows with it.
    if (reach == StiffnessReach::sticking && soft_normal < 0) soft_normal = soft_tangent;
    bool widened = false;
    for (const bool normal : {true, false}) {
      const int soft = normal ? soft_normal : soft_tangent;
      if (soft < 0) continue;
      double& added = normal ? added_normal : added_tangent;
      const double eps = added == 0.0 ? first : 10.0 * added;
      // Sticking tangents only: a soft tangent they do not hold within 1e4 x the first stiffness
      // is along a slip, and only the pressed contacts' whole tangent holds it.
      const double cap = reach == StiffnessReach::sticking && !normal ? 1e4 * first : 1e9 * ctx.force_scale_N;
      if (eps > cap) {
        if (reach != StiffnessReach::all) {  // not enough: the next reach, from the start
          reach = reach == StiffnessReach::sticking ? StiffnessReach::pressed : StiffnessReach::all;
          widened = true;
          break;
        }
        const Contact& c = cw.contacts[soft];
        out.reason = fmt::format(
            "contact at element {} (xi {:.3f}) has no {} compliance even with the walls' stiffness added "
            "(normal [{:.3f}, {:.3f}, {:.3f}])", c.element, c.xi, normal ? "normal" : "tangential", c.normal.x(),
            c.normal.y(), c.normal.z());
        return false;
      }
      add_contact_stiffness(cw, eps - added, normal, reach, k, ctx.spec.friction, ws.stiffness);  // walls hold the mode
      added = eps;
    }
    if (widened) {  // the tangent again, without what the narrower reach added
      assemble_step_tangent(ctx, ws);
      added_normal = added_tangent = 0.0;
    }
    if (!kernels::factorize(ws.stiffness, ws.factor)) {
      out.reason = "singular tangent with the walls' stiffness added";
      return false;
    }
  }
  if (stabilised)
    spdlog::debug("walls' stiffness added: reach {}, normal {:.3e} N/mm, tangential {:.3e} N/mm", int(reach),
                  added_normal, added_tangent);
  std::fill(ws.increment.begin(), ws.increment.end(), 0.0);
  bool exact = false;  // the step from the true tangent (exact_step_for_states)?
  if (m > 0) {
    fill_free_displacement(cw, cw.free_increment, k);
    contact::PgsReport report;
    int rounds = 0;
    contact::PgsOptions pgs = ctx.pgs;
    pgs.tolerance = contact_tolerance.stop;
    pgs.refine_converged = true;  // a warm start that meets the tolerance still improves (no stall)
    cw.delassus_stiffness = &ws.stiffness;  // the K of ws.factor, which made W: Newton's banded step
    report = solve_iterate_contacts(cw, k, pgs, 0.1 * ctx.spec.penetration_tolerance_mm, rounds);  // Signorini-Coulomb
    cw.delassus_stiffness = nullptr;
    if (!report.refused.empty()) {
      // An indefinite tangent (a pushed implant near buckling) makes W lose definiteness.
      out.reason = fmt::format("the contact problem is not solvable by Gauss-Seidel: {}", report.refused);
      return false;
    }
    out.contact_iterations += report.iterations;
    spdlog::debug("contact solve: {} contacts ({} solved in {} rounds), {} Newton iterations, {} sweeps, {} polishes "
                  "kept, residual {:.3e}{}", m, rounds > 0 ? static_cast<int>(cw.active_set.size()) : m, rounds,
                  report.newton_iterations, report.iterations, report.polishes_accepted, report.residual,
                  report.converged ? "" : " (not converged)");
    out.contact_residual = report.residual;
    out.contact_loose = contact_tolerance.stop > contact_tolerance.tight;
    if (!report.converged) out.contact_converged = false;
    if (report.non_finite) {
      out.reason = "the contact solve produced a non-finite force";
      return false;
    }
    double exact_residual = 0.0;
    exact = stabilised && out.slow && ctx.exact_steps &&
            exact_step_for_states(ctx, ws, cw, k, contact_tolerance.stop, exact_residual);  // the true tangent's step
    if (exact) {  // its forces are the step's, solved to the tolerance
      ++out.exact_steps;
      out.contact_residual = exact_residual;
      out.contact_converged = true;
    }
    release_point_squeezes(ctx, cw, out);  // the least of the forces that balance alike
    cw.memory.scatter(cw.force, k);
    std::fill(cw.contact_increment.begin(), cw.contact_increment.end(), 0.0);
    add_contact_forces(cw, k, +1.0, cw.contact_increment);
    kernels::solve_in_place(exact ? cw.exact_factor : ws.factor, cw.contact_increment.data());  // K^-1 H^T lambda
    for (std::size_t i = 0; i < ws.increment.size(); ++i) ws.increment[i] = cw.contact_increment[i];
  }
  const std::vector<double>& free_increment = exact ? cw.exact_free_increment : cw.free_increment;
  for (std::size_t i = 0; i < ws.increment.size(); ++i) ws.increment[i] += free_increment[i];
  // No node turns by more than a radian, and none moves farther than the clamp's own move in
  // this load step plus the search margin: the walls are known only within the margin, and a
  // longer step (a soft mode of an indefinite tangent, which the pressed contacts' stiffness does
  // not hold) can throw the implant through a wall it has not seen. The clamp's move is allowed
  // on top because the predictor makes it unchecked anyway, and a wrapped rod dragged along by
  // its clamp needs it. The single-linearisation mode takes its one step whole.
  out.last_update = scaled_increment(ws.increment, ctx.model.length_mm);
  const double turn = largest_rotation(ws.increment);
  double scale = turn > max_rotation_step_rad ? max_rotation_step_rad / turn : 1.0;
  const double move_mm = scale * largest_translation(ws.increment);
  if (ctx.spec.mode != "single_linearisation" && move_mm > update_limit_mm) {
    scale *= update_limit_mm / move_mm;
    spdlog::debug("update shortened to {:.3e} mm (it would move a node {:.3e} mm)", update_limit_mm, move_mm);
  }
  apply_increment(ws, ws.increment, scale * out.relaxation);                  // dq_f + K^-1 H^T lambda
  return true;
}

/// The largest contact force over the largest force applied from outside (the tool's push at the
/// clamp, the guide's hold, the tip load), or 0 with no contact pressed. Two walls facing each other
/// across a rigid cross-section leave the squeeze between them undetermined by the equations: the
/// pair balances itself at any size (a soft array wedged at 45 deg reported 3.8 MN so).
double squeeze_ratio(const StepContext& ctx, const BeamWorkspace& ws, const ContactWorkspace& cw, double load_factor) {
  const int k = ctx.rows_per_contact;
  double largest_contact_N = 0.0;
  for (std::size_t i = 0; i < cw.contacts.size(); ++i)
    largest_contact_N = std::max(largest_contact_N, cw.force[i * k]);
  if (!(largest_contact_N > 0.0)) return 0.0;
  const Eigen::Vector3d push(ws.element_force(0, 0), ws.element_force(0, 1), ws.element_force(0, 2));
  double external_N = std::max({ctx.force_scale_N, push.norm(), load_factor * ctx.tip_load.head<3>().norm()});
  if (ctx.guide) external_N = std::max(external_N, guide_reaction(*ctx.guide, ws, Eigen::Vector3d(ws.x[0], ws.y[0], ws.z[0])).force_N.norm());
  return largest_contact_N / external_N;
}

/// Newton coupled with contact at one load factor, from the current configuration.
NewtonOutcome newton_with_contact(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor,
                                  double update_limit_mm,
                                  std::vector<double>& history) {
  constexpr double kMostSqueeze = 30.0;   // the largest contact force over the largest applied force
  // The loosest contact solve of an iterate far from balance (the scene's tolerance is tighter).
  constexpr double kLoosestContactTolerance = 1e-4;
  NewtonOutcome out;
  const bool single = ctx.spec.mode == "single_linearisation";
  for (int it = 0;; ++it) {
    const IterateCheck check = check_iterate(ctx, ws, cw, load_factor);
    spdlog::debug("load {:.6g} Newton {}: residual {:.3e}, {} contacts within the margin, penetration {:.3e} mm",
                  load_factor, it, check.residual, cw.contacts.size(), check.max_penetration_mm);
    out.residual = check.residual;
    out.iterations = it;
    history.push_back(check.residual);
    // Converged: balanced with the contact forces, no penetration, and the last contact solve met
    // its tolerance. A contact that appeared at this iterate has had no solve yet (force 0 and a
    // possibly negative gap), which the penetration test catches.
    // Frictional Gauss-Seidel can stagnate just above its tolerance (Coulomb's law is not
    // associated): a solve that hit its cap within 10x the tolerance is accepted, and the step
    // record keeps contact_converged = false and the residual, so that the output shows it.
    // Or at the residual's rounding floor, which grows with the elements (the guide's and the
    // axial stiffness times the rounding of the positions: 6e-7 of the bending force scale at 50
    // elements, 1.3-1.6e-6 at 200, above the insertion's 1e-6, so that every 200-element
    // insertion failed its first increment). There Newton's updates are rounding too, 1e-12 to
    // 3e-11 of the length, and the residual wanders without a trend. Two signs, either one:
    // Newton's last update moved nothing beyond rounding (the beam's own rule, static_solver.cpp),
    // or three iterations have made no new low of the residual, within 10 times the tolerance,
    // while updates stay below 1000 times the increment tolerance (a slow but real iteration
    // moves the nodes far more, and the true tangent's step that follows it makes a new low).
    const std::size_t n_history = history.size();
    const bool no_progress = it >= 3 && out.last_update < 1e3 * ctx.solver.increment_tolerance &&
                             check.residual <= 10.0 * ctx.solver.residual_tolerance &&
                             check.residual >= std::min({history[n_history - 2], history[n_history - 3],
                                                         history[n_history - 4]});
    const bool at_rounding_floor = (out.last_update < ctx.solver.increment_tolerance &&
                                    check.residual <= std::sqrt(ctx.solver.residual_tolerance)) ||
                                   no_progress;
    const bool balanced = check.residual <= ctx.solver.residual_tolerance || at_rounding_floor;
    // Forces solved to a loose tolerance (far from balance, below) do not make a result: the
    // next iterate solves them tight.
    const bool contact_ok =
        !out.contact_loose && (out.contact_converged || out.contact_residual <= 10.0 * ctx.spec.tolerance);
    if ((it > 0 || cw.contacts.empty()) && balanced && check.max_penetration_mm <= ctx.spec.penetration_tolerance_mm &&
        contact_ok) {
      // Balanced, but not with a squeeze no push could make: such a state is not a result (a
      // capstan spreads exp(mu phi) times the push over many contacts, and a wedge of half-angle
      // a by 1 / (2 sin a), 29 at 1 deg, on one contact: 30 is beyond that).
      const double squeeze = squeeze_ratio(ctx, ws, cw, load_factor);
      if (squeeze > kMostSqueeze) {
        out.reason = fmt::format(
            "a contact presses {:.3g} times harder than the tool, guide and loads push: an undetermined squeeze of the "
            "cross-section between two walls", squeeze);
        return out;
      }
      out.converged = true;
      return out;
    }
    if (single && it == 1) {  // one linearisation per step: accept what it gave
      out.converged = true;
      return out;
    }
    if (!std::isfinite(check.residual) || check.residual > 1e12) {
      out.reason = fmt::format("residual {} after {} iterations", check.residual, it);
      return out;
    }
    if (it == ctx.solver.max_iterations) {
      out.reason = fmt::format("no convergence in {} iterations (residual {:.3e}, penetration {:.3e} mm{}{})", it,
                               check.residual, check.max_penetration_mm,
                               out.contact_converged ? "" : ", contact solve hit its iteration cap",
                               out.contact_loose ? ", the last contact forces solved loosely, as far from balance" : "");
      return out;
    }
    out.contact_converged = true;  // judged on this iteration's solve
    out.contact_residual = 0.0;
    out.contact_loose = false;
    // The contact forces are solved tighter than the out-of-balance force they must remove: a
    // solve that stops at its own tolerance when Newton is already below it leaves the forces
    // as they were, and Newton stalls a few times above its tolerance (it did, at 5e-6 against
    // 1e-6, in the built-in insertion at mu = 0.05 in the first turn). Far from balance they need
    // not be as tight as the scene's tolerance (an inexact Newton): the ridge capstan's contact
    // Newton stalled near 1e-7 at outer residuals of 1e-3 to 1e-2, and the sweeps after it spent
    // 1000 passes each to reach the scene's 1e-8. So the solve stops at 1e-2 of the residual (at
    // most kLoosestContactTolerance); such forces do not make a result (contact_ok above), and the
    // iterate after them, nearer balance, solves tight. The single linearisation's one solve is
    // its result: tight. So is the solve of an iterate already balanced, which waits only for its
    // forces: a scene's tolerance below a hundredth of the balanced residual left every solve
    // loose (1e-9 against the built-in insertion's 4.3e-7 at its first contact, which then
    // failed, as did every tolerance below 1e-8: results/pareto.md, "The other knobs").
    const double tight = std::min(ctx.spec.tolerance, std::max(1e-10, 1e-2 * check.residual));
    const ContactTolerance contact_tolerance{
        single || balanced ? tight : std::max(tight, std::min(kLoosestContactTolerance, 1e-2 * check.residual)),
        tight};
    // The residual of two iterations back, to 1e-6: the iterates cycle. A point on the crease of
    // two faces that are closest in turn is pushed out along one normal, then the other (a soft
    // array along the wall at mu = 0.05 swapped its 107 contacts' planes so, at a residual of 4.95,
    // for 30 iterations). Part of the update lands between the two and breaks it: halved at each
    // cycle found, to 1/16, and doubled back as the residual falls again.
    const std::size_t h = history.size();
    if (it >= 2 && std::abs(check.residual - history[h - 3]) <= 1e-6 * check.residual) {
      out.relaxation = std::max(0.5 * out.relaxation, 1.0 / 16.0);
      spdlog::debug("iterates cycle (residual {:.6e}, then {:.6e}); taking {} of the update", history[h - 3],
                    check.residual, out.relaxation);
    } else if (it >= 1 && check.residual < 0.5 * history[h - 2]) {
      out.relaxation = std::min(1.0, 2.0 * out.relaxation);
    }
    // Slow: the residual fell by less than half in the last iteration (the stabilised tangent's
    // linear rate), from the third iteration on. Only then is the true tangent's step tried: the
    // stabilised iterates stay on the stable branch they started from, and an exact Newton step
    // from the first iteration lands on unstable equilibria nearby (the seed's rod at mu = 0.05
    // went dynamic at 11.25 mm that way).
    out.slow = it >= 2 && check.residual > 0.5 * history[h - 2];
    if (!contact_newton_update(ctx, ws, cw, update_limit_mm, contact_tolerance, out)) {
      out.reason += fmt::format(" at iteration {}", it);
      return out;
    }
  }
}

}  // namespace cisim::contact_step
