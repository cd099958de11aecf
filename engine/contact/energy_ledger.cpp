/// @file energy_ledger.cpp
/// @brief The energy audit of accepted states: work in, energy held.
#include "engine/contact/energy_ledger.hpp"

#include "engine/beam/guide_tube.hpp"

namespace cisim::contact_step {
namespace {

Eigen::Vector3d node_position(const BeamWorkspace& ws, int i) { return {ws.x[i], ws.y[i], ws.z[i]}; }
Eigen::Quaterniond node_rotation(const BeamWorkspace& ws, int i) { return {ws.qw[i], ws.qx[i], ws.qy[i], ws.qz[i]}; }

/// The spatial rotation vector taking `from` to `to` (rad).
Eigen::Vector3d rotation_between(const Eigen::Quaterniond& from, const Eigen::Quaterniond& to) {
  const Eigen::AngleAxisd r(to * from.conjugate());
  return r.angle() * r.axis();
}

/// Work of a wrench along a motion, by the trapezoid: 1/2 (w0 + w1) . (dx, dtheta).
double trapezoid_work(const Vector6& w0, const Vector6& w1, const Eigen::Vector3d& dx, const Eigen::Vector3d& dtheta) {
  const Vector6 mean = 0.5 * (w0 + w1);
  return mean.head<3>().dot(dx) + mean.tail<3>().dot(dtheta);
}

}  // namespace

double strain_energy_mJ(const BeamWorkspace& ws) {
  double sum = 0.0;
  for (double e : ws.energy) sum += e;
  return sum;
}

double membrane_energy_mJ(const ContactWorkspace& cw, int rows_per_contact) {
  if (!cw.membrane) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    if (c.surface != ContactSurface::membrane) continue;
    const Eigen::Vector3d on_implant = contact_force(c, cw.force.data() + i * rows_per_contact, rows_per_contact);
    sum += 0.5 * (-on_implant).dot(membrane_point_displacement(c, cw.membrane_state->displacement));
  }
  return sum;
}

void start_ledger(EnergyLedger& ledger, const StepContext& ctx, const BeamWorkspace& ws) {
  const int tip = ws.element_count;
  ledger = EnergyLedger{};
  ledger.initial_stored_mJ = strain_energy_mJ(ws) + (ctx.guide ? guide_energy_mJ(*ctx.guide, ws) : 0.0);
  ledger.base_mm = node_position(ws, 0);
  ledger.tip_mm = node_position(ws, tip);
  ledger.base_rotation = node_rotation(ws, 0);
  ledger.tip_rotation = node_rotation(ws, tip);
  for (int d = 0; d < 6; ++d) ledger.clamp_wrench[d] = ws.element_force(0, d);
}

void audit_step(EnergyLedger& ledger, const StepContext& ctx, const BeamWorkspace& ws, const ContactWorkspace& cw,
                double load_factor, ContactStepRecord& rec) {
  const int tip = ws.element_count;
  Vector6 clamp, tip_load = load_factor * ctx.tip_load;
  clamp << rec.base_reaction_force_N, rec.base_reaction_moment_N_mm;
  const Eigen::Vector3d base = node_position(ws, 0), tip_point = node_position(ws, tip);
  const Eigen::Quaterniond base_rotation = node_rotation(ws, 0), tip_rotation = node_rotation(ws, tip);
  ledger.work_mJ += trapezoid_work(ledger.clamp_wrench, clamp, base - ledger.base_mm,
                                   rotation_between(ledger.base_rotation, base_rotation));
  ledger.work_mJ += trapezoid_work(ledger.tip_wrench, tip_load, tip_point - ledger.tip_mm,
                                   rotation_between(ledger.tip_rotation, tip_rotation));
  ledger.base_mm = base;
  ledger.tip_mm = tip_point;
  ledger.base_rotation = base_rotation;
  ledger.tip_rotation = tip_rotation;
  ledger.clamp_wrench = clamp;
  ledger.tip_wrench = tip_load;
  rec.input_work_mJ = ledger.work_mJ;
  rec.initial_energy_mJ = ledger.initial_stored_mJ;
  rec.stored_energy_mJ = strain_energy_mJ(ws) + (ctx.guide ? guide_energy_mJ(*ctx.guide, ws) : 0.0) +
                         membrane_energy_mJ(cw, ctx.rows_per_contact) + rec.kinetic_energy_mJ;
}

}  // namespace cisim::contact_step
