#pragma once
/// @file scene_keys.hpp
/// @brief The scene file's keys, table by table: each key's stem, kind, dimension, default and
/// limits (engine units). The reader (scene_fields, scene_toml) checks a table against them.
/// Internal to engine/scene.

#include "engine/scene/scene.hpp"
#include "engine/scene/scene_units.hpp"

#include <Eigen/Core>

#include <array>
#include <climits>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace cisim::scene_detail {

/// What TOML value a key takes.
enum class Kind { Number, Integer, Vector3, Text, Bool, Table, TableArray };

/// Whether a key must be given.
enum class Presence {
  Required,  ///< missing is an error
  Default,   ///< missing takes KeySpec::fallback
  Optional,  ///< missing leaves no value; the table's reader decides
};

using Vec3 = std::array<double, 3>;
/// A resolved value in engine units (Table kinds carry no value, only the node).
using Value = std::variant<std::monostate, double, std::int64_t, Vec3, std::string, bool>;

/// A limit on a number, in engine units; inactive limits check nothing.
struct Limit {
  bool active = false;
  double value = 0.0;
  bool strict = false;
};
constexpr Limit no_limit{};
/// x > v
constexpr Limit above(double v) { return {true, v, true}; }
/// x >= v
constexpr Limit at_least(double v) { return {true, v, false}; }
/// x < v
constexpr Limit below(double v) { return {true, v, true}; }
/// x <= v
constexpr Limit at_most(double v) { return {true, v, false}; }

/// One key of a table: its name stem, what it holds, and what values it accepts.
struct KeySpec {
  std::string_view stem;  ///< the key without its unit suffix
  Kind kind;
  Dimension dim = Dimension::None;
  Presence presence = Presence::Required;
  Value fallback = {};
  Limit low = no_limit;
  Limit high = no_limit;
};

/// Where a key's value lives in its table's struct T, by the key's kind (Number: double,
/// Integer: int, Vector3, Text, Bool).
template <class T>
using Member = std::variant<double T::*, int T::*, Eigen::Vector3d T::*, std::string T::*, bool T::*>;

/// A key of a table that is read into T and printed from it as it is: its spec and its member.
/// One line a key: the reader (scene_fields.hpp, copy_members) and the printer
/// (scene_toml_write.cpp) both walk the list.
template <class T>
struct MemberKey {
  KeySpec spec;
  Member<T> member;
};

/// Integers land in C++ ints: cap them there unless a spec sets a tighter limit.
constexpr Limit int_cap = at_most(static_cast<double>(INT_MAX));

/// The top level of a scene file.

/// The values [contact]'s mode accepts.
constexpr std::array<std::string_view, 2> contact_modes{"coupled", "single_linearisation"};

/// The canonical spelling of a key: its stem in the engine's unit ("length_mm").
std::string canonical_name(const KeySpec& spec);

const std::vector<KeySpec>& root_specs();

/// [implant]
const std::vector<KeySpec>& implant_specs();

/// [[implant.sections]]
const std::vector<KeySpec>& section_specs();
/// ... with their members.
const std::vector<MemberKey<SectionSpec>>& section_keys();

/// [base]
const std::vector<KeySpec>& base_specs();

/// [load]
const std::vector<KeySpec>& load_specs();
/// ... with their members.
const std::vector<MemberKey<LoadSpec>>& load_keys();

/// [solver]
const std::vector<KeySpec>& solver_specs();
/// ... with their members.
const std::vector<MemberKey<SolverSpec>>& solver_keys();

/// [cochlea] keys of the built-in model (source = "parametric").
const std::vector<KeySpec>& parametric_cochlea_specs();
/// ... with their members.
const std::vector<MemberKey<CochleaSpec>>& parametric_cochlea_keys();

/// [cochlea] keys of meshes from files (source = "mesh"). The Optional ones are required with
/// this source; read_cochlea checks, so that the other source may leave them out.
const std::vector<KeySpec>& mesh_cochlea_specs();

/// [cochlea]: its source, then the keys of both sources (read_cochlea refuses the other one's).
const std::vector<KeySpec>& cochlea_specs();

/// [contact]
const std::vector<KeySpec>& contact_specs();
/// ... with their members.
const std::vector<MemberKey<ContactSpec>>& contact_keys();

/// [membrane]
const std::vector<KeySpec>& membrane_specs();
/// ... with their members.
const std::vector<MemberKey<MembraneSpec>>& membrane_keys();

/// [insertion]
const std::vector<KeySpec>& insertion_specs();
/// ... with their members.
const std::vector<MemberKey<InsertionSpec>>& insertion_keys();

}  // namespace cisim::scene_detail
