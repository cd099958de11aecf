#pragma once
/// @file scene_patch.hpp
/// @brief A run's scene: the study's parsed base scene with the run's values set at their paths
/// (engine/scene/scene_paths.hpp) and checked by the scene reader's checks.

#include "engine/scene/scene.hpp"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace cisim {

struct ParameterSpec;

/// The base scene, parsed once; hands out copies with values changed.
class ScenePatcher {
 public:
  /// Parses the resolved base scene text once; `source_name` names it in messages.
  ScenePatcher(const std::string& base_scene_toml, const std::string& source_name);
  ~ScenePatcher();
  ScenePatcher(ScenePatcher&&) noexcept;
  ScenePatcher& operator=(ScenePatcher&&) noexcept;

  /// Every numeric key of the base scene, as the dotted path a study names it by.
  std::vector<std::string> numeric_paths() const;
  /// Whether `path` names a number in the base scene; `integer` says whether it is an integer.
  bool has_number(const std::string& path, bool* integer = nullptr) const;
  /// The base scene's value at `path` (which has_number).
  double number(const std::string& path) const;

  /// The scene with `values[i]` at `parameters[i].path` (integers rounded) and the insertion
  /// axis tilted by `tilt_deg` toward direction `tilt_direction_deg` about it; throws
  /// SceneError (named `run_name`) when a value is refused.
  BeamScene scene(std::span<const ParameterSpec> parameters, std::span<const double> values,
                  double tilt_deg, double tilt_direction_deg, const std::string& run_name) const;

 private:
  struct Base;
  std::unique_ptr<Base> base_;
};

}  // namespace cisim
