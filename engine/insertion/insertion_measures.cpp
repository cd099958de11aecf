/// @file insertion_measures.cpp
/// @brief What an insertion's increment measures: depth, push, forces, tip and angular depth.

#include "engine/insertion/insertion_run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cisim::insertion_run {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// Node i's position.
Eigen::Vector3d node(const AcceptedStep& s, std::size_t i) { return {s.x_mm[i], s.y_mm[i], s.z_mm[i]}; }

/// Largest distance from the insertion axis of the nodes behind the entry plane.
double outside_deflection_mm(const AcceptedStep& s, const CochleaModel& cochlea, const Eigen::Vector3d& axis) {
  double worst = 0.0;
  for (std::size_t i = 0; i < s.x_mm.size(); ++i) {
    const Eigen::Vector3d d = node(s, i) - cochlea.entry_point_mm;
    if (d.dot(cochlea.entry_tangent) >= 0.0) continue;  // inside the cochlea
    worst = std::max(worst, (d - d.dot(axis) * axis).norm());
  }
  return worst;
}

/// Angle (deg) between the tip's last segment and the segment `length_mm` of centreline behind it.
double tip_turn_deg(const AcceptedStep& s, double length_mm) {
  const std::size_t n = s.x_mm.size();
  if (n < 3) return 0.0;
  const Eigen::Vector3d tip_dir = (node(s, n - 1) - node(s, n - 2)).normalized();
  double along = 0.0;
  std::size_t i = n - 2;
  while (i > 0 && along < length_mm) {
    along += (node(s, i + 1) - node(s, i)).norm();
    --i;
  }
  const Eigen::Vector3d back_dir = (node(s, i + 1) - node(s, i)).normalized();
  return std::acos(std::clamp(tip_dir.dot(back_dir), -1.0, 1.0)) / kDeg;
}

}  // namespace

double outside_box_mm(const Eigen::Vector3d& p, const Eigen::Vector3d& low, const Eigen::Vector3d& high) {
  return (low - p).cwiseMax(p - high).cwiseMax(0.0).norm();
}

double polar_angle_rad(const CochleaModel& cochlea, const Eigen::Vector3d& p) {
  const Eigen::Vector3d& m = cochlea.modiolar_axis;
  const Eigen::Vector3d r0 = cochlea.entry_point_mm - cochlea.modiolus_origin_mm;
  Eigen::Vector3d e1 = r0 - r0.dot(m) * m;
  e1.normalize();
  // The spiral's sense: the entry tangent turns about +m or -m.
  const double sense = e1.cross(cochlea.entry_tangent).dot(m) >= 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d e2 = sense * m.cross(e1);
  const Eigen::Vector3d r = p - cochlea.modiolus_origin_mm;
  return std::atan2(r.dot(e2), r.dot(e1));
}

void record_increment(const InsertionModel& model, InsertionState& state, const AcceptedStep& step) {
  const InsertionSpec& spec = model.spec;
  InsertionResult& result = state.result;
  const ContactStepRecord& rec = step.record;
  InsertionIncrement inc;
  inc.depth_mm = rec.load_factor * spec.target_depth_mm;
  inc.time_s = inc.depth_mm / spec.speed_mm_s;
  inc.insertion_force_N = rec.base_reaction_force_N.dot(result.pose.axis);
  inc.guide_force_N = rec.guide_force_N.norm();
  inc.dynamic = rec.dynamic;
  inc.time_step_s = rec.time_step_s;
  inc.kinetic_energy_mJ = rec.kinetic_energy_mJ;
  inc.input_work_mJ = rec.input_work_mJ;
  inc.stored_energy_mJ = rec.stored_energy_mJ - rec.initial_energy_mJ;
  inc.wall_normal_force_N = rec.wall_normal_force_N;
  inc.wall_friction_force_N = rec.wall_friction_force_N;
  inc.wall_force_N = rec.wall_force_N;
  inc.contacts = rec.contacts;
  inc.tip_position_mm = rec.tip_position_mm;
  inc.tip_travel_mm = (rec.tip_position_mm - model.tip_start_mm).norm();
  const double angle = polar_angle_rad(model.cochlea, rec.tip_position_mm);
  double turn = angle - state.last_angle_rad;  // unwrap: increments turn the tip by far less than pi
  if (turn > std::numbers::pi) turn -= 2.0 * std::numbers::pi;
  if (turn < -std::numbers::pi) turn += 2.0 * std::numbers::pi;
  state.swept_rad += turn;
  state.last_angle_rad = angle;
  inc.angular_depth_deg = state.swept_rad / kDeg;
  inc.outside_deflection_mm = outside_deflection_mm(step, model.cochlea, result.pose.axis);
  inc.tip_turn_deg = tip_turn_deg(step, spec.fold_length_mm);
  inc.newton_iterations = rec.newton_iterations;
  inc.residual = rec.final_residual;
  inc.force_balance = rec.force_balance;
  inc.moment_balance = rec.moment_balance;
  inc.max_penetration_mm = rec.max_penetration_mm;
  inc.contact_iterations = rec.contact_iterations;
  inc.queries_made = rec.queries_made;
  inc.queries_skipped = rec.queries_skipped;
  inc.membrane_force_N = rec.membrane_normal_force_N;
  inc.membrane_max_contact_force_N = rec.membrane_max_contact_force_N;
  inc.membrane_max_deflection_mm = rec.membrane_max_deflection_mm;
  inc.membrane_max_stress_MPa = rec.membrane_max_stress_MPa;
  inc.membrane_contacts = rec.membrane_contacts;
  result.increments.push_back(inc);
  if (state.keep_frames) {
    for (std::size_t n = 0; n < step.x_mm.size(); ++n)
      result.frames_mm.insert(result.frames_mm.end(), {step.x_mm[n], step.y_mm[n], step.z_mm[n]});
    for (std::size_t v = 0; v + kShellDofs <= step.membrane_displacement.size(); v += kShellDofs)
      result.membrane_frames_mm.insert(result.membrane_frames_mm.end(), step.membrane_displacement.begin() + v,
                                       step.membrane_displacement.begin() + v + 3);
  }
  result.peak_insertion_force_N = std::max(result.peak_insertion_force_N, inc.insertion_force_N);
  result.peak_wall_force_N = std::max(result.peak_wall_force_N, inc.wall_normal_force_N);
  result.peak_membrane_force_N = std::max(result.peak_membrane_force_N, inc.membrane_force_N);
  result.peak_membrane_contact_force_N = std::max(result.peak_membrane_contact_force_N, inc.membrane_max_contact_force_N);
  result.max_membrane_deflection_mm = std::max(result.max_membrane_deflection_mm, inc.membrane_max_deflection_mm);
  result.max_membrane_stress_MPa = std::max(result.max_membrane_stress_MPa, inc.membrane_max_stress_MPa);
  if (model.membrane && inc.membrane_max_deflection_mm > model.scene.membrane.thickness_mm)
    ++result.membrane_beyond_linear_increments;  // the linear shell's range: deflections below its thickness
}

}  // namespace cisim::insertion_run
