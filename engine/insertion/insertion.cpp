/// @file insertion.cpp
/// @brief The insertion: the tool's pose and placement, and the run as a list of stages.

#include "engine/insertion/insertion.hpp"

#include "engine/insertion/insertion_run.hpp"

#include "engine/beam/beam_model.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace cisim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The modiolar axis made orthogonal to the entry tangent (unit).
Eigen::Vector3d modiolar_perpendicular(const CochleaModel& cochlea) {
  const Eigen::Vector3d& t = cochlea.entry_tangent;
  return (cochlea.modiolar_axis - cochlea.modiolar_axis.dot(t) * t).normalized();
}

/// The implant's radius at `from_tip_mm` behind its tip (sections run from base to tip; mm).
double radius_from_tip_mm(const ImplantSpec& implant, double from_tip_mm) {
  double from_base = implant_length_mm(implant) - from_tip_mm;
  for (const SectionSpec& sec : implant.sections) {
    if (from_base <= sec.length_mm || &sec == &implant.sections.back()) {
      const double f = std::clamp(from_base / sec.length_mm, 0.0, 1.0);
      return 0.5 * (sec.diameter_start_mm + f * (sec.diameter_end_mm - sec.diameter_start_mm));
    }
    from_base -= sec.length_mm;
  }
  return 0.0;
}

/// Where the implant, straight on the axis as the tool places it, comes closer to the wall than
/// its own radius there, or lies behind it: the distance behind the entry point (mm) and the
/// centreline's distance to the wall there, negative behind it; a negative distance behind the
/// entry when it is clear everywhere. Such a tool would start with the array in the bone (the
/// guide's or the clamp's hold would keep it there), which no surgery can do. The side is the
/// contact search's own (collision_points.cpp): within the radius, the margin and the skin of a
/// wall, behind it is inside the bone, whatever the depth (beside an open rim the distance is
/// unsigned). A lumen-only CT mesh has bone round it, not the middle ear: at 84 deg the straight
/// array lay 3.4 mm behind its outer face, and the first contact solve diverged (the 1024-run
/// stress map). The tip is checked too: a 2.64 mm tip at the CT cochlea's entry point started
/// 21 um inside its wall, and the first solve pushed it out with energy no push had put in.
std::pair<double, double> placed_in_wall(const ImplantSpec& implant, const InsertionSpec& spec,
                                         const Eigen::Vector3d& entry_mm, const Eigen::Vector3d& axis,
                                         const SurfaceIndex& wall, double margin_mm) {
  constexpr double sample_mm = 0.05;
  const double length_mm = implant_length_mm(implant);
  double thickest_mm = 0.0;  // the contact search's skin is the largest radius (load_stepping.cpp)
  for (double from_tip = 0.0; from_tip <= length_mm + 1e-9; from_tip += sample_mm)
    thickest_mm = std::max(thickest_mm, radius_from_tip_mm(implant, from_tip));
  const double skin_mm = std::max(margin_mm, thickest_mm);
  for (double from_tip = 0.0; from_tip <= length_mm + 1e-9; from_tip += sample_mm) {
    const double back = spec.start_gap_mm + from_tip, radius_mm = radius_from_tip_mm(implant, from_tip);
    const SurfaceHit hit = wall.closest_point(entry_mm - back * axis, radius_mm + margin_mm + skin_mm);
    if (!hit.found) continue;
    const double distance_mm =
        wall.on_boundary(hit.feature, hit.feature_index) ? hit.distance_mm : hit.signed_distance_mm;
    if (distance_mm < radius_mm) return {back, distance_mm};
  }
  return {-1.0, 0.0};
}

}  // namespace

const char* status_name(InsertionStatus status) {
  switch (status) {
    case InsertionStatus::complete: return "complete";
    case InsertionStatus::blocked: return "blocked";
    case InsertionStatus::buckled_outside: return "buckled_outside";
    case InsertionStatus::fold_over: return "fold_over";
    case InsertionStatus::membrane_rupture: return "membrane_rupture";
    case InsertionStatus::failed: return "failed";
  }
  return "failed";
}

