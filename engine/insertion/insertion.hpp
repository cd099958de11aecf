#pragma once
/// @file insertion.hpp
/// @brief One simulated surgery: the tool pushes the implant into the cochlea at constant speed
/// along an insertion axis through the round window; every push increment is a quasi-static
/// equilibrium against the walls (Signorini + Coulomb); the run stops as soon as its outcome is
/// decided.
///
/// Tool. The tool holds the implant's base node (position and orientation) and moves it along
/// the insertion axis a. The whole implant is discretised once (no nodes appear as it goes in, so
/// the force history cannot jump when they would). With guide = "tube" (the default) the implant
/// runs through the tool's rigid guide on the axis, which ends free_length_mm before the entry
/// point (engine/beam/guide_tube.hpp): only what has come out of it is free, as when a
/// motorised tool or forceps hold the array near the round window. With guide = "none"
/// everything between the tool and the entry is free and can buckle. At the start the implant is straight along a with its tip start_gap_mm
/// before the entry point. a = cos(theta) t - sin(theta) e(phi): the tool comes from the side
/// e(phi) = cos(phi) e_out + sin(phi) m_perp, where m_perp is the modiolar axis made orthogonal
/// to t and e_out = t x m_perp points, in the basal turn's plane, out of the spiral (for a spiral
/// that turns about +m). At phi = 0 the implant comes from outside the spiral and heads for the
/// modiolar side of the entrance (theta = 85: nearly perpendicular to its wall); at phi = 90 it
/// comes from the apex side and heads for the floor; at phi = -90 for the roof, where the basilar
/// membrane is.
///
/// Placement. The tool is set down only where the implant, straight on the axis, clears the walls
/// by its own radius there over its whole length (in the guide or not); elsewhere the run ends
/// blocked at 0 mm, with where it would lie in the bone (a steep tool passes the window's rim).
///
/// Outcomes, checked after every accepted increment in this order (stop_rules = false keeps only
/// complete, fold-over at the depth, and failed):
///  - membrane rupture: one membrane contact's force exceeds [membrane] rupture_force_N, or the
///    membrane's largest von Mises stress exceeds rupture_stress_MPa (when that is set), or its
///    largest deflection exceeds rupture_deflection_mm;
///  - tip fold-over: the tip's tangent has turned by more than fold_angle_deg relative to the
///    centreline's tangent fold_length_mm behind it;
///  - buckled outside: a node outside the cochlea (behind the plane through the entry point
///    normal to t) lies more than buckle_deflection_mm off the insertion axis;
///  - blocked: the insertion force exceeds force_limit_N; or the tip has left the cochlea: it lies
///    farther outside the wall mesh's bounding box than it started by more than its diameter (it
///    missed the entrance, or went out through an opening of a cropped mesh, into the bone the
///    scene leaves out); or over the last stall_window_mm of tool advance the tip moved less than
///    stall_fraction of that advance;
///  - fold-over at the depth: the tool has advanced target_depth_mm with the tip folded as above
///    (a run without stop rules, or a tip preplaced folded, as the seed's fold-over case);
///  - complete: the tool has advanced target_depth_mm with the tip inside the cochlea (in front
///    of the entry plane and on the lumen side of the nearest wall; else blocked: a steep tool
///    can slide the tip off an open entrance, round_window_bone_mm = 0, and on outside the bone);
///  - failed: no equilibrium could be found, or the solver crept (16 increments in a row each
///    below step_mm / 64, contact_static_solver.hpp); the solver's reason is kept -- except right after
///    the tip stopped (over some last stretch of tool advance, 1 um or more, it moved less than
///    stall_fraction of it): that is blocked, with the solver's reason in its own.
///
/// Angular insertion depth: the angle the tip has swept about the modiolar axis (through the
/// modiolus origin) since the start, seen from the apex side, unwrapped across increments.

#include "engine/contact/contact_static_solver.hpp"
#include "engine/geometry/parametric_cochlea.hpp"
#include "engine/scene/scene.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cisim {

/// How an insertion ended.
enum class InsertionStatus { complete, blocked, buckled_outside, fold_over, membrane_rupture, failed };

/// "complete", "blocked", "buckled_outside", "fold_over", "membrane_rupture" or "failed".
const char* status_name(InsertionStatus status);

/// Where the tool starts and where it pushes.
struct InsertionPose {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< insertion axis a, unit, into the cochlea
  Eigen::Vector3d base_position_mm = Eigen::Vector3d::Zero();  ///< the tool's start: entry - (L + gap) a
  Eigen::Vector3d base_normal = Eigen::Vector3d::UnitY();      ///< the implant's roll: m made orthogonal to a
};

/// The insertion axis and the tool's start for `spec` into `cochlea`, for an implant of `length_mm`.
InsertionPose insertion_pose(const CochleaModel& cochlea, const InsertionSpec& spec, double length_mm);

