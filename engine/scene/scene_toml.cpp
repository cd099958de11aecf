/// @file scene_toml.cpp
/// @brief Reads scene files (TOML) into a validated BeamScene (the printer: scene_toml_write.cpp).
///
/// Each table's keys are specs (scene_keys.hpp); one generic reader (scene_fields.hpp) checks a
/// TOML table against them and resolves units and defaults. Most keys are member keys, a spec and
/// the struct member it fills in one line: copy_members fills them and the printer prints them, so
/// a new key of any table is that one line. The code here does the rest: [base]'s and the mesh
/// cochlea's directions (normalised), paths (resolved), and the checks that involve several keys.

#include "engine/scene/scene.hpp"
#include "engine/scene/scene_checks.hpp"
#include "engine/scene/scene_fields.hpp"
#include "engine/scene/toml_guard.hpp"
#include "engine/scene/edit_distance.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string_view>
#include <variant>

namespace cisim {

namespace {

using namespace scene_detail;  // the key specs and the table reader

// ---------------------------------------------------------------------------------------------
// Per-table readers
// ---------------------------------------------------------------------------------------------

/// Relative tolerance below which a direction counts as already unit / already orthogonal.
/// Skipping the arithmetic then keeps a printed-and-reparsed scene bit-identical: re-normalising
/// a unit vector can move its last bits.
constexpr double already_exact = 1e-14;

/// Scales v to unit length unless it already is (to rounding).
Eigen::Vector3d normalised(const Eigen::Vector3d& v) {
  const double n = v.stableNorm();
  return std::abs(n - 1.0) <= already_exact ? v : Eigen::Vector3d(v / n);
}

/// A key's name as the user wrote it, without its table ("cochlea.turns_x" -> "turns_x").
std::string_view leaf(const Field& field) {
  const std::string_view key = field.key;
  return key.substr(key.rfind('.') + 1);
}

/// Fails at the keys of a problem a several-key check found (scene_checks.hpp), if it found one:
/// at the first of them the user wrote, or at the first one (defaulted, so at its table) when the
/// user wrote none.
void fail_on(const std::optional<KeysProblem>& problem, const Fields& f, const Source& src) {
  if (!problem) return;
  for (const std::string_view stem : problem->stems) {
    const Field& field = f.at(stem);
    if (field.node) fail(src, field.at, field.key, problem->reason);
  }
  const Field& first = f.at(problem->stems.front());
  fail(src, first.at, first.key, problem->reason);
}

/// Names a key in a message as the user wrote it.
KeyName as_written(const Fields& f) {
  return [&f](std::string_view stem) { return std::string(leaf(f.at(stem))); };
}

/// Fills a table whose keys all fill members of T ([load], [solver], [contact], [membrane]), then
/// runs its several-key check, if it has one.
template <class T>
T read_members(const toml::table& table, const std::vector<KeySpec>& specs, const std::vector<MemberKey<T>>& keys,
               const std::string& path, const Source& src, std::optional<KeysProblem> (*check)(const T&) = nullptr) {
  const Fields f = read_fields(table, specs, path, src);
  T out;
  copy_members(f, keys, out);
  if (check != nullptr) fail_on(check(out), f, src);
  return out;
}

/// Fills one section from its table.
SectionSpec read_section(const toml::table& table, const std::string& path, const Source& src) {
  const Fields f = read_fields(table, section_specs(), path, src);
  SectionSpec s;
  copy_members(f, section_keys(), s);
  if (!f.has("diameter_end")) s.diameter_end_mm = s.diameter_start_mm;  // untapered
  return s;
}

/// Fills the implant and its sections from [implant].
ImplantSpec read_implant(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, implant_specs(), "implant", src);
  ImplantSpec implant;
  copy_members(f, implant_keys(), implant);
  const toml::array& sections = f.array("sections");
  for (std::size_t i = 0; i < sections.size(); ++i)
    implant.sections.push_back(read_section(*sections.get(i)->as_table(),
                                            fmt::format("implant.sections[{}]", i), src));
  return implant;
}

/// Fills the base pose from [base]: a unit axis and a unit normal orthogonal to it.
BaseSpec read_base(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, base_specs(), "base", src);
  BaseSpec base;
  copy_members(f, base_keys(), base);

