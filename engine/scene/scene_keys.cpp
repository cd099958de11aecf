/// @file scene_keys.cpp
/// @brief The scene file's key specs, table by table (scene_keys.hpp), with their defaults from
/// scene.hpp's structs.

#include "engine/scene/scene_keys.hpp"

#include "engine/scene/scene.hpp"

namespace cisim::scene_detail {
namespace {

/// The specs of a member-key list, in its order, for the table reader.
template <class T>
std::vector<KeySpec> specs_of(const std::vector<MemberKey<T>>& keys) {
  std::vector<KeySpec> specs;
  for (const MemberKey<T>& k : keys) specs.push_back(k.spec);
  return specs;
}

}  // namespace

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
const std::vector<MemberKey<ImplantSpec>>& implant_keys() {
  static const std::vector<MemberKey<ImplantSpec>> keys{
      {{"elements", Kind::Integer, Dimension::None, Presence::Required, {}, at_least(1),
       at_most(100000)}, &ImplantSpec::elements},
  };
  return keys;
}

const std::vector<KeySpec>& implant_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> all = specs_of(implant_keys());
    all.push_back({"sections", Kind::TableArray, Dimension::None, Presence::Required});
    return all;
  }();
  return specs;
}

/// [[implant.sections]]
const std::vector<MemberKey<SectionSpec>>& section_keys() {
  static const std::vector<MemberKey<SectionSpec>> keys{
      // Physical ranges (issue 18): 1 um to 10 m, and a diameter of 1e308 mm is no implant.
      {{"length", Kind::Number, Dimension::Length, Presence::Required, {}, at_least(1e-3), at_most(1e4)}, &SectionSpec::length_mm},
      {{"diameter_start", Kind::Number, Dimension::Length, Presence::Required, {}, at_least(1e-3), at_most(100)}, &SectionSpec::diameter_start_mm},
      // Missing means untapered: the reader copies diameter_start.
      {{"diameter_end", Kind::Number, Dimension::Length, Presence::Optional, {}, at_least(1e-3), at_most(100)}, &SectionSpec::diameter_end_mm},
      {{"youngs_modulus", Kind::Number, Dimension::Modulus, Presence::Required, {}, above(0), at_most(1e6)}, &SectionSpec::youngs_modulus_MPa},
      // Strict bounds: nu = 0.5 makes the bulk modulus infinite, nu = -1 makes G infinite.
      {{"poisson_ratio", Kind::Number, Dimension::None, Presence::Required, {}, above(-1),
       below(0.5)}, &SectionSpec::poisson_ratio},
      {{"density", Kind::Number, Dimension::Density, Presence::Default, SectionSpec{}.density_kg_m3, at_least(0), at_most(1e5)}, &SectionSpec::density_kg_m3},
      {{"rest_curvature", Kind::Vector3, Dimension::Curvature, Presence::Default, Vec3{0, 0, 0}}, &SectionSpec::rest_curvature_1_mm},
  };
  return keys;
}

const std::vector<KeySpec>& section_specs() {
  static const std::vector<KeySpec> specs = specs_of(section_keys());
  return specs;
}

/// [base]
const std::vector<MemberKey<BaseSpec>>& base_keys() {
  static const std::vector<MemberKey<BaseSpec>> keys{
      {{"position", Kind::Vector3, Dimension::Length, Presence::Default, Vec3{0, 0, 0}}, &BaseSpec::position_mm},
      {{"axis", Kind::Vector3, Dimension::None, Presence::Default, Vec3{1, 0, 0}}, &BaseSpec::axis},
      {{"normal", Kind::Vector3, Dimension::None, Presence::Default, Vec3{0, 1, 0}}, &BaseSpec::normal},
  };
  return keys;
}

const std::vector<KeySpec>& base_specs() {
  static const std::vector<KeySpec> specs = specs_of(base_keys());
  return specs;
}

