/// @file scene_keys.cpp
/// @brief The scene file's key specs, table by table (scene_keys.hpp), with their defaults from
/// scene.hpp's structs.

#include "engine/scene/scene_keys.hpp"

#include "engine/scene/scene.hpp"

namespace cisim::scene_detail {

const std::vector<KeySpec>& root_specs() {
  static const std::vector<KeySpec> specs{
      {"title", Kind::Text, Dimension::None, Presence::Default, std::string{}},
      {"implant", Kind::Table, Dimension::None, Presence::Required},
      {"base", Kind::Table, Dimension::None, Presence::Optional},
      {"load", Kind::Table, Dimension::None, Presence::Optional},
      {"solver", Kind::Table, Dimension::None, Presence::Optional},
      {"cochlea", Kind::Table, Dimension::None, Presence::Optional},
      {"contact", Kind::Table, Dimension::None, Presence::Optional},
      {"membrane", Kind::Table, Dimension::None, Presence::Optional},
      {"insertion", Kind::Table, Dimension::None, Presence::Optional},
  };
  return specs;
}

/// [implant]
const std::vector<KeySpec>& implant_specs() {
  static const std::vector<KeySpec> specs{
      {"elements", Kind::Integer, Dimension::None, Presence::Required, {}, at_least(1),
       at_most(100000)},
      {"sections", Kind::TableArray, Dimension::None, Presence::Required},
  };
  return specs;
}

/// [[implant.sections]]
const std::vector<KeySpec>& section_specs() {
  static const std::vector<KeySpec> specs{
      // Physical ranges (issue 18): 1 um to 10 m, and a diameter of 1e308 mm is no implant.
      {"length", Kind::Number, Dimension::Length, Presence::Required, {}, at_least(1e-3), at_most(1e4)},
      {"diameter_start", Kind::Number, Dimension::Length, Presence::Required, {}, at_least(1e-3), at_most(100)},
      // Missing means untapered: the reader copies diameter_start.
      {"diameter_end", Kind::Number, Dimension::Length, Presence::Optional, {}, at_least(1e-3), at_most(100)},
      {"youngs_modulus", Kind::Number, Dimension::Modulus, Presence::Required, {}, above(0), at_most(1e6)},
      // Strict bounds: nu = 0.5 makes the bulk modulus infinite, nu = -1 makes G infinite.
      {"poisson_ratio", Kind::Number, Dimension::None, Presence::Required, {}, above(-1),
       below(0.5)},
      {"density", Kind::Number, Dimension::Density, Presence::Default, 1100.0, at_least(0), at_most(1e5)},
      {"rest_curvature", Kind::Vector3, Dimension::Curvature, Presence::Default, Vec3{0, 0, 0}},
  };
  return specs;
}

/// [base]
const std::vector<KeySpec>& base_specs() {
  static const std::vector<KeySpec> specs{
      {"position", Kind::Vector3, Dimension::Length, Presence::Default, Vec3{0, 0, 0}},
      {"axis", Kind::Vector3, Dimension::None, Presence::Default, Vec3{1, 0, 0}},
      {"normal", Kind::Vector3, Dimension::None, Presence::Default, Vec3{0, 1, 0}},
  };
  return specs;
}

/// [load]
const std::vector<KeySpec>& load_specs() {
  static const std::vector<KeySpec> specs{
      {"tip_force", Kind::Vector3, Dimension::Force, Presence::Default, Vec3{0, 0, 0}},
      {"tip_moment", Kind::Vector3, Dimension::Moment, Presence::Default, Vec3{0, 0, 0}},
      // The clamp's displacement at load factor 1 (its orientation stays).
      {"base_displacement", Kind::Vector3, Dimension::Length, Presence::Default, Vec3{0, 0, 0}},
      {"steps", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{1}, at_least(1),
       int_cap},
  };
  return specs;
}

/// [solver]
const std::vector<KeySpec>& solver_specs() {
  static const std::vector<KeySpec> specs{
      {"residual_tolerance", Kind::Number, Dimension::None, Presence::Default, 1e-8, above(0),
       below(1)},
      {"increment_tolerance", Kind::Number, Dimension::None, Presence::Default, 1e-12, above(0),
       below(1)},
      {"max_iterations", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{30},
       at_least(1), int_cap},
      {"max_step_cuts", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{12},
       at_least(0), int_cap},
      {"newton_budget_per_step", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{SolverSpec{}.newton_budget_per_step}, at_least(1), int_cap},
      {"newton_budget_min", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{SolverSpec{}.newton_budget_min}, at_least(1), int_cap},
      {"dynamics", Kind::Bool, Dimension::None, Presence::Default, SolverSpec{}.dynamics},
      {"stability_check", Kind::Bool, Dimension::None, Presence::Default, SolverSpec{}.stability_check},
      {"time_step", Kind::Number, Dimension::Time, Presence::Default, SolverSpec{}.time_step_s, above(0), at_most(1)},
      {"damping_time", Kind::Number, Dimension::Time, Presence::Default, SolverSpec{}.damping_time_s, above(0)},
      {"settle_speed", Kind::Number, Dimension::Speed, Presence::Default, SolverSpec{}.settle_speed_mm_s, above(0)},
  };
  return specs;
}

/// An Eigen vector as a spec's fallback.
Vec3 vec3(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }

/// The struct's defaults, which the cochlea's specs take as their fallbacks.
const CochleaSpec& cochlea_defaults() {
  static const CochleaSpec defaults;
  return defaults;
}

/// [cochlea] keys of the built-in model (source = "parametric").
const std::vector<KeySpec>& parametric_cochlea_specs() {
  const CochleaSpec& d = cochlea_defaults();
  // Segment counts are capped like the implant's elements: far beyond any use, short of a mesh
  // that would not fit in memory.
  constexpr Limit segments_cap = at_most(100000);
  static const std::vector<KeySpec> specs{
      {"basal_diameter", Kind::Number, Dimension::Length, Presence::Default, d.basal_diameter_mm,
       above(0)},
      // 0: from A by Alexiades et al. 2015 (CDL_LW = 4.16 A - 2.7 mm).
      {"duct_length", Kind::Number, Dimension::Length, Presence::Default, d.duct_length_mm,
       at_least(0)},
      {"turns", Kind::Number, Dimension::None, Presence::Default, d.turns, above(0), at_most(4)},
      {"height", Kind::Number, Dimension::Length, Presence::Default, d.height_mm, at_least(0)},
      // At most `turns`: read_cochlea checks.
      {"flat_turns", Kind::Number, Dimension::None, Presence::Default, d.flat_turns, at_least(0)},
      {"lumen_height_base", Kind::Number, Dimension::Length, Presence::Default,
       d.lumen_height_base_mm, above(0)},
      // At most the base's: read_cochlea checks.
      {"lumen_height_apex", Kind::Number, Dimension::Length, Presence::Default,
       d.lumen_height_apex_mm, above(0)},
      {"lumen_height_decay", Kind::Number, Dimension::Angle, Presence::Default,
       d.lumen_height_decay_deg, above(0)},
      {"width_to_height", Kind::Number, Dimension::None, Presence::Default, d.width_to_height,
       above(0)},
      {"ovoid", Kind::Number, Dimension::None, Presence::Default, d.ovoid, at_least(0),
       at_most(0.9)},
      {"membrane_width_base", Kind::Number, Dimension::Length, Presence::Default,
       d.membrane_width_base_mm, above(0)},
      {"membrane_width_apex", Kind::Number, Dimension::Length, Presence::Default,
       d.membrane_width_apex_mm, above(0)},
      {"hook_length", Kind::Number, Dimension::Length, Presence::Default, d.hook_length_mm,
       at_least(0)},
      {"round_window_bone", Kind::Number, Dimension::Length, Presence::Default,
       d.round_window_bone_mm, at_least(0), at_most(50)},
      {"scale", Kind::Number, Dimension::None, Presence::Default, d.scale, above(0)},
      {"segments_per_turn", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.segments_per_turn}, at_least(8), segments_cap},
      {"segments_around", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.segments_around}, at_least(8), segments_cap},
      {"membrane_segments_across", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.membrane_segments_across}, at_least(1), segments_cap},
  };
  return specs;
}