  const Field& axis_field = f.at("axis");
  const Eigen::Vector3d axis = base.axis;
  if (!(axis.stableNorm() > 0.0)) fail(src, axis_field.at, axis_field.key, "must not be zero");
  base.axis = normalised(axis);

  const Field& normal_field = f.at("normal");
  const Eigen::Vector3d normal = base.normal;
  if (!(normal.stableNorm() > 0.0)) fail(src, normal_field.at, normal_field.key, "must not be zero");
  // Gram-Schmidt, done twice: one pass leaves a residual along the axis of about eps / sin(angle),
  // the second removes it, so a reparsed normal is already orthogonal and stays untouched.
  Eigen::Vector3d n = normalised(normal);
  for (int pass = 0; pass < 2; ++pass) {
    const double along = n.dot(base.axis);
    if (std::abs(along) > already_exact * n.stableNorm()) n -= along * base.axis;
  }
  // Below ~1e-6 rad from the axis the normal's direction is mostly rounding noise.
  if (!(n.stableNorm() > 1e-6))
    fail(src, normal_field.at, normal_field.key,
         fmt::format("must not be parallel to axis [{}, {}, {}]", axis[0], axis[1], axis[2]));
  base.normal = normalised(n);
  return base;
}

/// The unit vector along a Vector3 key; zero is refused.
Eigen::Vector3d unit_direction(const Fields& f, std::string_view stem, const Source& src) {
  const Field& field = f.at(stem);
  const Eigen::Vector3d v = f.vector(stem);
  if (!(v.stableNorm() > 0.0)) fail(src, field.at, field.key, "must not be zero");
  return normalised(v);
}

/// A path a Text key names, made absolute: a relative one starts at the scene file's directory
/// (the current directory for text that came from no file).
std::string resolved_path(const Fields& f, std::string_view stem, const Source& src) {
  const Field& field = f.at(stem);
  const std::string& given = f.text(stem);
  if (given.empty()) fail(src, field.at, field.key, "must not be empty");
  std::error_code ec;
  const std::filesystem::path path = std::filesystem::absolute(src.directory / given, ec);
  if (ec)
    fail(src, field.at, field.key, fmt::format("cannot resolve '{}': {}", given, ec.message()));
  return path.lexically_normal().string();
}

/// Fills the cochlea from [cochlea]: the parametric model's keys, or the meshes' (not both).
CochleaSpec read_cochlea(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, cochlea_specs(), "cochlea", src);
  CochleaSpec c;
  const Field& source = f.at("source");
  c.source = f.text("source");
  if (c.source != "parametric" && c.source != "mesh")
    fail(src, source.at, source.key,
         fmt::format("must be \"parametric\" or \"mesh\", got \"{}\"", c.source));
  const bool mesh = c.source == "mesh";

  // A key of the other source would be ignored: refuse it rather than let it look as if it counts.
  for (const KeySpec& spec : mesh ? parametric_cochlea_specs() : mesh_cochlea_specs()) {
    const Field& field = f.at(spec.stem);
    if (field.node)
      fail(src, field.at, field.key,
           fmt::format("only with source = \"{}\"; this table has source = \"{}\"{}",
                       mesh ? "parametric" : "mesh", c.source,
                       source.node ? "" : " (the default)"));
  }

  if (!mesh) {
    copy_members(f, parametric_cochlea_keys(), c);
    fail_on(parametric_cochlea_problem(c, as_written(f)), f, src);
    return c;
  }

  for (const std::string_view stem : {"wall_mesh", "entry_point", "entry_tangent"}) {
    const Field& field = f.at(stem);
    if (!f.has(stem))
      fail(src, field.at, field.key, "missing required key (with source = \"mesh\")");
  }
  copy_members(f, mesh_cochlea_keys(), c);
  // As given, but paths made absolute and directions unit.
  c.wall_mesh = resolved_path(f, "wall_mesh", src);
  if (f.has("membrane_mesh")) c.membrane_mesh = resolved_path(f, "membrane_mesh", src);
  c.mesh_rotation_axis = unit_direction(f, "mesh_rotation_axis", src);
  c.entry_tangent = unit_direction(f, "entry_tangent", src);
  c.modiolar_axis = unit_direction(f, "modiolar_axis", src);
  fail_on(mesh_cochlea_problem(c, as_written(f)), f, src);
  return c;
}

