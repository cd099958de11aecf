#pragma once
/// @file collision_points.hpp
/// @brief Where the implant is checked against the walls: material points along the centreline,
/// no farther apart than the local radius, and the proximity queries that find the walls near
/// them (skipping a point whose last distance, less its motion since, proves it far).

#include "engine/beam/beam_model.hpp"
#include "engine/geometry/surface_index.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace cisim {

/// Fixed material points of the implant: point k sits at fraction xi[k] of element element[k].
struct CollisionPoints {
  std::vector<int> element;
  std::vector<double> xi;         ///< 0 at node element, 1 at node element + 1
  std::vector<double> radius_mm;  ///< the implant's radius there (linear taper)
  int count() const { return static_cast<int>(element.size()); }
};

/// Points every `spacing_in_radii` local radii or closer along each element, from the first
/// free position after the clamp to the tip node (the clamped base node itself cannot move).
CollisionPoints sample_collision_points(const BeamModel& model, double spacing_in_radii);

/// Which surface a contact is with: the rigid walls or the basilar membrane's shell.
enum class ContactSurface : std::uint8_t { wall = 0, membrane = 1 };

/// A collision point near a wall: the wall's closest point, its contact frame, and the gap.
struct Contact {
  int point = -1;            ///< collision point index
  int element = -1;
  double xi = 0.0;
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();      ///< on the centreline
  Eigen::Vector3d wall_point_mm = Eigen::Vector3d::Zero();  ///< closest point of the wall
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();         ///< unit, from the wall toward the lumen
  Eigen::Vector3d tangent1 = Eigen::Vector3d::Zero();       ///< unit, normal x tangent1 = tangent2
  Eigen::Vector3d tangent2 = Eigen::Vector3d::Zero();
  double gap_mm = 0.0;        ///< signed distance to the wall minus the radius: < 0 penetrates
  SurfaceFeature feature = SurfaceFeature::none;
  int feature_index = -1;     ///< the feature's id in the SurfaceIndex (face: triangle)
  ContactSurface surface = ContactSurface::wall;
  /// Membrane only: the triangle's vertices and the contact point's barycentric weights in it
  /// (its force goes to them, and their motion moves the contact's surface point).
  std::array<int, 3> vertices{-1, -1, -1};
  std::array<double, 3> weights{0.0, 0.0, 0.0};
};

/// Per-run memory of the last query of each point, and counts of what was queried and skipped.
struct ProximityCache {
  std::vector<Eigen::Vector3d> queried_at_mm;  ///< centreline position at the last query
  std::vector<double> clearance_mm;            ///< lower bound of (distance - radius) there
  /// Unit direction from the closest wall point to the point at that query (zero: none found
  /// within the search, or not queried since the last reset): which way the clearance lies.
  std::vector<Eigen::Vector3d> clearance_normal;
  /// The side each point was last seen on: its centreline's signed distance to the wall there
  /// (NaN: not seen yet) and where it was. A reset keeps them: a side is a fact about a place.
  std::vector<double> seen_distance_mm;
  std::vector<Eigen::Vector3d> seen_at_mm;
  long long queries_made = 0;
  long long queries_skipped = 0;
  long long sides_kept = 0;  ///< "behind" answers overruled because the point cannot have crossed
  /// Forgets every point's skip bound (all are queried next time); sizes the side record.
  void reset(int points);
};

/// Positions of every collision point from the node positions (x, y, z arrays).
void collision_point_positions(const CollisionPoints& points, const double* x, const double* y, const double* z,
                               std::vector<Eigen::Vector3d>& out_mm);

/// Queries `wall` for every point not provably farther than radius + margin_mm from it, and fills
/// `contacts` (cleared first) with the points whose gap is below margin_mm, in point order.
/// A query searches radius + margin_mm + skin_mm, so a point found clear is skipped until it has
/// moved by skin_mm.
///
/// For the membrane (`surface`): the gap is to the membrane at rest; `reach_mm` (its largest
/// deflection) widens the search so that a point that has pushed the membrane beyond its rest
/// place still finds it; and a point whose closest feature is the membrane's rim gives no
/// contact row (the rim is attached to the walls, whose own query holds the implant there): it
/// is listed with feature == SurfaceFeature::none, a marker that the point is near. A centreline
/// point behind the membrane at rest by more than reach_mm gives no contact either: it cannot
/// have got there through the membrane.
///
/// For the wall, a point's side is also kept by continuity: the signed distance to a surface is
/// 1-Lipschitz, so a point seen in front at distance d0 cannot be behind at distance d1 after
/// moving less than d0 + d1. Such an answer (a fold or a crossed sheet of a segmented mesh seen
/// from the lumen) is taken as unsigned, like a rim: normal from the wall to the point.
void detect_contacts(const CollisionPoints& points, std::span<const Eigen::Vector3d> positions_mm,
                     const SurfaceIndex& wall, double margin_mm, double skin_mm, ProximityCache& cache,
                     std::vector<Contact>& contacts, ContactSurface surface = ContactSurface::wall,
                     double reach_mm = 0.0);

/// Moves contact c to its point's new centreline position p against the same plane (the gap to
/// it, the wall point slid along it), and returns the gap by which to judge whether the contact
/// still matters: the plane's, except for a rim of `surface` (an edge or a vertex of its open
/// boundary), whose own distance is returned. A plane through a rim is tighter than the rim
/// once the point has moved past it, and judged by the plane a point wedged between two rims
/// (the membrane's slot) would drop one at every iterate.
double relinearise_contact(Contact& c, const Eigen::Vector3d& p, const SurfaceIndex* surface);

/// A unit tangent basis (t1, t2) of the plane normal to n, chosen the same way for the same n.
void tangent_basis(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2);

}  // namespace cisim