/// [cochlea] keys of meshes from files (source = "mesh"). The Optional ones are required with
/// this source; read_cochlea checks, so that the other source may leave them out.
const std::vector<KeySpec>& mesh_cochlea_specs() {
  const CochleaSpec& d = cochlea_defaults();
  static const std::vector<KeySpec> specs{
      {"wall_mesh", Kind::Text, Dimension::None, Presence::Optional},
      {"membrane_mesh", Kind::Text, Dimension::None, Presence::Optional},
      {"mesh_scale", Kind::Number, Dimension::None, Presence::Default, d.mesh_scale, above(0)},
      {"mesh_rotation_axis", Kind::Vector3, Dimension::None, Presence::Default,
       vec3(d.mesh_rotation_axis)},
      {"mesh_rotation", Kind::Number, Dimension::Angle, Presence::Default, d.mesh_rotation_deg},
      {"mesh_translation", Kind::Vector3, Dimension::Length, Presence::Default,
       vec3(d.mesh_translation_mm)},
      {"flip_winding", Kind::Bool, Dimension::None, Presence::Default, d.flip_winding},
      {"entry_point", Kind::Vector3, Dimension::Length, Presence::Optional},
      {"entry_tangent", Kind::Vector3, Dimension::None, Presence::Optional},
      {"modiolar_axis", Kind::Vector3, Dimension::None, Presence::Default, vec3(d.modiolar_axis)},
      {"modiolus_point", Kind::Vector3, Dimension::Length, Presence::Default, vec3(d.modiolus_point_mm)},
  };
  return specs;
}

