/// @file scene_toml.cpp
/// @brief Reads scene files (TOML) into a validated BeamScene (the printer: scene_toml_write.cpp).
///
/// Each table's keys are specs (scene_keys.hpp); one generic reader (scene_fields.hpp) checks a
/// TOML table against them and resolves units and defaults. Most keys are member keys, a spec and
/// the struct member it fills in one line: copy_members fills them and the printer prints them, so
/// a new key of [[implant.sections]], [load], [solver], the parametric [cochlea], [contact],
/// [membrane] or [insertion] is that one line. The code here does the rest: [base]'s and the mesh
/// cochlea's directions (normalised), paths (resolved), and the checks that involve several keys.

#include "engine/scene/scene.hpp"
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
  implant.elements = f.integer("elements");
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
  base.position_mm = f.vector("position");

  const Field& axis_field = f.at("axis");
  const Eigen::Vector3d axis = f.vector("axis");
  if (!(axis.stableNorm() > 0.0)) fail(src, axis_field.at, axis_field.key, "must not be zero");
  base.axis = normalised(axis);

  const Field& normal_field = f.at("normal");
  const Eigen::Vector3d normal = f.vector("normal");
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

/// Fills the tip loads from [load].
LoadSpec read_load(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, load_specs(), "load", src);
  LoadSpec load;
  copy_members(f, load_keys(), load);
  return load;
}

/// Fills the solver settings from [solver].
SolverSpec read_solver(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, solver_specs(), "solver", src);
  SolverSpec solver;
  copy_members(f, solver_keys(), solver);
  if (solver.stability_check && !solver.dynamics) {
    const Field& check = f.at("stability_check");
    fail(src, check.at, check.key, "needs dynamics = true: an unstable equilibrium is left dynamically");
  }
  return solver;
}

/// A key's name as the user wrote it, without its table ("cochlea.turns_x" -> "turns_x").
std::string_view leaf(const Field& field) {
  const std::string_view key = field.key;
  return key.substr(key.rfind('.') + 1);
}

