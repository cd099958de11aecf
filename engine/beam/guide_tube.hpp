#pragma once
/// @file guide_tube.hpp
/// @brief The insertion tool's guide: a rigid, straight, frictionless tube on the insertion axis
/// through which the tool feeds the implant. It ends at `tip_mm`; the part of the implant behind
/// that end is held on the axis, pointing along it, and only what has come out is free.
///
/// How it acts. Every free node behind the guide's end (axial coordinate <= 0 from the end, in a
/// contiguous run from the clamp) is held by a bilateral penalty: its offset from the axis and
/// the lateral part of its tangent d1 are pulled to zero. The point of the centreline that is
/// exactly at the guide's end (on the element that crosses it, interpolated linearly) is held the
/// same way, with a share of the penalty equal to its fraction along that element, so that a node
/// leaving the tube is released gradually and the force history does not jump when it does. The tube has no clearance and no friction: axial motion is free, so the
/// insertion force is what the tool pushes with, and the guide's reaction is lateral force and
/// bending moment only. The penalty is 1e3 times the stiffest element's axial stiffness over its
/// length (and the same for bending over the length): a held node strays about 1e-6 mm per mN.

#include "engine/beam/beam_model.hpp"
#include "engine/beam/beam_workspace.hpp"

#include <Eigen/Core>

namespace cisim {

/// The guide of one run (read-only).
struct GuideTube {
  Eigen::Vector3d tip_mm = Eigen::Vector3d::Zero();  ///< where the implant leaves the tube
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   ///< unit, the feed direction
  double lateral_stiffness_N_mm = 0.0;               ///< penalty on a held point's offset
  double angular_stiffness_N_mm = 0.0;               ///< penalty on a held tangent's lateral part (N*mm/rad)
};

/// The guide for `model` ending at `tip_mm`, feeding along `axis`, with its penalties.
GuideTube make_guide_tube(const BeamModel& model, const Eigen::Vector3d& tip_mm, const Eigen::Vector3d& axis);

/// What the guide does to the implant at the current configuration.
struct GuideReaction {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();      ///< its resultant force on the implant
  Eigen::Vector3d moment_N_mm = Eigen::Vector3d::Zero();  ///< its moment about `about_mm`
  int held_nodes = 0;                                     ///< free nodes inside the tube
};

/// Adds the guide's part of the residual (the gradient of its penalty energy) to ws.residual.
void add_guide_residual(const GuideTube& guide, BeamWorkspace& ws);
/// The penalty's energy, 1/2 k |offset|^2 + 1/2 k_a |lateral|^2 over the held points, N mm.
double guide_energy_mJ(const GuideTube& guide, const BeamWorkspace& ws);

/// Adds the guide's stiffness (Gauss-Newton: exact where the held points are on the axis) to
/// ws.stiffness; it couples only neighbouring nodes, so the tangent stays block tridiagonal.
void add_guide_stiffness(const GuideTube& guide, BeamWorkspace& ws);

/// The guide's force and moment (about `about_mm`) on the implant at the current configuration.
GuideReaction guide_reaction(const GuideTube& guide, const BeamWorkspace& ws, const Eigen::Vector3d& about_mm);

}  // namespace cisim
