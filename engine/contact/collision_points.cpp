/// @file collision_points.cpp
/// @brief Collision-point sampling, conservative query skipping and contact detection.

#include "engine/contact/collision_points.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cisim {

CollisionPoints sample_collision_points(const BeamModel& model, double spacing_in_radii) {
  const BeamElements& el = model.elements;
  CollisionPoints points;
  for (int e = 0; e < el.count(); ++e) {
    const double r0 = 0.5 * el.diameter_start_mm[e], r1 = 0.5 * el.diameter_end_mm[e];
    // The spacing follows the smaller radius of the element, so it is never coarser than local.
    const double spacing_mm = spacing_in_radii * std::min(r0, r1);
    const int pieces = std::max(1, static_cast<int>(std::ceil(el.rest_length_mm[e] / spacing_mm - 1e-9)));
    // Points at xi = j / pieces; the clamped node (element 0, xi 0) cannot move and is left out;
    // the last element also gets its tip node.
    const int last = e + 1 == el.count() ? pieces : pieces - 1;
    for (int j = e == 0 ? 1 : 0; j <= last; ++j) {
      const double xi = static_cast<double>(j) / pieces;
      points.element.push_back(e);
      points.xi.push_back(xi);
      points.radius_mm.push_back(r0 + xi * (r1 - r0));
    }
  }
  return points;
}

void ProximityCache::reset(int points) {
  queried_at_mm.assign(points, Eigen::Vector3d::Zero());
  clearance_mm.assign(points, -std::numeric_limits<double>::infinity());
  clearance_normal.assign(points, Eigen::Vector3d::Zero());
  if (seen_distance_mm.size() != static_cast<std::size_t>(points)) {
    seen_distance_mm.assign(points, std::numeric_limits<double>::quiet_NaN());
    seen_at_mm.assign(points, Eigen::Vector3d::Zero());
  }
}

void collision_point_positions(const CollisionPoints& points, const double* x, const double* y, const double* z,
                               std::vector<Eigen::Vector3d>& out_mm) {
  out_mm.resize(points.count());
  for (int k = 0; k < points.count(); ++k) {
    const int a = points.element[k], b = a + 1;
    const double s = points.xi[k];
    out_mm[k] = Eigen::Vector3d((1.0 - s) * x[a] + s * x[b], (1.0 - s) * y[a] + s * y[b], (1.0 - s) * z[a] + s * z[b]);
  }
}

void tangent_basis(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  // Cross with the coordinate axis least aligned with n: never near-parallel.
  int axis = 0;
  if (std::abs(n.y()) < std::abs(n[axis])) axis = 1;
  if (std::abs(n.z()) < std::abs(n[axis])) axis = 2;
  t1 = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
  t2 = n.cross(t1);
}

namespace {

/// Barycentric weights of p in triangle (a, b, c), clamped onto the triangle (p on it or on its
/// border, as a closest point is); (1, 0, 0) for a degenerate triangle.
std::array<double, 3> barycentric_weights(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          const Eigen::Vector3d& p) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, d = p - a;
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2), det = d11 * d22 - d12 * d12;
  if (!(det > 0.0)) return {1.0, 0.0, 0.0};
  const double v = std::clamp((d22 * e1.dot(d) - d12 * e2.dot(d)) / det, 0.0, 1.0);
  const double w = std::clamp((d11 * e2.dot(d) - d12 * e1.dot(d)) / det, 0.0, 1.0 - v);
  return {1.0 - v - w, v, w};
}

}  // namespace

double relinearise_contact(Contact& c, const Eigen::Vector3d& p, const SurfaceIndex* surface) {
  // The row: the same plane, the gap to it, the wall point slid along it.
  const double radius_mm = (c.centre_mm - c.wall_point_mm).dot(c.normal) - c.gap_mm;
  const Eigen::Vector3d move = p - c.centre_mm;
  const double normal_move = c.normal.dot(move);
  c.gap_mm += normal_move;
  c.wall_point_mm += move - normal_move * c.normal;
  c.centre_mm = p;
  // Whether to keep it: a rim (an edge or vertex of the open boundary) is measured as itself.
  const bool rim = surface != nullptr && (c.feature == SurfaceFeature::edge || c.feature == SurfaceFeature::vertex) &&
                   surface->on_boundary(c.feature, c.feature_index);
  if (!rim) return c.gap_mm;
  const TriangleMesh& mesh = surface->mesh();
  Eigen::Vector3d q;
  if (c.feature == SurfaceFeature::vertex) {
    q = mesh.vertices_mm[c.feature_index];
  } else {
    const auto ends = surface->edge(c.feature_index);
    const Eigen::Vector3d a = mesh.vertices_mm[ends[0]], b = mesh.vertices_mm[ends[1]];
    const double length2 = (b - a).squaredNorm();
    const double t = length2 > 0.0 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
    q = a + t * (b - a);
  }
  return (p - q).norm() - radius_mm;
}