/// Fails a check that involves several keys: at the first of them the user wrote, or at the
/// first one (defaulted, so at its table) when the user wrote none.
[[noreturn]] void fail_keys(const Source& src, std::initializer_list<const Field*> fields,
                            const std::string& reason) {
  for (const Field* field : fields)
    if (field->node) fail(src, field->at, field->key, reason);
  const Field& first = **fields.begin();
  fail(src, first.at, first.key, reason);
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

/// The checks of the parametric model that involve several keys (each key's own range is in its
/// spec). The generator checks the whole geometry again (turns apart, the lumen clear of the
/// modiolus at every angle); these catch, with a position in the file, what is wrong at a glance.
void check_parametric_cochlea(const Fields& f, const CochleaSpec& c, const Source& src) {
  const Field& turns = f.at("turns");
  const Field& flat_turns = f.at("flat_turns");
  if (!(c.flat_turns <= c.turns))
    fail_keys(src, {&flat_turns, &turns},
              fmt::format("{} = {} must be <= {} = {}", leaf(flat_turns), c.flat_turns,
                          leaf(turns), c.turns));

  const Field& base = f.at("lumen_height_base");
  const Field& apex = f.at("lumen_height_apex");
  const Field& decay = f.at("lumen_height_decay");
  const Field& ratio = f.at("width_to_height");
  const Field& diameter = f.at("basal_diameter");
  if (!(c.lumen_height_apex_mm <= c.lumen_height_base_mm))
    fail_keys(src, {&apex, &base},
              fmt::format("{} = {} mm must be <= {} = {} mm (the lumen narrows toward the apex)",
                          leaf(apex), c.lumen_height_apex_mm, leaf(base), c.lumen_height_base_mm));

  // The lumen lies inside the lateral wall, whose distance from the modiolar axis over the basal
  // turn averages half the basal diameter (at 0 and 180 deg the two sum to it): a wider lumen
  // cannot fit between the wall and the axis.
  const double base_width_mm = c.width_to_height * c.lumen_height_base_mm;
  if (!(base_width_mm < 0.5 * c.basal_diameter_mm))
    fail_keys(src, {&base, &ratio, &diameter},
              fmt::format("the lumen at the base is wider than half the basal diameter: "
                          "{} * {} = {} * {} mm = {:.6g} mm must be < {} / 2 = {:.6g} mm",
                          leaf(ratio), leaf(base), c.width_to_height, c.lumen_height_base_mm,
                          base_width_mm, leaf(diameter), 0.5 * c.basal_diameter_mm));

  // The membrane spans part of the lumen's roof: narrower than the lumen everywhere. Its width is
  // linear in the angle, the lumen's width an exponential decay (CochleaSpec), so their
  // difference is convex: smallest at the base, at the apex, or where its slope is zero.
  const Field& membrane_base = f.at("membrane_width_base");
  const Field& membrane_apex = f.at("membrane_width_apex");
  const double end_deg = c.turns * 360.0;
  const double drop_mm = c.width_to_height * (c.lumen_height_base_mm - c.lumen_height_apex_mm);
  const double membrane_slope_mm_deg =
      (c.membrane_width_apex_mm - c.membrane_width_base_mm) / end_deg;
  auto lumen_width_mm = [&](double angle_deg) {
    return c.width_to_height * c.lumen_height_apex_mm +
           drop_mm * std::exp(-angle_deg / c.lumen_height_decay_deg);
  };
  auto membrane_width_mm = [&](double angle_deg) {
    return c.membrane_width_base_mm + membrane_slope_mm_deg * angle_deg;
  };
  if (!(c.membrane_width_base_mm < base_width_mm))
    fail_keys(src, {&membrane_base, &ratio, &base},
              fmt::format("{} = {} mm must be < the lumen's width at the base, {} * {} = {:.6g} mm",
                          leaf(membrane_base), c.membrane_width_base_mm, leaf(ratio), leaf(base),
                          base_width_mm));
  const double apex_width_mm = lumen_width_mm(end_deg);
  if (!(c.membrane_width_apex_mm < apex_width_mm))
    fail_keys(src, {&membrane_apex, &ratio, &apex, &decay, &turns},
              fmt::format("{} = {} mm must be < the lumen's width at the apex ({} deg), {} * the "
                          "lumen height there (from {}, {}, {}) = {:.6g} mm",
                          leaf(membrane_apex), c.membrane_width_apex_mm, end_deg, leaf(ratio),
                          leaf(base), leaf(apex), leaf(decay), apex_width_mm));
  if (membrane_slope_mm_deg < 0.0 && drop_mm > 0.0) {
    const double decay_deg = c.lumen_height_decay_deg;
    const double angle_deg = decay_deg * std::log(drop_mm / (-membrane_slope_mm_deg * decay_deg));
    if (angle_deg > 0.0 && angle_deg < end_deg &&
        !(membrane_width_mm(angle_deg) < lumen_width_mm(angle_deg)))
      fail_keys(src, {&membrane_base, &membrane_apex, &ratio, &base, &apex, &decay},
                fmt::format("the membrane ({:.6g} mm, between {} and {}) is not narrower than the "
                            "lumen ({:.6g} mm) at {:.1f} deg",
                            membrane_width_mm(angle_deg), leaf(membrane_base), leaf(membrane_apex),
                            lumen_width_mm(angle_deg), angle_deg));
  }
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
    check_parametric_cochlea(f, c, src);
    return c;
  }

  for (const std::string_view stem : {"wall_mesh", "entry_point", "entry_tangent"}) {
    const Field& field = f.at(stem);
    if (!f.has(stem))
      fail(src, field.at, field.key, "missing required key (with source = \"mesh\")");
  }
  c.wall_mesh = resolved_path(f, "wall_mesh", src);
  if (f.has("membrane_mesh")) c.membrane_mesh = resolved_path(f, "membrane_mesh", src);
  c.mesh_scale = f.number("mesh_scale");
  c.mesh_rotation_axis = unit_direction(f, "mesh_rotation_axis", src);
  c.mesh_rotation_deg = f.number("mesh_rotation");
  c.mesh_translation_mm = f.vector("mesh_translation");
  c.flip_winding = f.boolean("flip_winding");
  c.entry_point_mm = f.vector("entry_point");
  c.entry_tangent = unit_direction(f, "entry_tangent", src);
  c.modiolar_axis = unit_direction(f, "modiolar_axis", src);
  c.modiolus_point_mm = f.vector("modiolus_point");
  // The implant enters across the spiral, not along the modiolus; as for the base's normal, below
  // ~1e-6 rad the angle between them is mostly rounding noise.
  if (!(c.entry_tangent.cross(c.modiolar_axis).stableNorm() > 1e-6)) {
    const Field& tangent = f.at("entry_tangent");
    const Field& axis = f.at("modiolar_axis");
    fail_keys(src, {&tangent, &axis},
              fmt::format("{} must not be parallel to {} [{}, {}, {}]", leaf(tangent), leaf(axis),
                          c.modiolar_axis[0], c.modiolar_axis[1], c.modiolar_axis[2]));
  }
  return c;
}

