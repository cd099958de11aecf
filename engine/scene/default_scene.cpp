/// @file default_scene.cpp
/// @brief The built-in example scene, written as a commented scene file a user can copy.

#include "engine/scene/scene.hpp"

#include <numeric>

namespace cisim {

const std::string& default_scene_toml() {
  // Kept as text, not as a struct, so that it goes through the same parser and checks as a file.
  static const std::string text = R"toml(# cisim scene: a static beam.
# Units are part of each key's name: _mm, _N, _N_mm, _MPa, _kg_m3, _1_mm.
# Other units are accepted too (e.g. length_um, tip_force_mN, youngs_modulus_GPa).
title = "Built-in example: a tapered electrode array bent by a lateral tip load"

[implant]
elements = 40                      # beam elements over the whole length

# Sections run from the base (held by the insertion tool) to the tip.
[[implant.sections]]
length_mm = 25.0                   # a typical array length
diameter_start_mm = 0.8            # at the base
diameter_end_mm = 0.5              # at the tip: a linear taper
youngs_modulus_MPa = 250.0         # effective modulus of the array, Goury et al. 2016
poisson_ratio = 0.45               # nearly incompressible silicone
density_kg_m3 = 1100.0             # silicone rubber
rest_curvature_1_mm = [0.0, 0.0, 0.0]  # straight at rest

[base]
position_mm = [0.0, 0.0, 0.0]      # the clamped base node
axis = [1.0, 0.0, 0.0]             # implant direction at the base (normalised)
normal = [0.0, 1.0, 0.0]           # fixes the cross-section's roll (made orthogonal to axis)

[load]
tip_force_N = [0.0, 0.002, 0.0]    # 2 mN lateral force, fixed in space
tip_moment_N_mm = [0.0, 0.0, 0.0]
base_displacement_mm = [0.0, 0.0, 0.0]  # moves the clamp, in proportion to the load (a push)
steps = 10                         # equal load increments

[solver]
residual_tolerance = 1e-8          # |out-of-balance force| / |tip load| (moments over the length)
increment_tolerance = 1e-12        # or stop when an update moves < this x length (rounding floor)
max_iterations = 30                # Newton iterations per load step
max_step_cuts = 12                 # halvings of a load step before giving up
)toml";
  return text;
}

double implant_length_mm(const ImplantSpec& implant) {
  return std::accumulate(implant.sections.begin(), implant.sections.end(), 0.0,
                         [](double sum, const SectionSpec& s) { return sum + s.length_mm; });
}

}  // namespace cisim