/// [load]
const std::vector<MemberKey<LoadSpec>>& load_keys() {
  static const std::vector<MemberKey<LoadSpec>> keys{
      {{"tip_force", Kind::Vector3, Dimension::Force, Presence::Default, Vec3{0, 0, 0}}, &LoadSpec::tip_force_N},
      {{"tip_moment", Kind::Vector3, Dimension::Moment, Presence::Default, Vec3{0, 0, 0}}, &LoadSpec::tip_moment_N_mm},
      // The clamp's displacement at load factor 1 (its orientation stays).
      {{"base_displacement", Kind::Vector3, Dimension::Length, Presence::Default, Vec3{0, 0, 0}}, &LoadSpec::base_displacement_mm},
      {{"steps", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{1}, at_least(1),
       int_cap}, &LoadSpec::steps},
  };
  return keys;
}

const std::vector<KeySpec>& load_specs() {
  static const std::vector<KeySpec> specs = specs_of(load_keys());
  return specs;
}

/// [solver]
const std::vector<MemberKey<SolverSpec>>& solver_keys() {
  static const std::vector<MemberKey<SolverSpec>> keys{
      {{"residual_tolerance", Kind::Number, Dimension::None, Presence::Default, 1e-8, above(0),
       below(1)}, &SolverSpec::residual_tolerance},
      {{"increment_tolerance", Kind::Number, Dimension::None, Presence::Default, 1e-12, above(0),
       below(1)}, &SolverSpec::increment_tolerance},
      {{"max_iterations", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{30},
       at_least(1), int_cap}, &SolverSpec::max_iterations},
      {{"max_step_cuts", Kind::Integer, Dimension::None, Presence::Default, std::int64_t{12},
       at_least(0), int_cap}, &SolverSpec::max_step_cuts},
      {{"newton_budget_per_step", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{SolverSpec{}.newton_budget_per_step}, at_least(1), int_cap}, &SolverSpec::newton_budget_per_step},
      {{"newton_budget_min", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{SolverSpec{}.newton_budget_min}, at_least(1), int_cap}, &SolverSpec::newton_budget_min},
      {{"dynamics", Kind::Bool, Dimension::None, Presence::Default, SolverSpec{}.dynamics}, &SolverSpec::dynamics},
      {{"stability_check", Kind::Bool, Dimension::None, Presence::Default, SolverSpec{}.stability_check}, &SolverSpec::stability_check},
      {{"time_step", Kind::Number, Dimension::Time, Presence::Default, SolverSpec{}.time_step_s, above(0), at_most(1)}, &SolverSpec::time_step_s},
      {{"damping_time", Kind::Number, Dimension::Time, Presence::Default, SolverSpec{}.damping_time_s, above(0)}, &SolverSpec::damping_time_s},
      {{"settle_speed", Kind::Number, Dimension::Speed, Presence::Default, SolverSpec{}.settle_speed_mm_s, above(0)}, &SolverSpec::settle_speed_mm_s},
  };
  return keys;
}

