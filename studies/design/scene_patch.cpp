/// @file scene_patch.cpp
/// @brief Sets a run's values in a copy of the base scene's TOML table and parses the result.

#include "studies/design/scene_patch.hpp"

#include "studies/design/study.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace cisim {

struct ScenePatcher::Base {
  toml::table table;
  std::string source_name;
};

ScenePatcher::ScenePatcher(const std::string& base_scene_toml, const std::string& source_name)
    : base_(std::make_unique<Base>()) {
  base_->source_name = source_name;
  try {
    base_->table = toml::parse(std::string_view(base_scene_toml), std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw SceneError(source_name, static_cast<int>(e.source().begin.line),
                     static_cast<int>(e.source().begin.column), "", std::string(e.description()));
  }
}

ScenePatcher::~ScenePatcher() = default;
ScenePatcher::ScenePatcher(ScenePatcher&&) noexcept = default;
ScenePatcher& ScenePatcher::operator=(ScenePatcher&&) noexcept = default;

namespace {

/// Appends the dotted paths of every number below `node` (arrays of tables get [i]).
void collect_numbers(const toml::node& node, const std::string& path, std::vector<std::string>& out) {
  if (node.is_integer() || node.is_floating_point()) {
    out.push_back(path);
  } else if (const auto* table = node.as_table()) {
    for (const auto& [key, child] : *table) {
      collect_numbers(child, path.empty() ? std::string(key.str()) : path + "." + std::string(key.str()), out);
    }
  } else if (const auto* array = node.as_array()) {
    // Only arrays of tables hold keys a study can name; a vector's components are not scene keys.
    if (!array->is_array_of_tables()) return;
    for (std::size_t i = 0; i < array->size(); ++i) {
      collect_numbers(*array->get(i), fmt::format("{}[{}]", path, i), out);
    }
  }
}

/// Sets the number at `path`, keeping its TOML type.
void set_number(toml::table& table, const std::string& path, double value) {
  toml::node_view<toml::node> node = toml::at_path(table, path);
  if (auto* i = node.as_integer()) {
    *i = static_cast<std::int64_t>(std::llround(value));
  } else if (auto* f = node.as_floating_point()) {
    *f = value;
  }
}

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

std::vector<std::string> ScenePatcher::numeric_paths() const {
  std::vector<std::string> out;
  collect_numbers(base_->table, "", out);
  return out;
}

bool ScenePatcher::has_number(const std::string& path, bool* integer) const {
  const toml::node_view<const toml::node> node = toml::at_path(std::as_const(base_->table), path);
  if (integer != nullptr) *integer = node.is_integer();
  // A vector's component ("cochlea.entry_point_mm[0]") is reachable by at_path but is not a key.
  if (!path.empty() && path.back() == ']') return false;
  return node.is_integer() || node.is_floating_point();
}

double ScenePatcher::number(const std::string& path) const {
  const toml::node_view<const toml::node> node = toml::at_path(std::as_const(base_->table), path);
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  if (const auto* f = node.as_floating_point()) return f->get();
  return std::nan("");
}

BeamScene ScenePatcher::scene(std::span<const ParameterSpec> parameters, std::span<const double> values,
                              double tilt_deg, double tilt_direction_deg, const std::string& run_name) const {
  toml::table table = base_->table;
  for (std::size_t i = 0; i < parameters.size(); ++i) set_number(table, parameters[i].path, values[i]);
  if (tilt_deg != 0.0) {
    auto insertion = table["insertion"];
    const double angle = insertion["angle_deg"].value_or(0.0);
    const double azimuth = insertion["azimuth_deg"].value_or(0.0);
    double tilted_angle = angle, tilted_azimuth = azimuth;
    tilt_insertion_axis(angle, azimuth, tilt_deg, tilt_direction_deg, tilted_angle, tilted_azimuth);
    set_number(table, "insertion.angle_deg", tilted_angle);
    set_number(table, "insertion.azimuth_deg", tilted_azimuth);
  }
  std::ostringstream text;
  text << table;
  return parse_scene_text(text.str(), run_name);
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