/// Fills the insertion from [insertion]; the depth must leave the tool outside the entry.
InsertionSpec read_insertion(const toml::table& table, const Source& src, double implant_length_mm) {
  const Fields f = read_fields(table, insertion_specs(), "insertion", src);
  InsertionSpec in;
  copy_members(f, insertion_keys(), in);
  fail_on(insertion_problem(in, implant_length_mm), f, src);
  return in;
}

/// An optional table, or an empty one (all defaults) positioned at its parent.
const toml::table& table_or_empty(const toml::table* given) {
  static const toml::table empty;
  return given ? *given : empty;
}

/// Builds the scene from a parsed TOML document.
BeamScene read_scene(const toml::table& root, const Source& src) {
  const Fields f = read_fields(root, root_specs(), "", src);
  BeamScene scene;
  scene.title = f.text("title");
  scene.source_name = src.name;
  scene.implant = read_implant(*f.table("implant"), src);
  scene.base = read_base(table_or_empty(f.table("base")), src);
  scene.load = read_members(table_or_empty(f.table("load")), load_specs(), load_keys(), "load", src);
  scene.solver = read_members(table_or_empty(f.table("solver")), solver_specs(), solver_keys(), "solver", src,
                              solver_problem);
  if (const toml::table* cochlea = f.table("cochlea")) {
    scene.has_cochlea = true;
    scene.cochlea = read_cochlea(*cochlea, src);
  }
  if (const toml::table* contact = f.table("contact")) {
    scene.has_contact = true;
    scene.contact = read_members(*contact, contact_specs(), contact_keys(), "contact", src, contact_problem);
    // Contact is with the cochlea's walls: without them it would silently do nothing. Reported
    // at the table itself (its '['), as a missing key of it would be.
    if (!scene.has_cochlea)
      fail(src, contact->source().begin, f.at("contact").key,
           "[contact] needs walls: add a [cochlea] table");
    if (const auto too_big = contact_memory_problem(scene.implant.elements)) {
      const toml::node* elements = root.at_path("implant.elements").node();
      fail(src, elements ? elements->source().begin : contact->source().begin, "implant.elements", *too_big);
    }
  }
  if (const toml::table* membrane = f.table("membrane")) {
    scene.membrane = read_members(*membrane, membrane_specs(), membrane_keys(), "membrane", src);
    // A [membrane] that nothing would use is a mistake the user should hear of.
    if (!scene.has_contact)
      fail(src, membrane->source().begin, f.at("membrane").key,
           "[membrane] is a contact surface: add [cochlea] and [contact] tables");
    if (scene.cochlea.source == "mesh" && scene.cochlea.membrane_mesh.empty())
      fail(src, membrane->source().begin, f.at("membrane").key,
           "[membrane] needs a membrane: the loaded cochlea has no membrane_mesh");
  }
  if (const toml::table* insertion = f.table("insertion")) {
    scene.has_insertion = true;
    // 1e-8 is below an insertion's rounding floor (kInsertionResidualTolerance, scene.hpp).
    if (!root.at_path("solver.residual_tolerance")) scene.solver.residual_tolerance = kInsertionResidualTolerance;
    scene.insertion = read_insertion(*insertion, src, implant_length_mm(scene.implant));
    if (!scene.has_contact)
      fail(src, insertion->source().begin, f.at("insertion").key,
           "[insertion] pushes the implant into the cochlea: add [cochlea] and [contact] tables");
    // The insertion places the tool and moves it: a [base] or [load] beside it would be ignored.
    for (const char* placed : {"base", "load"}) {
      if (const toml::table* t = f.table(placed))
        fail(src, t->source().begin, f.at(placed).key,
             fmt::format("[{}] is set by [insertion] (the tool's pose and push): remove it", placed));
    }
  }
  return scene;
}

