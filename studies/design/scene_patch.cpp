/// @file scene_patch.cpp
/// @brief Sets a run's values in a copy of the parsed base scene and checks it as the reader would.

#include "studies/design/scene_patch.hpp"

#include "studies/design/study.hpp"

#include "engine/scene/scene_paths.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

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

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}  // namespace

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

void tilt_insertion_axis(double angle_deg, double azimuth_deg, double tilt_deg, double tilt_direction_deg,
                         double& tilted_angle_deg, double& tilted_azimuth_deg) {
  // In the entry frame (t, e_out, m_perp) the axis is a = (cos th, -sin th cos ph, -sin th sin ph)
  // (insertion.hpp); u_th and u_ph are the unit directions in which th and ph grow.
  const double th = angle_deg * kDeg, ph = azimuth_deg * kDeg;
  const double a[3] = {std::cos(th), -std::sin(th) * std::cos(ph), -std::sin(th) * std::sin(ph)};
  const double u_th[3] = {-std::sin(th), -std::cos(th) * std::cos(ph), -std::cos(th) * std::sin(ph)};
  const double u_ph[3] = {0.0, std::sin(ph), -std::cos(ph)};
  const double d = tilt_deg * kDeg, psi = tilt_direction_deg * kDeg;
  double b[3];
  for (int k = 0; k < 3; ++k) {
    b[k] = std::cos(d) * a[k] + std::sin(d) * (std::cos(psi) * u_th[k] + std::sin(psi) * u_ph[k]);
  }
  const double th_new = std::acos(std::clamp(b[0], -1.0, 1.0));
  tilted_angle_deg = std::min(th_new / kDeg, 89.0);
  const double lateral = std::hypot(b[1], b[2]);
  tilted_azimuth_deg = lateral < 1e-12 ? azimuth_deg : std::atan2(-b[2], -b[1]) / kDeg;
}

}  // namespace cisim