/// [cochlea]: its source, then the keys of both sources (read_cochlea refuses the other one's).
const std::vector<KeySpec>& cochlea_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> all{
        {"source", Kind::Text, Dimension::None, Presence::Default, cochlea_defaults().source}};
    for (const auto* part : {&parametric_cochlea_specs(), &mesh_cochlea_specs()})
      all.insert(all.end(), part->begin(), part->end());
    return all;
  }();
  return specs;
}

/// The struct's defaults, which the contact's specs take as their fallbacks.
const ContactSpec& contact_defaults() {
  static const ContactSpec defaults;
  return defaults;
}


/// [contact]
const std::vector<KeySpec>& contact_specs() {
  const ContactSpec& d = contact_defaults();
  static const std::vector<KeySpec> specs{
      // Coulomb's coefficient; measured ones for electrode arrays on the cochlea's walls are
      // below 1, so 10 is far beyond any use, short of a typo.
      {"friction", Kind::Number, Dimension::None, Presence::Default, d.friction, at_least(0),
       at_most(10)},
      {"margin", Kind::Number, Dimension::Length, Presence::Default, d.margin_mm, at_least(0)},
      // In local radii: at most 1, so that no wall slips between two collision points.
      {"point_spacing", Kind::Number, Dimension::None, Presence::Default, d.point_spacing,
       above(0), at_most(1)},
      {"tolerance", Kind::Number, Dimension::None, Presence::Default, d.tolerance, above(0),
       below(1)},
      {"max_iterations", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.max_iterations}, at_least(1), int_cap},
      {"penetration_tolerance", Kind::Number, Dimension::Length, Presence::Default,
       d.penetration_tolerance_mm, above(0)},
      // One of contact_modes: read_contact checks.
      {"mode", Kind::Text, Dimension::None, Presence::Default, d.mode},
  };
  return specs;
}