/// Whether a table writes `stem` in any of its dimension's units ("step_mm", "step_um", ...).
bool written_in_any_unit(const toml::table& table, std::string_view stem, Dimension dim) {
  for (const Unit& unit : units_of(dim))
    if (table.contains(spelled(stem, unit))) return true;
  return false;
}

/// `preset = "fast"` (or "accurate"): the preset's elements, push increment, Newton tolerance and
/// built-in wall mesh wherever the file does not write them, so a key written beside the preset wins. Filled in
/// before the tables are read, so every check of those keys sees the preset's values.
void fill_preset_defaults(toml::table& root, const Source& src) {
  const toml::node* node = root.get("preset");
  if (node == nullptr) return;
  const toml::source_position at = node->source().begin;
  const auto* name = node->as_string();
  if (name == nullptr) fail(src, at, "preset", fmt::format("expected a string: {}", resolution_preset_names()));
  const ResolutionPreset* preset = find_resolution_preset(name->get());
  if (preset == nullptr)
    fail(src, at, "preset",
         fmt::format("unknown preset \"{}\": expected {}", name->get(), resolution_preset_names()));
  toml::table* insertion = root["insertion"].as_table();
  if (insertion == nullptr)
    fail(src, at, "preset", "a preset sets an insertion's resolution: add an [insertion] table");
  if (toml::table* implant = root["implant"].as_table(); implant && !implant->contains("elements"))
    implant->insert("elements", preset->elements);
  if (!written_in_any_unit(*insertion, "step", Dimension::Length)) insertion->insert("step_mm", preset->step_mm);
  // The built-in wall's mesh; a mesh cochlea's keys are its files'.
  if (toml::table* cochlea = root["cochlea"].as_table()) {
    const auto* source = cochlea->get_as<std::string>("source");
    if (source == nullptr || source->get() == "parametric") {
      if (!cochlea->contains("segments_around")) cochlea->insert("segments_around", preset->segments_around);
      if (!cochlea->contains("segments_per_turn")) cochlea->insert("segments_per_turn", preset->segments_per_turn);
    }
  }
  if (!root.contains("solver")) root.insert("solver", toml::table{});
  if (toml::table* solver = root["solver"].as_table(); solver && !solver->contains("residual_tolerance"))
    solver->insert("residual_tolerance", preset->residual_tolerance);
  root.erase("preset");
}

/// Parses TOML text and builds the scene; `src` says where it came from.
BeamScene parse_text(const std::string& text, const Source& src) {
  // Passed as string_views: toml::parse is ambiguous for other string types.
  const std::string_view doc = text;
  const std::string_view name = src.name;
  refuse_deep_toml_keys(doc, src.name);  // before toml++ 3.3.0 can overflow its stack on one
  toml::table root;
  try {
    root = toml::parse(doc, name);
  } catch (const toml::parse_error& e) {
    fail(src, e.source().begin, "", fmt::format("TOML syntax error: {}", e.description()));
  }
  fill_preset_defaults(root, src);
  return read_scene(root, src);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------

SceneError::SceneError(std::string file, int line, int column, std::string key,
                       const std::string& what)
    : std::runtime_error(format_error(file, line, column, key, what)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_(std::move(key)) {}

BeamScene parse_scene_text(const std::string& text, const std::string& source_name) {
  // No file: relative paths in the scene start at the current directory.
  return parse_text(text, Source{source_name, {}});
}

std::string read_text_file(const std::string& path, std::string_view kind) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw SceneError(path, 0, 0, "", "file not found");
  if (fs::is_directory(path, ec)) throw SceneError(path, 0, 0, "", fmt::format("is a directory, not a {} file", kind));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path, 0, 0, "", fmt::format("cannot open: {}", std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path, 0, 0, "", "cannot read the file");
  return text.str();
}

BeamScene parse_scene_file(const std::string& path) {
  return parse_text(read_text_file(path, "scene"), Source{path, std::filesystem::path(path).parent_path()});
}

}  // namespace cisim
