/// @file scene_toml_write.cpp
/// @brief Writes a scene back as TOML, every key explicit, each float as the bits it holds: a
/// printed scene parses back to the same BeamScene (the reader: scene_toml.cpp).

#include "engine/scene/scene.hpp"
#include "engine/scene/scene_keys.hpp"

#include <Eigen/Core>
#include <fmt/format.h>

#include <string>
#include <string_view>
#include <variant>
#include <vector>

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

/// A table's member keys as TOML lines, in their list's order, each under its canonical name.
template <class T>
std::string member_keys_toml(const std::vector<scene_detail::MemberKey<T>>& keys, const T& in) {
  std::string out;
  for (const scene_detail::MemberKey<T>& k : keys) {
    const std::string name = scene_detail::canonical_name(k.spec);
    if (const auto* m = std::get_if<double T::*>(&k.member)) out += fmt::format("{} = {}\n", name, toml_float(in.*(*m)));
    else if (const auto* i = std::get_if<int T::*>(&k.member)) out += fmt::format("{} = {}\n", name, in.*(*i));
    else if (const auto* v = std::get_if<Eigen::Vector3d T::*>(&k.member))
      out += fmt::format("{} = {}\n", name, toml_vector(in.*(*v)));
    else if (const auto* t = std::get_if<std::string T::*>(&k.member))
      out += fmt::format("{} = {}\n", name, toml_string(in.*(*t)));
    else if (const auto* b = std::get_if<bool T::*>(&k.member))
      out += fmt::format("{} = {}\n", name, in.*(*b) ? "true" : "false");
  }
  return out;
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
  out += member_keys_toml(scene_detail::parametric_cochlea_keys(), c);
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
  return "\n[membrane]\n" + member_keys_toml(scene_detail::membrane_keys(), m);
}

std::string to_toml(const BeamScene& scene) {
  std::string out = fmt::format("# cisim resolved scene (source: {})\n", comment_safe(scene.source_name));
  out += fmt::format("title = {}\n\n", toml_string(scene.title));

  out += fmt::format("[implant]\nelements = {}\n", scene.implant.elements);
  for (const SectionSpec& s : scene.implant.sections) {
    out += "\n[[implant.sections]]\n";
    out += member_keys_toml(scene_detail::section_keys(), s);
  }

  if (!scene.has_insertion) {  // an insertion sets the tool's pose and push itself
    out += "\n[base]\n";
    out += fmt::format("position_mm = {}\n", toml_vector(scene.base.position_mm));
    out += fmt::format("axis = {}\n", toml_vector(scene.base.axis));
    out += fmt::format("normal = {}\n", toml_vector(scene.base.normal));

    out += "\n[load]\n" + member_keys_toml(scene_detail::load_keys(), scene.load);
  }

  out += "\n[solver]\n" + member_keys_toml(scene_detail::solver_keys(), scene.solver);

  if (scene.has_cochlea) out += cochlea_toml(scene.cochlea);

  if (scene.has_contact) out += "\n[contact]\n" + member_keys_toml(scene_detail::contact_keys(), scene.contact);
  if (scene.has_contact && (scene.cochlea.source != "mesh" || !scene.cochlea.membrane_mesh.empty()))
    out += membrane_to_toml(scene.membrane);
  if (scene.has_insertion) out += "\n[insertion]\n" + member_keys_toml(scene_detail::insertion_keys(), scene.insertion);
  return out;
}

}  // namespace cisim