const std::vector<KeySpec>& solver_specs() {
  static const std::vector<KeySpec> specs = specs_of(solver_keys());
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
const std::vector<MemberKey<CochleaSpec>>& parametric_cochlea_keys() {
  const CochleaSpec& d = cochlea_defaults();
  // Segment counts are capped like the implant's elements: far beyond any use, short of a mesh
  // that would not fit in memory.
  constexpr Limit segments_cap = at_most(100000);
  static const std::vector<MemberKey<CochleaSpec>> keys{
      {{"basal_diameter", Kind::Number, Dimension::Length, Presence::Default, d.basal_diameter_mm,
       above(0)}, &CochleaSpec::basal_diameter_mm},
      // 0: from A by Alexiades et al. 2015 (CDL_LW = 4.16 A - 2.7 mm).
      {{"duct_length", Kind::Number, Dimension::Length, Presence::Default, d.duct_length_mm,
       at_least(0)}, &CochleaSpec::duct_length_mm},
      {{"turns", Kind::Number, Dimension::None, Presence::Default, d.turns, above(0), at_most(4)}, &CochleaSpec::turns},
      {{"height", Kind::Number, Dimension::Length, Presence::Default, d.height_mm, at_least(0)}, &CochleaSpec::height_mm},
      // At most `turns`: read_cochlea checks.
      {{"flat_turns", Kind::Number, Dimension::None, Presence::Default, d.flat_turns, at_least(0)}, &CochleaSpec::flat_turns},
      {{"lumen_height_base", Kind::Number, Dimension::Length, Presence::Default,
       d.lumen_height_base_mm, above(0)}, &CochleaSpec::lumen_height_base_mm},
      // At most the base's: read_cochlea checks.
      {{"lumen_height_apex", Kind::Number, Dimension::Length, Presence::Default,
       d.lumen_height_apex_mm, above(0)}, &CochleaSpec::lumen_height_apex_mm},
      {{"lumen_height_decay", Kind::Number, Dimension::Angle, Presence::Default,
       d.lumen_height_decay_deg, above(0)}, &CochleaSpec::lumen_height_decay_deg},
      {{"width_to_height", Kind::Number, Dimension::None, Presence::Default, d.width_to_height,
       above(0)}, &CochleaSpec::width_to_height},
      {{"ovoid", Kind::Number, Dimension::None, Presence::Default, d.ovoid, at_least(0),
       at_most(0.9)}, &CochleaSpec::ovoid},
      {{"membrane_width_base", Kind::Number, Dimension::Length, Presence::Default,
       d.membrane_width_base_mm, above(0)}, &CochleaSpec::membrane_width_base_mm},
      {{"membrane_width_apex", Kind::Number, Dimension::Length, Presence::Default,
       d.membrane_width_apex_mm, above(0)}, &CochleaSpec::membrane_width_apex_mm},
      {{"hook_length", Kind::Number, Dimension::Length, Presence::Default, d.hook_length_mm,
       at_least(0)}, &CochleaSpec::hook_length_mm},
      {{"round_window_bone", Kind::Number, Dimension::Length, Presence::Default,
       d.round_window_bone_mm, at_least(0), at_most(50)}, &CochleaSpec::round_window_bone_mm},
      {{"scale", Kind::Number, Dimension::None, Presence::Default, d.scale, above(0)}, &CochleaSpec::scale},
      {{"segments_per_turn", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.segments_per_turn}, at_least(8), segments_cap}, &CochleaSpec::segments_per_turn},
      {{"segments_around", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.segments_around}, at_least(8), segments_cap}, &CochleaSpec::segments_around},
      {{"membrane_segments_across", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.membrane_segments_across}, at_least(1), segments_cap}, &CochleaSpec::membrane_segments_across},
  };
  return keys;
}

const std::vector<KeySpec>& parametric_cochlea_specs() {
  static const std::vector<KeySpec> specs = specs_of(parametric_cochlea_keys());
  return specs;
}

/// [cochlea] keys of meshes from files (source = "mesh"). The Optional ones are required with
/// this source; read_cochlea checks, so that the other source may leave them out.
const std::vector<MemberKey<CochleaSpec>>& mesh_cochlea_keys() {
  const CochleaSpec& d = cochlea_defaults();
  static const std::vector<MemberKey<CochleaSpec>> keys{
      {{"wall_mesh", Kind::Text, Dimension::None, Presence::Optional}, &CochleaSpec::wall_mesh},
      {{"membrane_mesh", Kind::Text, Dimension::None, Presence::Optional}, &CochleaSpec::membrane_mesh},
      {{"mesh_scale", Kind::Number, Dimension::None, Presence::Default, d.mesh_scale, above(0)}, &CochleaSpec::mesh_scale},
      {{"mesh_rotation_axis", Kind::Vector3, Dimension::None, Presence::Default, vec3(d.mesh_rotation_axis)}, &CochleaSpec::mesh_rotation_axis},
      {{"mesh_rotation", Kind::Number, Dimension::Angle, Presence::Default, d.mesh_rotation_deg}, &CochleaSpec::mesh_rotation_deg},
      {{"mesh_translation", Kind::Vector3, Dimension::Length, Presence::Default, vec3(d.mesh_translation_mm)}, &CochleaSpec::mesh_translation_mm},
      {{"flip_winding", Kind::Bool, Dimension::None, Presence::Default, d.flip_winding}, &CochleaSpec::flip_winding},
      {{"entry_point", Kind::Vector3, Dimension::Length, Presence::Optional}, &CochleaSpec::entry_point_mm},
      {{"entry_tangent", Kind::Vector3, Dimension::None, Presence::Optional}, &CochleaSpec::entry_tangent},
      {{"modiolar_axis", Kind::Vector3, Dimension::None, Presence::Default, vec3(d.modiolar_axis)}, &CochleaSpec::modiolar_axis},
      {{"modiolus_point", Kind::Vector3, Dimension::Length, Presence::Default, vec3(d.modiolus_point_mm)}, &CochleaSpec::modiolus_point_mm},
  };
  return keys;
}

