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

/// A table's member keys as TOML lines, in their list's order, each under its canonical name. An
/// optional text left empty is left out (the reader refuses an empty path).
template <class T>
std::string member_keys_toml(const std::vector<scene_detail::MemberKey<T>>& keys, const T& in) {
  std::string out;
  for (const scene_detail::MemberKey<T>& k : keys) {
    const std::string name = scene_detail::canonical_name(k.spec);
    if (const auto* t = std::get_if<std::string T::*>(&k.member);
        t && k.spec.presence == scene_detail::Presence::Optional && (in.*(*t)).empty())
      continue;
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

/// The source name made safe for a one-line comment.
std::string comment_safe(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return out;
}

}  // namespace

std::string cochlea_to_toml(const CochleaSpec& cochlea) {
  // Only the keys of its source: the reader refuses the other source's.
  return "\n[cochlea]\n" + member_keys_toml(scene_detail::cochlea_keys_of(cochlea.source), cochlea);
}

std::string membrane_to_toml(const MembraneSpec& m) {
  return "\n[membrane]\n" + member_keys_toml(scene_detail::membrane_keys(), m);
}

std::string to_toml(const BeamScene& scene) {
  std::string out = fmt::format("# cisim resolved scene (source: {})\n", comment_safe(scene.source_name));
  out += fmt::format("title = {}\n", toml_string(scene.title));
  scene_detail::for_each_table(scene, [&](std::string_view header, const std::string&, const auto& object,
                                          const auto& keys) {
    out += fmt::format("\n{}\n", header) + member_keys_toml(keys, object);
  });
  return out;
}

}  // namespace cisim
