/// @file contact_record.cpp
/// @brief What an accepted contact step records: the membrane's field, the balance, the force
/// sums and the contact counts.
#include "engine/contact/contact_step.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cisim::contact_step {

/// The membrane at an accepted step: its displacement field under the membrane contacts' forces
/// (one solve with the shared factor), largest deflection and stress. An increment with no
/// membrane contact does no membrane work: the linear membrane is then back at rest.
void record_membrane(ContactWorkspace& cw, int rows_per_contact, ContactStepRecord& rec) {
  MembraneState& state = *cw.membrane_state;
  if (rec.membrane_contacts == 0) {
    ++state.counters.idle_steps;
    if (state.max_deflection_mm > 0.0) std::fill(state.displacement.begin(), state.displacement.end(), 0.0);
    state.max_deflection_mm = 0.0;
    return;
  }
  ++state.counters.active_steps;
  std::fill(state.load.begin(), state.load.end(), 0.0);
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    if (c.surface != ContactSurface::membrane) continue;
    const Eigen::Vector3d f = contact_force(c, cw.force.data() + i * rows_per_contact, rows_per_contact);
    for (int a = 0; a < 3; ++a)
      for (int d = 0; d < 3; ++d) state.load[kShellDofs * c.vertices[a] + d] -= c.weights[a] * f[d];  // on the membrane
  }
  state.solve_field(state.load, state.displacement);
  double largest = 0.0;
  for (int v = 0; v < state.model().vertex_count(); ++v) {
    const double* u = state.displacement.data() + kShellDofs * v;
    largest = std::max(largest, std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
  }
  state.max_deflection_mm = largest;
  rec.membrane_max_deflection_mm = largest;
  rec.membrane_max_stress_MPa = state.model().max_von_mises_MPa(state.displacement);
}

Eigen::Vector3d tool_reaction_force_N(const BeamWorkspace& ws, const ContactWorkspace& cw, int rows_per_contact) {
  Eigen::Vector3d f(ws.element_force(0, 0), ws.element_force(0, 1), ws.element_force(0, 2));
  // A contact on the first element puts (1 - xi) of its force on the clamped node: the clamp
  // takes that part directly, so the tool feels the element's force less it (its moment about
  // the base node is zero).
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    if (c.element != 0) continue;
    f -= (1.0 - c.xi) * contact_force(c, cw.force.data() + i * rows_per_contact, rows_per_contact);
  }
  return f;
}

/// Fills a step record's balance, force sums and contact counts from the accepted iterate.
void record_diagnostics(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor,
                        ContactStepRecord& rec) {
  evaluate_elements(ctx.model, ws, false);
  const int k = ctx.rows_per_contact;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  const Eigen::Vector3d base(ws.x[0], ws.y[0], ws.z[0]);
  const int tip = ws.element_count;
  const Eigen::Vector3d tip_point(ws.x[tip], ws.y[tip], ws.z[tip]);
  double largest_N = ctx.tip_load.head<3>().norm() * load_factor;
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    const double* lambda = cw.force.data() + i * k;
    const Eigen::Vector3d f = contact_force(c, lambda, k);
    force += f;
    moment += (cw.positions_mm[c.point] - base).cross(f);
    const double tangential = k == 3 ? std::hypot(lambda[1], lambda[2]) : 0.0;
    if (c.surface == ContactSurface::membrane) {
      rec.membrane_force_N += f;
      rec.membrane_normal_force_N += lambda[0];
      rec.membrane_max_contact_force_N = std::max(rec.membrane_max_contact_force_N, f.norm());
      if (lambda[0] > 0.0) ++rec.membrane_contacts;
    } else {
      rec.wall_force_N += f;
      rec.wall_normal_force_N += lambda[0];
      rec.wall_friction_force_N += tangential;
    }
    largest_N = std::max(largest_N, f.norm());
    if (lambda[0] > 0.0) {
      ++rec.contacts;
      const contact::ContactStatus s = contact::classify_contact(lambda[0], tangential, ctx.spec.friction);
      if (s == contact::ContactStatus::stick) ++rec.stick;
      if (s == contact::ContactStatus::slip) ++rec.slip;
    }
    rec.max_penetration_mm = std::max(rec.max_penetration_mm, -true_gap_mm(cw, i));
    rec.max_cone_violation = std::max(rec.max_cone_violation, tangential - ctx.spec.friction * lambda[0]);
  }
  if (cw.membrane) record_membrane(cw, k, rec);
  rec.base_reaction_force_N = tool_reaction_force_N(ws, cw, k);
  for (int d = 0; d < 3; ++d) rec.base_reaction_moment_N_mm[d] = ws.element_force(0, 3 + d);
  if (ctx.guide) {  // the tube's lateral hold, in the balance like any other support
    const GuideReaction g = guide_reaction(*ctx.guide, ws, base);
    rec.guide_force_N = g.force_N;
    rec.guide_moment_N_mm = g.moment_N_mm;
    rec.guide_held_nodes = g.held_nodes;
    force += g.force_N;
    moment += g.moment_N_mm;
    largest_N = std::max(largest_N, g.force_N.norm());
  }
  if (ctx.time_step) {  // a time step: the inertia and damping forces are in the balance (d'Alembert)
    Eigen::Vector3d f = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
    inertia_resultant(*ctx.inertia, *ctx.time_step, *ctx.velocity, ws, base, f, m);
    force -= f;
    moment -= m;
  }
  largest_N = std::max({largest_N, rec.base_reaction_force_N.norm(), ctx.force_scale_N});
  const Eigen::Vector3d tip_force = load_factor * ctx.tip_load.head<3>();
  const Eigen::Vector3d tip_moment = load_factor * ctx.tip_load.tail<3>();
  rec.force_balance = (rec.base_reaction_force_N + tip_force + force).norm() / largest_N;  // walls and membrane
  rec.moment_balance =
      (rec.base_reaction_moment_N_mm + (tip_point - base).cross(tip_force) + tip_moment + moment).norm() /
      (largest_N * ctx.model.length_mm);
  rec.max_cone_violation = std::max(0.0, rec.max_cone_violation) / largest_N;
  rec.max_penetration_mm = std::max(0.0, rec.max_penetration_mm);
  rec.base_position_mm = base;
  rec.tip_position_mm = tip_point;
}

}  // namespace cisim::contact_step