const std::vector<KeySpec>& mesh_cochlea_specs() {
  static const std::vector<KeySpec> specs = specs_of(mesh_cochlea_keys());
  return specs;
}

/// [cochlea]'s first key, whichever the source.
const MemberKey<CochleaSpec>& cochlea_source_key() {
  static const MemberKey<CochleaSpec> key{
      {"source", Kind::Text, Dimension::None, Presence::Default, cochlea_defaults().source}, &CochleaSpec::source};
  return key;
}

const std::vector<MemberKey<CochleaSpec>>& cochlea_keys_of(std::string_view source) {
  auto with_source = [](const std::vector<MemberKey<CochleaSpec>>& rest) {
    std::vector<MemberKey<CochleaSpec>> all{cochlea_source_key()};
    all.insert(all.end(), rest.begin(), rest.end());
    return all;
  };
  static const std::vector<MemberKey<CochleaSpec>> mesh = with_source(mesh_cochlea_keys());
  static const std::vector<MemberKey<CochleaSpec>> parametric = with_source(parametric_cochlea_keys());
  return source == "mesh" ? mesh : parametric;
}

/// [cochlea]: its source, then the keys of both sources (read_cochlea refuses the other one's).
const std::vector<KeySpec>& cochlea_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> all{cochlea_source_key().spec};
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
const std::vector<MemberKey<ContactSpec>>& contact_keys() {
  const ContactSpec& d = contact_defaults();
  static const std::vector<MemberKey<ContactSpec>> keys{
      // Coulomb's coefficient; measured ones for electrode arrays on the cochlea's walls are
      // below 1, so 10 is far beyond any use, short of a typo.
      {{"friction", Kind::Number, Dimension::None, Presence::Default, d.friction, at_least(0),
       at_most(10)}, &ContactSpec::friction},
      {{"margin", Kind::Number, Dimension::Length, Presence::Default, d.margin_mm, at_least(0)}, &ContactSpec::margin_mm},
      // In local radii: at most 1, so that no wall slips between two collision points.
      {{"point_spacing", Kind::Number, Dimension::None, Presence::Default, d.point_spacing,
       above(0), at_most(1)}, &ContactSpec::point_spacing},
      {{"tolerance", Kind::Number, Dimension::None, Presence::Default, d.tolerance, above(0),
       below(1)}, &ContactSpec::tolerance},
      {{"max_iterations", Kind::Integer, Dimension::None, Presence::Default,
       std::int64_t{d.max_iterations}, at_least(1), int_cap}, &ContactSpec::max_iterations},
      {{"penetration_tolerance", Kind::Number, Dimension::Length, Presence::Default,
       d.penetration_tolerance_mm, above(0)}, &ContactSpec::penetration_tolerance_mm},
      // One of contact_modes: read_contact checks.
      {{"mode", Kind::Text, Dimension::None, Presence::Default, d.mode}, &ContactSpec::mode},
  };
  return keys;
}

const std::vector<KeySpec>& contact_specs() {
  static const std::vector<KeySpec> specs = specs_of(contact_keys());
  return specs;
}

/// [membrane]
const std::vector<MemberKey<MembraneSpec>>& membrane_keys() {
  static const MembraneSpec d;
  static const std::vector<MemberKey<MembraneSpec>> keys{
      {{"enabled", Kind::Bool, Dimension::None, Presence::Default, d.enabled}, &MembraneSpec::enabled},
      {{"thickness", Kind::Number, Dimension::Length, Presence::Default, d.thickness_mm, above(0)}, &MembraneSpec::thickness_mm},
      {{"youngs_modulus", Kind::Number, Dimension::Modulus, Presence::Default, d.youngs_modulus_MPa, above(0)}, &MembraneSpec::youngs_modulus_MPa},
      {{"poisson_ratio", Kind::Number, Dimension::None, Presence::Default, d.poisson_ratio, at_least(0),
       below(0.5)}, &MembraneSpec::poisson_ratio},
      // validation.md: more than 1e-6 E t A per triangle locks curved shells.
      {{"drilling_factor", Kind::Number, Dimension::None, Presence::Default, d.drilling_factor, above(0),
       at_most(1e-6)}, &MembraneSpec::drilling_factor},
      {{"rupture_force", Kind::Number, Dimension::Force, Presence::Default, d.rupture_force_N, above(0)}, &MembraneSpec::rupture_force_N},
      {{"rupture_stress", Kind::Number, Dimension::Modulus, Presence::Default, d.rupture_stress_MPa, at_least(0)}, &MembraneSpec::rupture_stress_MPa},
      {{"rupture_deflection", Kind::Number, Dimension::Length, Presence::Default, d.rupture_deflection_mm,
       at_least(0)}, &MembraneSpec::rupture_deflection_mm},
  };
  return keys;
}

