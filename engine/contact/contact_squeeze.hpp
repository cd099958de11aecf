#pragma once
/// @file contact_squeeze.hpp
/// @brief The least squeeze at a collision point pressed against two or more walls.
///
/// Why. The cross-section is rigid, so the forces of several walls on one collision point reach
/// the implant only through their sum: a pinch (two planes facing each other) or a frictional
/// V-groove (two planes whose cones hold each other, as at mu >= 1 in a 96 deg groove) can carry
/// any self-balanced pair on top of what the push explains, at no cost in the equations (W of the
/// point's rows is singular along it). The contact solve then returns one of many, and the
/// built-in array wedged at mu = 1.0 showed 1.37 N on the walls under a 33 mN push, changing by
/// 3x from one 0.6 um step to the next. Of all the forces with the same sum that Coulomb allows,
/// the least (in norm) is the one a vanishing elastic compliance of the section selects, and the
/// one no history has to explain; it is what is kept.

#include <Eigen/Core>

#include <span>

namespace cisim {

/// One wall's force at a shared point: its frame rows (n, t1, t2) and its friction coefficient.
struct PointWallForce {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();  ///< world frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, from the wall toward the lumen
  double friction = 0.0;                              ///< Coulomb's mu (0: frictionless, the force stays normal)
};

/// What least_squeeze did.
struct SqueezeRelease {
  bool changed = false;
  double normal_before_N = 0.0;  ///< sum of the walls' normal forces before
  double normal_after_N = 0.0;   ///< ... and after
};

/// Replaces the forces by the least-norm set with the same sum, each in its friction cone (a
/// frictionless wall's on its normal), when that lowers the sum of the normal forces. The sum is
/// kept to round-off; every force stays in its cone (the new set is on the segment from the old
/// one to the Dykstra projection of zero onto the feasible set, as far along as the cones allow).
SqueezeRelease least_squeeze(std::span<PointWallForce> walls);

}  // namespace cisim
