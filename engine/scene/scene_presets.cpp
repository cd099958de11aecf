/// @file scene_presets.cpp
/// @brief The named resolutions (`preset = "fast"` or `"accurate"`): elements, push increment and
/// Newton tolerance picked from the run time against error study (results/pareto.md).

#include "engine/scene/scene.hpp"

#include <array>

namespace cisim {

namespace {

// Chosen on the built-in insertion's Pareto front and path-noise study (results/pareto.md,
// "Presets"); the README's [solver] section says what each costs and what error it carries.
constexpr std::array<ResolutionPreset, 2> kPresets{{
    {"fast", 50, 0.25, 1e-6, "50 elements, 0.25 mm increments, Newton tolerance 1e-6"},
    {"accurate", 200, 0.25, 1e-6, "200 elements, 0.25 mm increments, Newton tolerance 1e-6"},
}};

}  // namespace

std::span<const ResolutionPreset> resolution_presets() { return kPresets; }

const ResolutionPreset* find_resolution_preset(std::string_view name) {
  for (const ResolutionPreset& p : kPresets)
    if (p.name == name) return &p;
  return nullptr;
}

std::string resolution_preset_names() {
  std::string names;
  for (const ResolutionPreset& p : kPresets) {
    if (!names.empty()) names += ", ";
    names += '"';
    names += p.name;
    names += '"';
  }
  return names;
}

void apply_resolution_preset(BeamScene& scene, const ResolutionPreset& preset) {
  scene.implant.elements = preset.elements;
  scene.insertion.step_mm = preset.step_mm;
  scene.solver.residual_tolerance = preset.residual_tolerance;
}

}  // namespace cisim
