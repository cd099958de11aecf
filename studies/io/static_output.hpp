#pragma once
/// @file static_output.hpp
/// @brief Writes one static beam solve (scene, centreline, load history, solver trace,
/// base reaction) to an HDF5 file, atomically.

#include "engine/beam/static_solver.hpp"
#include "engine/scene/scene.hpp"

#include <string>

namespace cisim {

/// Writes `result` of solving `scene` to `path` (replacing any existing file only once the
/// whole file is written). `resolved_scene_toml` is stored as the root attribute `scene`,
/// `build_info` as `cisim_build`. Throws cisim::h5::Error.
void write_static_result(const std::string& path, const BeamScene& scene, const StaticResult& result,
                         const std::string& resolved_scene_toml, const std::string& build_info);

}  // namespace cisim
