#pragma once
/// @file paraview_frames.hpp
/// @brief Frames of an insertion for ParaView: the centreline of every increment, the walls and,
/// with a membrane, the membrane deflected at every increment in the HDF5 file (/frames), and an
/// XDMF 3 sidecar (`<out>.xmf`) that points into it. ParaView opens the .xmf (XDMF3 reader) and
/// plays the increments as time steps; the wall stays put.

#include "engine/geometry/triangle_mesh.hpp"
#include "engine/insertion/insertion.hpp"
#include "studies/io/h5_file.hpp"

#include <string>

namespace cisim {

/// Writes /frames/centreline_mm (increments x nodes rows of x y z), /frames/segments,
/// /frames/time_s and /frames/wall/{vertices_mm, triangles} into `out`; with `membrane` (and
/// result.membrane_frames_mm) also /frames/membrane/{triangles, positions_mm (increments x
/// vertices rows: rest position plus displacement), displacement_mm (the same rows)}.
void write_frames(h5::Writer& out, const InsertionResult& result, const TriangleMesh& wall,
                  const TriangleMesh* membrane = nullptr);

/// Writes the XDMF sidecar `xmf_path` for the frames in `h5_path` (named relative to the sidecar's
/// folder, so the two can move together); atomically (a temporary file renamed). Throws
/// std::runtime_error naming the file.
void write_frames_xdmf(const std::string& xmf_path, const std::string& h5_path, const InsertionResult& result,
                       const TriangleMesh& wall, const TriangleMesh* membrane = nullptr);

}  // namespace cisim