/// The insertion angle and azimuth (deg) after tilting the axis of (angle_deg, azimuth_deg) by
/// tilt_deg toward tilt_direction_deg (0: toward larger angle, 90: toward larger azimuth), in the
/// entry frame of insertion_pose; the angle is capped at 89 deg, and an axis that crosses the entry
/// tangent comes out with a positive angle and the opposite azimuth. A study's tool tilt.
void tilt_insertion_axis(double angle_deg, double azimuth_deg, double tilt_deg, double tilt_direction_deg,
                         double& tilted_angle_deg, double& tilted_azimuth_deg);

/// One accepted push increment, in the engine's units (mm, N, deg).
struct InsertionIncrement {
  double depth_mm = 0.0;              ///< tool advance
  double time_s = 0.0;                ///< depth / speed
  double insertion_force_N = 0.0;     ///< axial reaction at the tool (what pushes the implant in)
  double guide_force_N = 0.0;         ///< magnitude of the guide tube's (lateral) force on the implant
  bool dynamic = false;               ///< an implicit time step (no equilibrium was near)
  double time_step_s = 0.0;           ///< its length; 0 for an equilibrium increment
  double kinetic_energy_mJ = 0.0;     ///< the implant's kinetic energy after a time step (N mm)
  double input_work_mJ = 0.0;         ///< the tool's work since the start (N mm)
  double stored_energy_mJ = 0.0;      ///< the energy held beyond the start's: strain, guide, membrane, motion (N mm)
  double wall_normal_force_N = 0.0;   ///< sum of the walls' normal forces
  double wall_friction_force_N = 0.0; ///< sum of the walls' friction force magnitudes
  Eigen::Vector3d wall_force_N = Eigen::Vector3d::Zero();  ///< the walls' resultant on the implant
  int contacts = 0;
  Eigen::Vector3d tip_position_mm = Eigen::Vector3d::Zero();
  double tip_travel_mm = 0.0;         ///< distance the tip moved since the start
  double angular_depth_deg = 0.0;
  double outside_deflection_mm = 0.0; ///< largest distance of an outside node from the axis
  double tip_turn_deg = 0.0;          ///< tip tangent against the tangent fold_length_mm behind
  int newton_iterations = 0;
  double residual = 0.0;
  double force_balance = 0.0;
  double moment_balance = 0.0;
  double max_penetration_mm = 0.0;
  int contact_iterations = 0;
  long long queries_made = 0, queries_skipped = 0;
  // The basilar membrane (zero when the scene has none).
  double membrane_force_N = 0.0;             ///< sum of the membrane's normal forces
  double membrane_max_contact_force_N = 0.0; ///< largest force of one membrane contact
  double membrane_max_deflection_mm = 0.0;   ///< largest displacement of the membrane
  double membrane_max_stress_MPa = 0.0;      ///< largest von Mises stress of the membrane
  int membrane_contacts = 0;
};

/// A whole insertion: outcome, per-increment record and the underlying solve.
struct InsertionResult {
  InsertionStatus status = InsertionStatus::failed;
  std::string reason;                 ///< why the run ended, in words with numbers and units
  double decided_at_depth_mm = 0.0;   ///< tool advance at which the outcome was decided
  double depth_mm = 0.0;              ///< tool advance reached
  double angular_depth_deg = 0.0;     ///< of the tip at the end
  double peak_insertion_force_N = 0.0;
  double peak_wall_force_N = 0.0;     ///< largest sum of normal forces
  bool has_membrane = false;          ///< the scene's implant met a membrane model (else the next are NaN)
  double peak_membrane_force_N = 0.0;           ///< largest sum of the membrane's normal forces
  double peak_membrane_contact_force_N = 0.0;   ///< largest force of one membrane contact
  double max_membrane_deflection_mm = 0.0;
  double max_membrane_stress_MPa = 0.0;
  /// Increments whose membrane deflected more than its thickness: beyond there a real membrane
  /// stiffens by stretching, which the linear shell leaves out, so its forces there are flagged.
  int membrane_beyond_linear_increments = 0;
  InsertionPose pose;
  std::vector<InsertionIncrement> increments;
  /// With keep_frames: every increment's node positions, increments x nodes x 3 (mm), row-major.
  std::vector<double> frames_mm;
  /// With keep_frames and a membrane: every increment's membrane displacement, increments x
  /// vertices x 3 (mm, the translations only), row-major.
  std::vector<double> membrane_frames_mm;
  ContactStaticResult solve;          ///< the steps, final state and contacts
};

/// The scene with its [base] and [load] set for the insertion's pose and push.
BeamScene insertion_scene(const BeamScene& scene, const InsertionPose& pose);

/// Runs the insertion of `scene` (which needs [insertion]) into `cochlea`, whose wall `wall` indexes;
/// with `keep_frames` the centreline of every increment is kept too (for ParaView). `membrane`:
/// the cochlea's membrane (build_membrane) when has_membrane(scene), else null.
InsertionResult run_insertion(const BeamScene& scene, const CochleaModel& cochlea, const SurfaceIndex& wall,
                              bool keep_frames = false, const MembraneGeometry* membrane = nullptr);

}  // namespace cisim
