/// @file scene_presets.cpp
/// @brief The named resolutions (`preset = "fast"` or `"accurate"`): elements, push increment, Newton
/// tolerance and the built-in wall's mesh, picked from the run time against error study
/// (results/pareto.md).

#include "engine/scene/scene.hpp"

#include <array>

namespace cisim {

namespace {

// Chosen against the finest resolution measured of the built-in insertion (400 elements, 0.25 mm,
// a wall of 64 segments around and 384 rings a turn; two runs, 88.30 and 89.25 mN of peak push),
// each resolution's runs averaged (results/pareto.md, "The wall's mesh and the presets"); the
// README's "Presets" says what each costs and what error it carries.
// fast, the defaults: 1.0-1.4 s, peak push 1.75 % and peak wall 1.52 % low, curve 2.3 %.
// accurate: the cheapest within 1 % on the peaks and 2 % on the curve, issue 17's rule: 4.2-7.6 s,
// +0.67 %, +0.05 %, 1.3 %.
constexpr std::array<ResolutionPreset, 2> kPresets{{
    {"fast", 50, 0.25, 1e-6, 64, 96,
     "50 elements, 0.25 mm increments, Newton tolerance 1e-6, built-in wall of 64 segments around x 96 rings a turn"},
    {"accurate", 100, 0.25, 1e-6, 64, 192,
     "100 elements, 0.25 mm increments, Newton tolerance 1e-6, built-in wall of 64 segments around x 192 rings a turn"},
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
  // A patient's mesh is what it is; only the built-in wall is generated at a resolution.
  if (scene.cochlea.source == "parametric") {
    scene.cochlea.segments_around = preset.segments_around;
    scene.cochlea.segments_per_turn = preset.segments_per_turn;
  }
}

}  // namespace cisim
