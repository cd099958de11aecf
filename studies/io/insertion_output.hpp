#pragma once
/// @file insertion_output.hpp
/// @brief Writes one insertion to an HDF5 file, atomically: the contact solve's groups
/// (/centreline, /load_history, /contact, /solver) and /insertion, with one row per push increment
/// and the summary as attributes of /insertion. Forces in mN.

#include "engine/geometry/triangle_mesh.hpp"
#include "engine/insertion/insertion.hpp"
#include "engine/scene/scene.hpp"

#include <string>

namespace cisim {

/// Writes `result` of inserting `scene` to `path` (replacing any existing file only once the
/// whole file is written). The root's `status` is the outcome's name. Throws cisim::h5::Error.
/// With `frames_wall` (and result.frames_mm kept) the file also holds /frames for ParaView, and with
/// `frames_membrane` (and result.membrane_frames_mm) the deflected membrane of every frame.
void write_insertion_result(const std::string& path, const BeamScene& scene, const InsertionResult& result,
                            const std::string& resolved_scene_toml, const std::string& build_info,
                            const TriangleMesh* frames_wall = nullptr, const TriangleMesh* frames_membrane = nullptr);

}  // namespace cisim