const std::vector<KeySpec>& membrane_specs() {
  static const std::vector<KeySpec> specs = specs_of(membrane_keys());
  return specs;
}

/// [insertion]
const std::vector<MemberKey<InsertionSpec>>& insertion_keys() {
  static const InsertionSpec d;
  static const std::vector<MemberKey<InsertionSpec>> keys{
      // 90 deg would push along the entrance wall: no axis through the entry point enters.
      {{"angle", Kind::Number, Dimension::Angle, Presence::Default, d.angle_deg, at_least(0), at_most(89)}, &InsertionSpec::angle_deg},
      {{"azimuth", Kind::Number, Dimension::Angle, Presence::Default, d.azimuth_deg, at_least(-360),
       at_most(360)}, &InsertionSpec::azimuth_deg},
      {{"target_depth", Kind::Number, Dimension::Length, Presence::Default, d.target_depth_mm, above(0)}, &InsertionSpec::target_depth_mm},
      {{"step", Kind::Number, Dimension::Length, Presence::Default, d.step_mm, above(0)}, &InsertionSpec::step_mm},
      // 1 nm/s to 10 m/s: 1e-308 mm/s made every increment's time infinite.
      {{"speed", Kind::Number, Dimension::Speed, Presence::Default, d.speed_mm_s, at_least(1e-6), at_most(1e4)}, &InsertionSpec::speed_mm_s},
      {{"start_gap", Kind::Number, Dimension::Length, Presence::Default, d.start_gap_mm, at_least(0)}, &InsertionSpec::start_gap_mm},
      {{"force_limit", Kind::Number, Dimension::Force, Presence::Default, d.force_limit_N, above(0)}, &InsertionSpec::force_limit_N},
      {{"stall_window", Kind::Number, Dimension::Length, Presence::Default, d.stall_window_mm, above(0)}, &InsertionSpec::stall_window_mm},
      {{"stall_fraction", Kind::Number, Dimension::None, Presence::Default, d.stall_fraction, at_least(0),
       below(1)}, &InsertionSpec::stall_fraction},
      {{"buckle_deflection", Kind::Number, Dimension::Length, Presence::Default, d.buckle_deflection_mm,
       above(0)}, &InsertionSpec::buckle_deflection_mm},
      {{"fold_angle", Kind::Number, Dimension::Angle, Presence::Default, d.fold_angle_deg, above(0),
       at_most(180)}, &InsertionSpec::fold_angle_deg},
      {{"fold_length", Kind::Number, Dimension::Length, Presence::Default, d.fold_length_mm, above(0)}, &InsertionSpec::fold_length_mm},
      {{"guide", Kind::Text, Dimension::None, Presence::Default, d.guide}, &InsertionSpec::guide},
      {{"free_length", Kind::Number, Dimension::Length, Presence::Default, d.free_length_mm, at_least(0)}, &InsertionSpec::free_length_mm},
      {{"stop_rules", Kind::Bool, Dimension::None, Presence::Default, d.stop_rules}, &InsertionSpec::stop_rules},
  };
  return keys;
}

const std::vector<KeySpec>& insertion_specs() {
  static const std::vector<KeySpec> specs = specs_of(insertion_keys());
  return specs;
}

/// The key name a spec is known by in messages: with its canonical unit, if it has one.

std::string canonical_name(const KeySpec& spec) {
  const auto units = units_of(spec.dim);
  return units.empty() ? std::string(spec.stem) : spelled(spec.stem, units.front());
}

}  // namespace cisim::scene_detail
