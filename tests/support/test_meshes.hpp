#pragma once
/// @file test_meshes.hpp
/// @brief Walls with known geometry for contact tests: a plane, a faceted cylinder, a V-groove and a
/// post with a V-shaped waist.

#include "engine/geometry/triangle_mesh.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <utility>

namespace cisim::test {

/// A rectangle z = height over [x0, x1] x [y0, y1], split in triangles, normal +z (the free side).
inline TriangleMesh plane_mesh(double x0, double x1, double y0, double y1, double height, int divisions = 4) {
  TriangleMesh m;
  m.name = "plane";
  for (int j = 0; j <= divisions; ++j)
    for (int i = 0; i <= divisions; ++i)
      m.vertices_mm.emplace_back(x0 + (x1 - x0) * i / divisions, y0 + (y1 - y0) * j / divisions, height);
  for (int j = 0; j < divisions; ++j)
    for (int i = 0; i < divisions; ++i) {
      const int a = j * (divisions + 1) + i, b = a + 1, c = a + divisions + 1, d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

/// A cylinder of radius r about the line through `centre` along axis `along` (0 = x, 2 = z),
/// from a to b along it, with `segments` flat facets (one centred at angle `facet_centre_rad`
/// about the axis) and normals pointing inward (toward the axis) or outward.
inline TriangleMesh cylinder_mesh(double r, double a, double b, int segments, int rings, bool inward, int along,
                           double facet_centre_rad = 0.0) {
  TriangleMesh m;
  m.name = "cylinder";
  const int u = (along + 1) % 3, v = (along + 2) % 3;
  for (int i = 0; i <= rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const double phi = facet_centre_rad + (j + 0.5) * 2.0 * std::numbers::pi / segments;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p[along] = a + (b - a) * i / rings;
      p[u] = r * std::cos(phi);
      p[v] = r * std::sin(phi);
      m.vertices_mm.push_back(p);
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int p0 = i * segments + j, p1 = i * segments + (j + 1) % segments;
      const int q0 = p0 + segments, q1 = p1 + segments;
      // (p0, p1, q1) winds about +along x ... ; its normal points outward, so flip for inward.
      if (inward) {
        m.triangles.push_back({p0, q1, p1});
        m.triangles.push_back({p0, q0, q1});
      } else {
        m.triangles.push_back({p0, p1, q1});
        m.triangles.push_back({p0, q1, q0});
      }
    }
  return m;
}

/// A post along z with a V-shaped waist: a faceted cylinder (`segments` facets) of radius r at
/// z = 0 widening to r + h tan(slope) at z = +-h, with outward normals. A rod wound round it at
/// z = 0 lies in a channel whose bottom is a ridge of vertices, and touches both of its faces.
inline TriangleMesh waisted_post_mesh(double r, double half_height, double slope_rad, int segments) {
  TriangleMesh m;
  m.name = "waisted post";
  const double radius[3] = {r + half_height * std::tan(slope_rad), r, r + half_height * std::tan(slope_rad)};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < segments; ++j) {
      const double phi = (j + 0.5) * 2.0 * std::numbers::pi / segments;
      m.vertices_mm.push_back({radius[i] * std::cos(phi), radius[i] * std::sin(phi), half_height * (i - 1)});
    }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < segments; ++j) {
      const int p0 = i * segments + j, p1 = i * segments + (j + 1) % segments;
      m.triangles.push_back({p0, p1, p1 + segments});  // outward, as cylinder_mesh's
      m.triangles.push_back({p0, p1 + segments, p0 + segments});
    }
  return m;
}

/// A V-groove along x from x0 to x1: two flat walls of width w meeting at the line y = z = 0,
/// each tilted half_angle_rad from the horizontal, normals pointing into the groove
/// ((0, -sin, cos) on the +y wall, (0, sin, cos) on the -y wall).
inline TriangleMesh v_groove_mesh(double x0, double x1, double w, double half_angle_rad, int divisions = 8) {
  TriangleMesh m;
  m.name = "v-groove";
  const double c = std::cos(half_angle_rad), s = std::sin(half_angle_rad);
  for (int side : {+1, -1}) {
    const int first = m.vertex_count();
    for (int i = 0; i <= divisions; ++i) {
      const double x = x0 + (x1 - x0) * i / divisions;
      m.vertices_mm.emplace_back(x, 0.0, 0.0);
      m.vertices_mm.emplace_back(x, side * w * c, w * s);
    }
    const Eigen::Vector3d want(0.0, -side * s, c);
    for (int i = 0; i < divisions; ++i) {
      const int a = first + 2 * i, b = a + 1, d = a + 2, e = a + 3;
      std::array<int, 3> t1{a, d, e}, t2{a, e, b};
      const Eigen::Vector3d n =
          (m.vertices_mm[t1[1]] - m.vertices_mm[t1[0]]).cross(m.vertices_mm[t1[2]] - m.vertices_mm[t1[0]]);
      if (n.dot(want) < 0.0) {
        std::swap(t1[1], t1[2]);
        std::swap(t2[1], t2[2]);
      }
      m.triangles.push_back(t1);
      m.triangles.push_back(t2);
    }
  }
  return m;
}

}  // namespace cisim::test
