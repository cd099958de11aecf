#pragma once
/// @file mesh_io.hpp
/// @brief Reads and writes triangle meshes (STL, OBJ, PLY; millimetres) through assimp.
///
/// Loading merges every mesh of the file into one TriangleMesh, welds vertices that share a
/// position exactly, drops what is not a usable triangle (points, lines, zero-area triangles)
/// and says how many it dropped; it refuses what would poison later geometry (NaN or infinite
/// coordinates, indices out of range, no triangles at all). Vertices that no kept triangle uses
/// are left out. Coordinates pass through assimp as single-precision floats, so they come back
/// rounded to about 7 significant digits.
///
/// Writing does not go through assimp: binary STL and binary PLY store little-endian IEEE
/// single-precision floats; OBJ stores the shortest decimal that reads back as the same double.

#include "engine/geometry/triangle_mesh.hpp"

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <vector>

namespace cisim {

/// A rigid placement and scale applied to a loaded mesh: x' = rotation * (scale * x) + translation_mm.
struct MeshPlacement {
  double scale = 1.0;  ///< positive; e.g. 1000 for a file written in metres
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< proper rotation (orthonormal, det +1)
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  bool flip_winding = false;  ///< reverse every triangle, for a file whose normals point outward
};

/// What loading did to the file's data.
struct MeshLoadReport {
  int vertices = 0;                   ///< in the returned mesh
  int triangles = 0;                  ///< in the returned mesh
  int degenerate_dropped = 0;         ///< zero-area or repeated-index triangles
  int duplicate_vertices_merged = 0;  ///< vertices welded to an earlier one at the same position
                                      ///< after assimp's own joining (seams between the file's
                                      ///< objects, STL's per-facet copies)
  int non_triangles_dropped = 0;      ///< points and lines
  std::vector<std::string> warnings;  ///< e.g. a missing material file, which is ignored
};

/// A mesh file that could not be read or written, or a mesh that is unusable; the message starts
/// with the file path.
class MeshError : public std::runtime_error {
 public:
  MeshError(std::string path, const std::string& what);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Loads an STL (ascii or binary), OBJ or PLY file (millimetres) into one TriangleMesh.
TriangleMesh load_mesh(const std::string& path, const MeshPlacement& placement = {},
                       MeshLoadReport* report = nullptr);

/// Checks a mesh: throws MeshError (naming `source`) on no triangles, NaN/inf coordinates, indices
/// out of range; drops degenerate (zero-area or repeated-index) triangles and returns how many.
int check_and_clean(TriangleMesh& mesh, const std::string& source);

/// Writes meshes to STL (binary), OBJ or PLY, chosen by the extension (.stl/.obj/.ply); several
/// meshes go into one file as separate objects/solids; atomically (temp file then rename).
///
/// Binary STL and PLY have no notion of separate objects: there the meshes are written one
/// after another into the one solid / element list. OBJ keeps them apart as named groups.
void save_mesh(const std::string& path, const std::vector<const TriangleMesh*>& meshes);

}  // namespace cisim
