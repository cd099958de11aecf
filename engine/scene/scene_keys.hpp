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
/// ... its member keys (the sections are a table array, read apart).
const std::vector<MemberKey<ImplantSpec>>& implant_keys();

/// [[implant.sections]]
const std::vector<KeySpec>& section_specs();
/// ... with their members.
const std::vector<MemberKey<SectionSpec>>& section_keys();

/// [base]
const std::vector<KeySpec>& base_specs();
/// ... with their members (read_base normalises the directions after the copy).
const std::vector<MemberKey<BaseSpec>>& base_keys();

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
/// ... with their members (read_cochlea resolves the paths and normalises the directions after
/// the copy).
const std::vector<MemberKey<CochleaSpec>>& mesh_cochlea_keys();

/// The whole [cochlea] table of one source, as printed: source, then that source's member keys.
const std::vector<MemberKey<CochleaSpec>>& cochlea_keys_of(std::string_view source);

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

/// Calls visit(header, path, object, keys) for each table a scene's file holds, in the order
/// to_toml prints them: `header` as printed ("[implant]", "[[implant.sections]]"), `path` as a
/// study names the table's keys ("implant", "implant.sections[0]"), `object` the struct the keys
/// fill. Scene is BeamScene, const or not. The printer and the study's key paths both walk it.
template <class Scene, class Visit>
void for_each_table(Scene& scene, Visit&& visit) {
  visit("[implant]", std::string("implant"), scene.implant, implant_keys());
  for (std::size_t i = 0; i < scene.implant.sections.size(); ++i)
    visit("[[implant.sections]]", "implant.sections[" + std::to_string(i) + "]", scene.implant.sections[i],
          section_keys());
  if (!scene.has_insertion) {  // an insertion sets the tool's pose and push itself
    visit("[base]", std::string("base"), scene.base, base_keys());
    visit("[load]", std::string("load"), scene.load, load_keys());
  }
  visit("[solver]", std::string("solver"), scene.solver, solver_keys());
  if (scene.has_cochlea)
    visit("[cochlea]", std::string("cochlea"), scene.cochlea, cochlea_keys_of(scene.cochlea.source));
  if (scene.has_contact) visit("[contact]", std::string("contact"), scene.contact, contact_keys());
  // The membrane's table where there is a membrane to set (has_membrane, but enabled or not).
  if (scene.has_contact && (scene.cochlea.source != "mesh" || !scene.cochlea.membrane_mesh.empty()))
    visit("[membrane]", std::string("membrane"), scene.membrane, membrane_keys());
  if (scene.has_insertion) visit("[insertion]", std::string("insertion"), scene.insertion, insertion_keys());
}

}  // namespace cisim::scene_detail
