/// @file scene_toml_write.cpp
/// @brief Writes a scene back as TOML, every key explicit, each float as the bits it holds: a
/// printed scene parses back to the same BeamScene (the reader: scene_toml.cpp).

#include "engine/scene/scene.hpp"

#include <Eigen/Core>
#include <fmt/format.h>

#include <string>
#include <string_view>

namespace cisim {
namespace {

/// A double as a TOML float that parses back to the same bits ("25" becomes "25.0").
std::string toml_float(double x) {
  std::string s = fmt::format("{:.17g}", x);
  // Without a '.' or exponent TOML reads an integer, which would lose the sign of -0.0.
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

/// "[x, y, z]" with each component as a round-tripping float.
std::string toml_vector(const Eigen::Vector3d& v) {
  return fmt::format("[{}, {}, {}]", toml_float(v[0]), toml_float(v[1]), toml_float(v[2]));
}

/// A TOML basic string: quotes, backslashes and control characters escaped.
std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
          out += fmt::format("\\u{:04X}", static_cast<unsigned char>(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

/// The [cochlea] table: only the keys of its source (the parser refuses the other source's);
/// paths as resolved.
std::string cochlea_toml(const CochleaSpec& c) {
  std::string out = "\n[cochlea]\n";
  out += fmt::format("source = {}\n", toml_string(c.source));
  if (c.source == "mesh") {
    out += fmt::format("wall_mesh = {}\n", toml_string(c.wall_mesh));
    if (!c.membrane_mesh.empty())
      out += fmt::format("membrane_mesh = {}\n", toml_string(c.membrane_mesh));
    out += fmt::format("mesh_scale = {}\n", toml_float(c.mesh_scale));
    out += fmt::format("mesh_rotation_axis = {}\n", toml_vector(c.mesh_rotation_axis));
    out += fmt::format("mesh_rotation_deg = {}\n", toml_float(c.mesh_rotation_deg));
    out += fmt::format("mesh_translation_mm = {}\n", toml_vector(c.mesh_translation_mm));
    out += fmt::format("flip_winding = {}\n", c.flip_winding);
    out += fmt::format("entry_point_mm = {}\n", toml_vector(c.entry_point_mm));
    out += fmt::format("entry_tangent = {}\n", toml_vector(c.entry_tangent));
    out += fmt::format("modiolar_axis = {}\n", toml_vector(c.modiolar_axis));
    out += fmt::format("modiolus_point_mm = {}\n", toml_vector(c.modiolus_point_mm));
    return out;
  }
  out += fmt::format("basal_diameter_mm = {}\n", toml_float(c.basal_diameter_mm));
  out += fmt::format("duct_length_mm = {}\n", toml_float(c.duct_length_mm));
  out += fmt::format("turns = {}\n", toml_float(c.turns));
  out += fmt::format("height_mm = {}\n", toml_float(c.height_mm));
  out += fmt::format("flat_turns = {}\n", toml_float(c.flat_turns));
  out += fmt::format("lumen_height_base_mm = {}\n", toml_float(c.lumen_height_base_mm));
  out += fmt::format("lumen_height_apex_mm = {}\n", toml_float(c.lumen_height_apex_mm));
  out += fmt::format("lumen_height_decay_deg = {}\n", toml_float(c.lumen_height_decay_deg));
  out += fmt::format("width_to_height = {}\n", toml_float(c.width_to_height));
  out += fmt::format("ovoid = {}\n", toml_float(c.ovoid));
  out += fmt::format("membrane_width_base_mm = {}\n", toml_float(c.membrane_width_base_mm));
  out += fmt::format("membrane_width_apex_mm = {}\n", toml_float(c.membrane_width_apex_mm));
  out += fmt::format("hook_length_mm = {}\n", toml_float(c.hook_length_mm));
  out += fmt::format("round_window_bone_mm = {}\n", toml_float(c.round_window_bone_mm));
  out += fmt::format("scale = {}\n", toml_float(c.scale));
  out += fmt::format("segments_per_turn = {}\n", c.segments_per_turn);
  out += fmt::format("segments_around = {}\n", c.segments_around);
  out += fmt::format("membrane_segments_across = {}\n", c.membrane_segments_across);
  return out;
}

/// The source name made safe for a one-line comment.
std::string comment_safe(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return out;
}

}  // namespace

std::string cochlea_to_toml(const CochleaSpec& cochlea) { return cochlea_toml(cochlea); }

std::string membrane_to_toml(const MembraneSpec& m) {
  std::string out = "\n[membrane]\n";
  out += fmt::format("enabled = {}\n", m.enabled);
  out += fmt::format("thickness_mm = {}\n", toml_float(m.thickness_mm));
  out += fmt::format("youngs_modulus_MPa = {}\n", toml_float(m.youngs_modulus_MPa));
  out += fmt::format("poisson_ratio = {}\n", toml_float(m.poisson_ratio));
  out += fmt::format("drilling_factor = {}\n", toml_float(m.drilling_factor));
  out += fmt::format("rupture_force_N = {}\n", toml_float(m.rupture_force_N));
  out += fmt::format("rupture_stress_MPa = {}\n", toml_float(m.rupture_stress_MPa));
  out += fmt::format("rupture_deflection_mm = {}\n", toml_float(m.rupture_deflection_mm));
  return out;
}

std::string to_toml(const BeamScene& scene) {
  std::string out = fmt::format("# cisim resolved scene (source: {})\n", comment_safe(scene.source_name));
  out += fmt::format("title = {}\n\n", toml_string(scene.title));

  out += fmt::format("[implant]\nelements = {}\n", scene.implant.elements);
  for (const SectionSpec& s : scene.implant.sections) {
    out += "\n[[implant.sections]]\n";
    out += fmt::format("length_mm = {}\n", toml_float(s.length_mm));
    out += fmt::format("diameter_start_mm = {}\n", toml_float(s.diameter_start_mm));
    out += fmt::format("diameter_end_mm = {}\n", toml_float(s.diameter_end_mm));
    out += fmt::format("youngs_modulus_MPa = {}\n", toml_float(s.youngs_modulus_MPa));
    out += fmt::format("poisson_ratio = {}\n", toml_float(s.poisson_ratio));
    out += fmt::format("density_kg_m3 = {}\n", toml_float(s.density_kg_m3));
    out += fmt::format("rest_curvature_1_mm = {}\n", toml_vector(s.rest_curvature_1_mm));
  }

  if (!scene.has_insertion) {  // an insertion sets the tool's pose and push itself
    out += "\n[base]\n";
    out += fmt::format("position_mm = {}\n", toml_vector(scene.base.position_mm));
    out += fmt::format("axis = {}\n", toml_vector(scene.base.axis));
    out += fmt::format("normal = {}\n", toml_vector(scene.base.normal));

    out += "\n[load]\n";
    out += fmt::format("tip_force_N = {}\n", toml_vector(scene.load.tip_force_N));
    out += fmt::format("tip_moment_N_mm = {}\n", toml_vector(scene.load.tip_moment_N_mm));
    out += fmt::format("base_displacement_mm = {}\n", toml_vector(scene.load.base_displacement_mm));
    out += fmt::format("steps = {}\n", scene.load.steps);
  }

  out += "\n[solver]\n";
  out += fmt::format("residual_tolerance = {}\n", toml_float(scene.solver.residual_tolerance));
  out += fmt::format("increment_tolerance = {}\n", toml_float(scene.solver.increment_tolerance));
  out += fmt::format("max_iterations = {}\n", scene.solver.max_iterations);
  out += fmt::format("max_step_cuts = {}\n", scene.solver.max_step_cuts);
  out += fmt::format("newton_budget_per_step = {}\n", scene.solver.newton_budget_per_step);
  out += fmt::format("newton_budget_min = {}\n", scene.solver.newton_budget_min);
  out += fmt::format("dynamics = {}\n", scene.solver.dynamics ? "true" : "false");
  out += fmt::format("stability_check = {}\n", scene.solver.stability_check ? "true" : "false");
  out += fmt::format("time_step_s = {}\n", toml_float(scene.solver.time_step_s));
  out += fmt::format("damping_time_s = {}\n", toml_float(scene.solver.damping_time_s));
  out += fmt::format("settle_speed_mm_s = {}\n", toml_float(scene.solver.settle_speed_mm_s));

  if (scene.has_cochlea) out += cochlea_toml(scene.cochlea);

  if (scene.has_contact) {
    const ContactSpec& c = scene.contact;
    out += "\n[contact]\n";
    out += fmt::format("friction = {}\n", toml_float(c.friction));
    out += fmt::format("margin_mm = {}\n", toml_float(c.margin_mm));
    out += fmt::format("point_spacing = {}\n", toml_float(c.point_spacing));
    out += fmt::format("tolerance = {}\n", toml_float(c.tolerance));
    out += fmt::format("max_iterations = {}\n", c.max_iterations);
    out += fmt::format("penetration_tolerance_mm = {}\n", toml_float(c.penetration_tolerance_mm));
    out += fmt::format("mode = {}\n", toml_string(c.mode));
  }
  if (scene.has_contact && (scene.cochlea.source != "mesh" || !scene.cochlea.membrane_mesh.empty()))
    out += membrane_to_toml(scene.membrane);
  if (scene.has_insertion) {
    const InsertionSpec& in = scene.insertion;
    out += "\n[insertion]\n";
    out += fmt::format("angle_deg = {}\n", toml_float(in.angle_deg));
    out += fmt::format("azimuth_deg = {}\n", toml_float(in.azimuth_deg));
    out += fmt::format("target_depth_mm = {}\n", toml_float(in.target_depth_mm));
    out += fmt::format("step_mm = {}\n", toml_float(in.step_mm));
    out += fmt::format("speed_mm_s = {}\n", toml_float(in.speed_mm_s));
    out += fmt::format("start_gap_mm = {}\n", toml_float(in.start_gap_mm));
    out += fmt::format("force_limit_N = {}\n", toml_float(in.force_limit_N));
    out += fmt::format("stall_window_mm = {}\n", toml_float(in.stall_window_mm));
    out += fmt::format("stall_fraction = {}\n", toml_float(in.stall_fraction));
    out += fmt::format("buckle_deflection_mm = {}\n", toml_float(in.buckle_deflection_mm));
    out += fmt::format("fold_angle_deg = {}\n", toml_float(in.fold_angle_deg));
    out += fmt::format("fold_length_mm = {}\n", toml_float(in.fold_length_mm));
    out += fmt::format("guide = {}\n", toml_string(in.guide));
    out += fmt::format("free_length_mm = {}\n", toml_float(in.free_length_mm));
    out += fmt::format("stop_rules = {}\n", in.stop_rules ? "true" : "false");
  }
  return out;
}

}  // namespace cisim
