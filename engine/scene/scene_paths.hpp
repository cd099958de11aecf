#pragma once
/// @file scene_paths.hpp
/// @brief A scene's numbers by the dotted paths a study names them by ("insertion.angle_deg",
/// "implant.sections[0].length_mm"): the keys as to_toml prints them, found through the same key
/// tables as the reader, so that a study sets a run's values in the parsed scene and checks them
/// as the reader would.

#include "engine/scene/scene.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace cisim {

/// The path of every number the scene's file holds, in the order to_toml prints them.
std::vector<std::string> scene_number_paths(const BeamScene& scene);

/// Whether `path` names a number of the scene; `integer` (if given) says whether its key is one.
bool scene_has_number(const BeamScene& scene, std::string_view path, bool* integer = nullptr);

/// The number at `path`, in the unit its name spells; NaN when `path` names none.
double scene_number(const BeamScene& scene, std::string_view path);

/// Sets the number at `path` (an integer key takes the nearest integer). Throws SceneError,
/// naming `source_name` and the path, when the path names no number or the key's own limits
/// refuse the value.
void set_scene_number(BeamScene& scene, std::string_view path, double value, const std::string& source_name);

/// The reader's checks that involve several keys, on a scene changed after it was read (a
/// depth beyond a shortened implant, a lumen wider than the cochlea). Throws SceneError naming
/// `source_name` and the first key involved.
void check_scene(const BeamScene& scene, const std::string& source_name);

}  // namespace cisim
