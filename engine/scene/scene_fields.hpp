#pragma once
/// @file scene_fields.hpp
/// @brief Reads one TOML table of a scene against its key specs (scene_keys.hpp): refuses unknown
/// keys and units, converts to engine units, checks types and limits, fills in defaults, and
/// says file:line:column:key when it refuses. Internal to engine/scene.

#include "engine/scene/scene_keys.hpp"

#include <Eigen/Core>
#include <toml++/toml.h>

#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace cisim::scene_detail {

/// Where the text being parsed came from; carried through the reader for error messages and for
/// the paths a scene names.
struct Source {
  std::string name;
  std::filesystem::path directory;  ///< where relative paths start; empty: the current directory
};

/// Formats "file:line:column: key: reason", leaving out what is unknown.
std::string format_error(const std::string& file, int line, int column, const std::string& key,
                         const std::string& reason);

/// Throws SceneError at a TOML source position.
[[noreturn]] void fail(const Source& src, const toml::source_position& at, const std::string& key,
                       const std::string& reason);

/// "a.b" from a table path and a key (the root's path is empty).
std::string join(const std::string& path, std::string_view key);

/// One resolved key of a table.
struct Field {
  Value value;                         ///< engine units; empty for tables and absent optionals
  const toml::node* node = nullptr;    ///< the TOML node, null when defaulted
  toml::source_position at;            ///< the key's position, or the table's when defaulted
  std::string key;                     ///< dotted path, as written (or canonical when defaulted)
};

/// The resolved keys of one table, by stem; every spec has an entry.
class Fields {
 public:
  Field& operator[](std::string_view stem) { return by_stem_[stem]; }
  const Field& at(std::string_view stem) const { return by_stem_.at(stem); }
  bool has(std::string_view stem) const { return at(stem).node || !holds_nothing(stem); }
  double number(std::string_view stem) const { return std::get<double>(at(stem).value); }
  int integer(std::string_view stem) const {
    return static_cast<int>(std::get<std::int64_t>(at(stem).value));
  }
  Eigen::Vector3d vector(std::string_view stem) const {
    const Vec3& v = std::get<Vec3>(at(stem).value);
    return {v[0], v[1], v[2]};
  }
  const std::string& text(std::string_view stem) const {
    return std::get<std::string>(at(stem).value);
  }
  bool boolean(std::string_view stem) const { return std::get<bool>(at(stem).value); }
  /// The sub-table under a Table key, or null when it was not given.
  const toml::table* table(std::string_view stem) const {
    const toml::node* n = at(stem).node;
    return n ? n->as_table() : nullptr;
  }
  /// The array under a TableArray key (always given: such keys are required).
  const toml::array& array(std::string_view stem) const { return *at(stem).node->as_array(); }

 private:
  bool holds_nothing(std::string_view stem) const {
    return std::holds_alternative<std::monostate>(at(stem).value);
  }
  std::map<std::string_view, Field> by_stem_;
};

/// Why x (engine units) is refused by the spec's limits ("must be > 0 mm, got -3"), if it is.
std::optional<std::string> range_problem(const KeySpec& spec, double x);

/// Checks a TOML table against its specs and resolves every key (unit conversion, defaults).
Fields read_fields(const toml::table& table, std::span<const KeySpec> specs, const std::string& path,
                   const Source& src);

/// Copies each member key's resolved value (engine units) into its member of `out`; an optional
/// key left out leaves its member as it is (the table's reader decides).
template <class T>
void copy_members(const Fields& f, const std::vector<MemberKey<T>>& keys, T& out) {
  for (const MemberKey<T>& k : keys) {
    const std::string_view stem = k.spec.stem;
    if (std::holds_alternative<std::monostate>(f.at(stem).value)) continue;
    if (const auto* m = std::get_if<double T::*>(&k.member)) out.*(*m) = f.number(stem);
    else if (const auto* i = std::get_if<int T::*>(&k.member)) out.*(*i) = f.integer(stem);
    else if (const auto* v = std::get_if<Eigen::Vector3d T::*>(&k.member)) out.*(*v) = f.vector(stem);
    else if (const auto* t = std::get_if<std::string T::*>(&k.member)) out.*(*t) = f.text(stem);
    else if (const auto* b = std::get_if<bool T::*>(&k.member)) out.*(*b) = f.boolean(stem);
  }
}

}  // namespace cisim::scene_detail