InsertionPose insertion_pose(const CochleaModel& cochlea, const InsertionSpec& spec, double length_mm) {
  const Eigen::Vector3d& t = cochlea.entry_tangent;
  const Eigen::Vector3d m_perp = modiolar_perpendicular(cochlea);
  const Eigen::Vector3d e_out = t.cross(m_perp);
  const double theta = spec.angle_deg * kDeg, phi = spec.azimuth_deg * kDeg;
  const Eigen::Vector3d side = std::cos(phi) * e_out + std::sin(phi) * m_perp;
  InsertionPose pose;
  pose.axis = (std::cos(theta) * t - std::sin(theta) * side).normalized();
  pose.base_position_mm = cochlea.entry_point_mm - (length_mm + spec.start_gap_mm) * pose.axis;
  // The roll: the modiolar axis, made orthogonal to the insertion axis (never parallel to it:
  // theta <= 89 deg keeps a within 89 deg of t, which is orthogonal to m_perp).
  pose.base_normal = (m_perp - m_perp.dot(pose.axis) * pose.axis).normalized();
  return pose;
}

void tilt_insertion_axis(double angle_deg, double azimuth_deg, double tilt_deg, double tilt_direction_deg,
                         double& tilted_angle_deg, double& tilted_azimuth_deg) {
  // In the entry frame (t, e_out, m_perp) the axis is a = (cos th, -sin th cos ph, -sin th sin ph)
  // (insertion_pose); u_th and u_ph are the unit directions in which th and ph grow.
  const double th = angle_deg * kDeg, ph = azimuth_deg * kDeg;
  const double a[3] = {std::cos(th), -std::sin(th) * std::cos(ph), -std::sin(th) * std::sin(ph)};
  const double u_th[3] = {-std::sin(th), -std::cos(th) * std::cos(ph), -std::cos(th) * std::sin(ph)};
  const double u_ph[3] = {0.0, std::sin(ph), -std::cos(ph)};
  const double d = tilt_deg * kDeg, psi = tilt_direction_deg * kDeg;
  double b[3];
  for (int k = 0; k < 3; ++k) {
    b[k] = std::cos(d) * a[k] + std::sin(d) * (std::cos(psi) * u_th[k] + std::sin(psi) * u_ph[k]);
  }
  const double th_new = std::acos(std::clamp(b[0], -1.0, 1.0));
  tilted_angle_deg = std::min(th_new / kDeg, 89.0);
  const double lateral = std::hypot(b[1], b[2]);
  tilted_azimuth_deg = lateral < 1e-12 ? azimuth_deg : std::atan2(-b[2], -b[1]) / kDeg;
}

BeamScene insertion_scene(const BeamScene& scene, const InsertionPose& pose) {
  BeamScene s = scene;
  s.base.position_mm = pose.base_position_mm;
  s.base.axis = pose.axis;
  s.base.normal = pose.base_normal;
  s.load = LoadSpec{};
  s.load.base_displacement_mm = scene.insertion.target_depth_mm * pose.axis;
  s.load.steps = std::max(1, static_cast<int>(std::ceil(scene.insertion.target_depth_mm / scene.insertion.step_mm - 1e-9)));
  // The force limit stops the run at the first increment past it: the steps land on it, within
  // 2 %, instead of reporting a run "blocked at 100 mN" that peaked at 145 (or at 48,942).
  if (scene.insertion.stop_rules) {
    s.load.tool_force_cap_N = scene.insertion.force_limit_N;
    s.load.tool_force_axis = pose.axis;
  }
  s.solver.duration_s = scene.insertion.target_depth_mm / scene.insertion.speed_mm_s;  // dynamics run in real time
  return s;
}

namespace insertion_run {

InsertionModel::InsertionModel(const BeamScene& scene_in, const CochleaModel& cochlea_in, const SurfaceIndex& wall_in,
                               const MembraneGeometry* membrane_in)
    : scene(scene_in),
      spec(scene_in.insertion),
      cochlea(cochlea_in),
      wall(wall_in),
      membrane(membrane_in),
      pose(insertion_pose(cochlea_in, scene_in.insertion, implant_length_mm(scene_in.implant))),
      placed(insertion_scene(scene_in, pose)),
      beam(build_beam_model(placed.implant, placed.base)),
      tip_start_mm(cochlea_in.entry_point_mm - scene_in.insertion.start_gap_mm * pose.axis),
      wall_low_mm(Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())),
      wall_high_mm(-wall_low_mm),
      tip_radius_mm(radius_from_tip_mm(scene_in.implant, 0.0)) {
  for (const Eigen::Vector3d& v : wall.mesh().vertices_mm) {
    wall_low_mm = wall_low_mm.cwiseMin(v);
    wall_high_mm = wall_high_mm.cwiseMax(v);
  }
  tip_start_outside_mm = outside_box_mm(tip_start_mm, wall_low_mm, wall_high_mm);
  // The tool's guide tube ends free_length_mm before the entry point, on the insertion axis.
  if (spec.guide == "tube") guide = make_guide_tube(beam, cochlea.entry_point_mm - spec.free_length_mm * pose.axis, pose.axis);
}

