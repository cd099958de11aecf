/// @file scene_patch.cpp
/// @brief Sets a run's values in a copy of the parsed base scene and checks it as the reader would.

#include "studies/design/scene_patch.hpp"

#include "studies/design/study.hpp"

#include "engine/insertion/insertion.hpp"
#include "engine/scene/scene_paths.hpp"

namespace cisim {

struct ScenePatcher::Base {
  BeamScene scene;
};

ScenePatcher::ScenePatcher(const std::string& base_scene_toml, const std::string& source_name)
    : base_(std::make_unique<Base>()) {
  base_->scene = parse_scene_text(base_scene_toml, source_name);
}

ScenePatcher::~ScenePatcher() = default;
ScenePatcher::ScenePatcher(ScenePatcher&&) noexcept = default;
ScenePatcher& ScenePatcher::operator=(ScenePatcher&&) noexcept = default;

std::vector<std::string> ScenePatcher::numeric_paths() const { return scene_number_paths(base_->scene); }

bool ScenePatcher::has_number(const std::string& path, bool* integer) const {
  return scene_has_number(base_->scene, path, integer);
}

double ScenePatcher::number(const std::string& path) const { return scene_number(base_->scene, path); }

BeamScene ScenePatcher::scene(std::span<const ParameterSpec> parameters, std::span<const double> values,
                              double tilt_deg, double tilt_direction_deg, const std::string& run_name) const {
  BeamScene scene = base_->scene;
  scene.source_name = run_name;
  for (std::size_t i = 0; i < parameters.size(); ++i) set_scene_number(scene, parameters[i].path, values[i], run_name);
  if (tilt_deg != 0.0) {
    double tilted_angle = scene.insertion.angle_deg, tilted_azimuth = scene.insertion.azimuth_deg;
    tilt_insertion_axis(scene.insertion.angle_deg, scene.insertion.azimuth_deg, tilt_deg, tilt_direction_deg,
                        tilted_angle, tilted_azimuth);
    set_scene_number(scene, "insertion.angle_deg", tilted_angle, run_name);
    set_scene_number(scene, "insertion.azimuth_deg", tilted_azimuth, run_name);
  }
  check_scene(scene, run_name);
  return scene;
}

}  // namespace cisim
