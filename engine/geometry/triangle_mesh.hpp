#pragma once
/// @file triangle_mesh.hpp
/// @brief A triangle mesh in millimetres: the cochlea's walls or its basilar membrane.
///
/// Nothing here assumes the mesh is closed, manifold or consistently wound: real segmented
/// meshes are none of these. Triangles are wound so that their normal (right-hand rule)
/// points into the lumen, where the implant is, when the mesh comes from the built-in
/// generator; a loaded mesh keeps its file's winding (a scene may flip it).

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace cisim {

/// Vertices (mm) and triangles (indices into the vertices, counter-clockwise seen from the lumen).
struct TriangleMesh {
  std::string name;  ///< e.g. "wall", "membrane", or the file it came from
  std::vector<Eigen::Vector3d> vertices_mm;
  std::vector<std::array<int, 3>> triangles;

  int vertex_count() const { return static_cast<int>(vertices_mm.size()); }
  int triangle_count() const { return static_cast<int>(triangles.size()); }
};

}  // namespace cisim