/// [membrane]
const std::vector<KeySpec>& membrane_specs() {
  static const MembraneSpec d;
  static const std::vector<KeySpec> specs{
      {"enabled", Kind::Bool, Dimension::None, Presence::Default, d.enabled},
      {"thickness", Kind::Number, Dimension::Length, Presence::Default, d.thickness_mm, above(0)},
      {"youngs_modulus", Kind::Number, Dimension::Modulus, Presence::Default, d.youngs_modulus_MPa, above(0)},
      {"poisson_ratio", Kind::Number, Dimension::None, Presence::Default, d.poisson_ratio, at_least(0),
       below(0.5)},
      // validation.md: more than 1e-6 E t A per triangle locks curved shells.
      {"drilling_factor", Kind::Number, Dimension::None, Presence::Default, d.drilling_factor, above(0),
       at_most(1e-6)},
      {"rupture_force", Kind::Number, Dimension::Force, Presence::Default, d.rupture_force_N, above(0)},
      {"rupture_stress", Kind::Number, Dimension::Modulus, Presence::Default, d.rupture_stress_MPa, at_least(0)},
      {"rupture_deflection", Kind::Number, Dimension::Length, Presence::Default, d.rupture_deflection_mm,
       at_least(0)},
  };
  return specs;
}

/// [insertion]
const std::vector<KeySpec>& insertion_specs() {
  static const InsertionSpec d;
  static const std::vector<KeySpec> specs{
      // 90 deg would push along the entrance wall: no axis through the entry point enters.
      {"angle", Kind::Number, Dimension::Angle, Presence::Default, d.angle_deg, at_least(0), at_most(89)},
      {"azimuth", Kind::Number, Dimension::Angle, Presence::Default, d.azimuth_deg, at_least(-360),
       at_most(360)},
      {"target_depth", Kind::Number, Dimension::Length, Presence::Default, d.target_depth_mm, above(0)},
      {"step", Kind::Number, Dimension::Length, Presence::Default, d.step_mm, above(0)},
      // 1 nm/s to 10 m/s: 1e-308 mm/s made every increment's time infinite.
      {"speed", Kind::Number, Dimension::Speed, Presence::Default, d.speed_mm_s, at_least(1e-6), at_most(1e4)},
      {"start_gap", Kind::Number, Dimension::Length, Presence::Default, d.start_gap_mm, at_least(0)},
      {"force_limit", Kind::Number, Dimension::Force, Presence::Default, d.force_limit_N, above(0)},
      {"stall_window", Kind::Number, Dimension::Length, Presence::Default, d.stall_window_mm, above(0)},
      {"stall_fraction", Kind::Number, Dimension::None, Presence::Default, d.stall_fraction, at_least(0),
       below(1)},
      {"buckle_deflection", Kind::Number, Dimension::Length, Presence::Default, d.buckle_deflection_mm,
       above(0)},
      {"fold_angle", Kind::Number, Dimension::Angle, Presence::Default, d.fold_angle_deg, above(0),
       at_most(180)},
      {"fold_length", Kind::Number, Dimension::Length, Presence::Default, d.fold_length_mm, above(0)},
      {"guide", Kind::Text, Dimension::None, Presence::Default, d.guide},
      {"free_length", Kind::Number, Dimension::Length, Presence::Default, d.free_length_mm, at_least(0)},
      {"stop_rules", Kind::Bool, Dimension::None, Presence::Default, d.stop_rules},
  };
  return specs;
}

/// The key name a spec is known by in messages: with its canonical unit, if it has one.

std::string canonical_name(const KeySpec& spec) {
  const auto units = units_of(spec.dim);
  return units.empty() ? std::string(spec.stem) : spelled(spec.stem, units.front());
}

}  // namespace cisim::scene_detail