void detect_contacts(const CollisionPoints& points, std::span<const Eigen::Vector3d> positions_mm,
                     const SurfaceIndex& wall, double margin_mm, double skin_mm, ProximityCache& cache,
                     std::vector<Contact>& contacts, ContactSurface surface, double reach_mm) {
  const bool membrane = surface == ContactSurface::membrane;
  contacts.clear();
  for (int k = 0; k < points.count(); ++k) {
    const Eigen::Vector3d& p = positions_mm[k];
    // Conservative skip: the wall was at least clearance away, and the point has moved less.
    const double moved_mm = (p - cache.queried_at_mm[k]).norm();
    if (cache.clearance_mm[k] - moved_mm > margin_mm) {
      ++cache.queries_skipped;
      continue;
    }
    ++cache.queries_made;
    const double r = points.radius_mm[k];
    const SurfaceHit hit = wall.closest_point(p, r + margin_mm + skin_mm + reach_mm);
    cache.queried_at_mm[k] = p;
    // At an open rim (the round window, a hole of a segmented mesh) "behind the wall" means
    // nothing: a point whose closest feature is the rim is beside the opening, and the implant's
    // body only must not cross the rim itself. The distance is unsigned there, the normal from
    // the rim to the point.
    bool unsigned_side = hit.found && wall.on_boundary(hit.feature, hit.feature_index);
    if (hit.found && !membrane && !unsigned_side && hit.signed_distance_mm < 0.0) {
      const double seen_mm = cache.seen_distance_mm[k];
      if (seen_mm > 0.0 && (p - cache.seen_at_mm[k]).norm() < seen_mm + hit.distance_mm) {
        unsigned_side = true;  // cannot have crossed: unsigned, as at a rim
        ++cache.sides_kept;
      }
    }
    const double distance_mm = unsigned_side ? hit.distance_mm : hit.signed_distance_mm;
    if (hit.found && !membrane) {
      cache.seen_distance_mm[k] = distance_mm;
      cache.seen_at_mm[k] = p;
    }
    // The implant pushes the membrane away, which opens the gaps measured at rest: the rest gap
    // decides the contact set. The skip bound also takes off the largest deflection, in case the
    // membrane has come nearer somewhere (a plate can lift beside a load).
    cache.clearance_mm[k] = hit.found ? distance_mm - r - reach_mm : margin_mm + skin_mm;
    cache.clearance_normal[k] = !hit.found ? Eigen::Vector3d::Zero()
                                : unsigned_side && hit.distance_mm > 0.0
                                    ? Eigen::Vector3d((p - hit.point_mm) / hit.distance_mm)
                                    : hit.contact_normal;
    if (!hit.found || distance_mm - r >= margin_mm) continue;
    // A centreline behind the membrane by more than it has deflected did not get there through
    // it (it came round, outside the lumen): the membrane is one-sided, so no contact.
    if (membrane && !unsigned_side && distance_mm < -reach_mm) continue;
    if (membrane && unsigned_side) {
      // No row, but a marker: the point is near the membrane, so the planes it met stay (see
      // ContactMemory::merge); without it a point sliding along the rim would drop and re-add
      // its membrane contact from one iterate to the next.
      Contact near;
      near.point = k;
      near.surface = surface;
      contacts.push_back(near);
      continue;
    }
    Contact c;
    c.point = k;
    c.element = points.element[k];
    c.xi = points.xi[k];
    c.centre_mm = p;
    c.wall_point_mm = hit.point_mm;
    c.normal = unsigned_side && hit.distance_mm > 0.0 ? Eigen::Vector3d((p - hit.point_mm) / hit.distance_mm) : hit.contact_normal;
    c.gap_mm = distance_mm - r;
    // A point on the wall itself where the feature's pseudo-normal is undefined (faces whose
    // normals cancel on a non-manifold edge) has no usable direction: no constraint this query.
    if (!(std::abs(c.normal.norm() - 1.0) < 1e-6)) continue;
    tangent_basis(c.normal, c.tangent1, c.tangent2);
    c.feature = hit.feature;
    c.feature_index = hit.feature_index;
    c.surface = surface;
    if (membrane) {
      c.vertices = wall.mesh().triangles[hit.triangle];
      const auto& v = wall.mesh().vertices_mm;
      c.weights = barycentric_weights(v[c.vertices[0]], v[c.vertices[1]], v[c.vertices[2]], hit.point_mm);
    }
    contacts.push_back(c);
  }
}

}  // namespace cisim
