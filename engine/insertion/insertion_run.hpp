#pragma once
/// @file insertion_run.hpp
/// @brief The stages of one insertion (internal to engine/insertion): what a run reads, what it
/// has measured, and the functions `run_insertion` calls after each accepted increment.
///
/// - insertion_measures.cpp: what an increment measures (depth, forces, tip, angular depth);
/// - outcome_rules.cpp: the stop rules, in the order insertion.hpp gives them;
/// - insertion.cpp: the tool's pose, its placement, and the run as a list of these stages.

#include "engine/insertion/insertion.hpp"

#include "engine/beam/beam_model.hpp"
#include "engine/beam/guide_tube.hpp"

#include <string>

namespace cisim::insertion_run {

/// What every increment of one insertion reads: the scene as given and as placed on the tool's
/// axis, and the geometry that every run of the cochlea shares.
struct InsertionModel {
  const BeamScene& scene;
  const InsertionSpec& spec;
  const CochleaModel& cochlea;
  const SurfaceIndex& wall;
  const MembraneGeometry* membrane;  ///< null: no membrane in the scene
  InsertionPose pose;
  BeamScene placed;                  ///< the implant on the axis, the tool's push as its load
  BeamModel beam;
  GuideTube guide;                   ///< the tool's tube, which ends free_length_mm before the entry
  Eigen::Vector3d tip_start_mm;      ///< the tip where the tool sets the array down
  Eigen::Vector3d wall_low_mm;       ///< the wall mesh's axis-aligned bounds: the lumen lies inside
  Eigen::Vector3d wall_high_mm;
  double tip_start_outside_mm;       ///< how far the tip starts outside those bounds (0: inside)
  double tip_radius_mm;

  InsertionModel(const BeamScene& scene, const CochleaModel& cochlea, const SurfaceIndex& wall,
                 const MembraneGeometry* membrane);
  /// The guide the solve holds the array in, or null (an unguided push).
  const GuideTube* guide_or_null() const { return spec.guide == "tube" ? &guide : nullptr; }
};

/// What one insertion has measured so far, and how it ended once decided.
struct InsertionState {
  InsertionResult result;
  bool keep_frames = false;
  double last_angle_rad = 0.0;  ///< the tip's polar angle at the last increment
  double swept_rad = 0.0;       ///< the angle it has swept, unwrapped
  bool decided = false;
};

/// The run's records, preallocated: no allocation in the step loop unless it cuts often.
InsertionState start_insertion(const InsertionModel& model, bool keep_frames);
/// Ends the run as `status` at `depth_mm`, for `reason`.
void decide(InsertionState& state, InsertionStatus status, std::string reason, double depth_mm);

// insertion_measures.cpp
/// Distance (mm) from `p` to the box [low, high]: 0 inside it.
double outside_box_mm(const Eigen::Vector3d& p, const Eigen::Vector3d& low, const Eigen::Vector3d& high);
/// Angle (rad) of `p` about the modiolar axis, in the plane normal to it, from the entry point.
double polar_angle_rad(const CochleaModel& cochlea, const Eigen::Vector3d& p);
/// Appends the accepted step's increment: depth, push, wall and membrane forces, tip, angular
/// depth, and with keep_frames its centreline and membrane.
void record_increment(const InsertionModel& model, InsertionState& state, const AcceptedStep& step);

// outcome_rules.cpp
/// The stop rules on the last increment: rupture, fold-over, buckle outside, force limit, the tip
/// gone from the cochlea, stall.
void apply_stop_rules(const InsertionModel& model, InsertionState& state, const AcceptedStep& step);
/// At the target depth: complete, folded over, or blocked with the tip not inside.
void decide_at_depth(const InsertionModel& model, InsertionState& state, const AcceptedStep& step);
/// A solve that ended undecided: blocked if the tip had stopped, else failed with the reason.
void decide_after_solve(const InsertionModel& model, InsertionState& state);

}  // namespace cisim::insertion_run