/// Fills the contact settings from [contact].
ContactSpec read_contact(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, contact_specs(), "contact", src);
  ContactSpec c;
  copy_members(f, contact_keys(), c);
  if (std::find(contact_modes.begin(), contact_modes.end(), c.mode) == contact_modes.end()) {
    const Field& mode = f.at("mode");
    fail(src, mode.at, mode.key,
         fmt::format("must be \"{}\" or \"{}\", got \"{}\"", contact_modes[0], contact_modes[1],
                     c.mode));
  }
  return c;
}

/// Fills the membrane's settings from [membrane].
MembraneSpec read_membrane(const toml::table& table, const Source& src) {
  const Fields f = read_fields(table, membrane_specs(), "membrane", src);
  MembraneSpec m;
  copy_members(f, membrane_keys(), m);
  return m;
}

/// Fills the insertion from [insertion]; the depth must leave the tool outside the entry.
InsertionSpec read_insertion(const toml::table& table, const Source& src, double implant_length_mm) {
  const Fields f = read_fields(table, insertion_specs(), "insertion", src);
  InsertionSpec in;
  copy_members(f, insertion_keys(), in);
  if (in.guide != "tube" && in.guide != "none") {
    const Field& guide = f.at("guide");
    fail(src, guide.at, guide.key, fmt::format("must be \"tube\" or \"none\", got \"{}\"", in.guide));
  }
  // The tool feeds the implant from behind the guide's end: its clamp may not pass that end.
  if (in.guide == "tube" && in.target_depth_mm > implant_length_mm + in.start_gap_mm - in.free_length_mm + 1e-9) {
    const Field& depth = f.at("target_depth");
    fail(src, depth.at, depth.key,
         fmt::format("{} mm would push the tool out of its guide: the implant is {} mm long, starts {} mm before "
                     "the entry, and the guide ends {} mm before it (free_length_mm), so at most {} mm",
                     in.target_depth_mm, implant_length_mm, in.start_gap_mm, in.free_length_mm,
                     implant_length_mm + in.start_gap_mm - in.free_length_mm));
  }
  // The tool holds the implant's base: it may push the tip in by at most the implant's length.
  if (in.target_depth_mm > implant_length_mm + in.start_gap_mm) {
    const Field& depth = f.at("target_depth");
    fail(src, depth.at, depth.key,
         fmt::format("{} mm would push the tool into the cochlea: the implant is {} mm long and starts {} mm "
                     "before the entry",
                     in.target_depth_mm, implant_length_mm, in.start_gap_mm));
  }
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
  scene.load = read_load(table_or_empty(f.table("load")), src);
  scene.solver = read_solver(table_or_empty(f.table("solver")), src);
  if (const toml::table* cochlea = f.table("cochlea")) {
    scene.has_cochlea = true;
    scene.cochlea = read_cochlea(*cochlea, src);
  }
  if (const toml::table* contact = f.table("contact")) {
    scene.has_contact = true;
    scene.contact = read_contact(*contact, src);
    // Contact is with the cochlea's walls: without them it would silently do nothing. Reported
    // at the table itself (its '['), as a missing key of it would be.
    if (!scene.has_cochlea)
      fail(src, contact->source().begin, f.at("contact").key,
           "[contact] needs walls: add a [cochlea] table");
    const double bytes = contact_memory_bytes(scene.implant.elements);
    if (bytes > kContactMemoryBudgetBytes) {
      int most = scene.implant.elements;
      while (most > 1 && contact_memory_bytes(most) > kContactMemoryBudgetBytes) most = most * 9 / 10;
      while (contact_memory_bytes(most + 1) <= kContactMemoryBudgetBytes) ++most;
      const toml::node* elements = root.at_path("implant.elements").node();
      fail(src, elements ? elements->source().begin : contact->source().begin, "implant.elements",
           fmt::format("{} elements with [contact] need {:.3g} GB for the contact solve's dense arrays (27 (n+1)^2 "
                       "doubles), more than its budget of {:.3g} GB: at most {} elements",
                       scene.implant.elements, 1e-9 * bytes, 1e-9 * kContactMemoryBudgetBytes, most));
    }
  }
  if (const toml::table* membrane = f.table("membrane")) {
    scene.membrane = read_membrane(*membrane, src);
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