InsertionState start_insertion(const InsertionModel& model, bool keep_frames) {
  InsertionState state;
  InsertionResult& result = state.result;
  result.pose = model.pose;
  // Room for every nominal increment and as many cut ones: the observer then does not allocate
  // in the step loop unless the solve cuts more often than that.
  result.increments.reserve(2 * static_cast<std::size_t>(model.placed.load.steps));
  if (keep_frames) result.frames_mm.reserve(result.increments.capacity() * 3 * (model.beam.elements.count() + 1));
  if (keep_frames && model.membrane)
    result.membrane_frames_mm.reserve(result.increments.capacity() * 3 * model.membrane->model.vertex_count());
  result.has_membrane = model.membrane != nullptr;
  state.keep_frames = keep_frames;
  state.last_angle_rad = polar_angle_rad(model.cochlea, model.tip_start_mm);
  return state;
}

void decide(InsertionState& state, InsertionStatus status, std::string reason, double depth_mm) {
  state.result.status = status;
  state.result.reason = std::move(reason);
  state.result.decided_at_depth_mm = depth_mm;
  state.decided = true;
}

namespace {

/// A tool that cannot stand where the scene puts it: the run is blocked at 0 mm, nothing enters.
bool refuse_placement(const InsertionModel& model, InsertionState& state) {
  const InsertionSpec& spec = model.spec;
  const auto [back_mm, gap_mm] = placed_in_wall(model.scene.implant, spec, model.cochlea.entry_point_mm,
                                                model.pose.axis, model.wall, model.scene.contact.margin_mm);
  if (back_mm < 0.0) return false;
  const double from_tip_mm = back_mm - spec.start_gap_mm;
  decide(state, InsertionStatus::blocked,
         fmt::format("the tool cannot be placed: {:.2f} mm before the entry point ({}) the straight array {} "
                     "(it would start in the bone)",
                     back_mm,
                     spec.guide != "tube"                  ? "unguided"
                     : back_mm <= spec.free_length_mm + 1e-9 ? "the guide's free stretch"
                                                           : "inside the guide",
                     gap_mm < 0.0 ? fmt::format("lies {:.3f} mm behind the wall", -gap_mm)
                                  : fmt::format("passes {:.3f} mm from the wall, closer than its radius there, {:.3f} mm",
                                                gap_mm, radius_from_tip_mm(model.scene.implant, from_tip_mm))),
         0.0);
  return true;
}

/// The run's result, with its final depths.
InsertionResult finish_insertion(InsertionState& state) {
  InsertionResult& result = state.result;
  if (!result.increments.empty()) {
    result.depth_mm = result.increments.back().depth_mm;
    result.angular_depth_deg = result.increments.back().angular_depth_deg;
  }
  return std::move(result);
}

}  // namespace
}  // namespace insertion_run

InsertionResult run_insertion(const BeamScene& scene, const CochleaModel& cochlea, const SurfaceIndex& wall,
                              bool keep_frames, const MembraneGeometry* membrane) {
  using namespace insertion_run;
  const InsertionModel model(scene, cochlea, wall, membrane);  // the tool's pose, the placed array, the guide
  InsertionState state = start_insertion(model, keep_frames);  // this run's records, preallocated
  if (refuse_placement(model, state)) return std::move(state.result);  // it would start in the bone
  const StepObserver after_each_increment = [&](const AcceptedStep& step) {
    record_increment(model, state, step);  // depth, push, wall and membrane forces, tip, angular depth
    apply_stop_rules(model, state, step);  // rupture, fold-over, buckle outside, force limit, gone, stall
    decide_at_depth(model, state, step);   // at the target depth: complete, folded, or not inside
    return !state.decided;
  };
  // The push, increment by increment (the step's own stages: contact_static_solver.cpp).
  state.result.solve = solve_contact_static(model.beam, model.placed.load, model.placed.solver, model.placed.contact,
                                            wall, after_each_increment, membrane, model.guide_or_null());
  decide_after_solve(model, state);  // blocked if the tip had stopped, else failed with the reason
  return finish_insertion(state);
}

}  // namespace cisim
