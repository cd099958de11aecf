/// @file test_scene_toml.cpp
/// @brief The scene parser: the built-in scene, unit conversion, every refusal, the round trip.

#include "engine/scene/scene.hpp"
#include "engine/scene/toml_guard.hpp"

#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <stdexcept>
#include <string>

using namespace cisim;

namespace {

/// A small valid scene; tests swap one line or append tables (line numbers in comments).
const std::string minimal_scene =
    "[implant]\n"                  // 1
    "elements = 4\n"               // 2
    "[[implant.sections]]\n"       // 3
    "length_mm = 10\n"             // 4
    "diameter_start_mm = 0.5\n"    // 5
    "youngs_modulus_MPa = 100\n"   // 6
    "poisson_ratio = 0.3\n";       // 7

/// `text` with one exact line replaced (an empty replacement drops the line's text).
std::string replaced(std::string text, const std::string& line, const std::string& with) {
  const auto at = text.find(line + "\n");
  REQUIRE(at != std::string::npos);
  text.replace(at, line.size(), with);
  return text;
}

/// minimal_scene with one exact line replaced.
std::string replaced(const std::string& line, const std::string& with) {
  return replaced(minimal_scene, line, with);
}

/// The SceneError that parsing `text` throws; fails the test if it parses.
SceneError error_of(const std::string& text) {
  try {
    parse_scene_text(text, "test.toml");
  } catch (const SceneError& e) {
    return e;
  }
  FAIL("parsed without error:\n" << text);
  throw std::logic_error("unreachable: FAIL throws");
}

/// Checks an error's key and line, and that the message names the key.
void check_error(const SceneError& e, const std::string& key, int line) {
  INFO(e.what());
  CHECK(e.file() == "test.toml");
  CHECK(e.key() == key);
  CHECK(e.line() == line);
  CHECK(std::string(e.what()).find(key) != std::string::npos);
}

/// `preset = "name"`.
std::string fmt_preset(std::string_view name) { return "preset = \"" + std::string(name) + "\""; }

/// Whether two doubles have the same bits (so -0.0 differs from 0.0).
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_bits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

/// Checks that two scenes agree bit for bit in every field.
void check_identical(const BeamScene& a, const BeamScene& b) {
  CHECK(a.title == b.title);
  CHECK(a.source_name == b.source_name);
  CHECK(a.implant.elements == b.implant.elements);
  REQUIRE(a.implant.sections.size() == b.implant.sections.size());
  for (std::size_t i = 0; i < a.implant.sections.size(); ++i) {
    const SectionSpec& x = a.implant.sections[i];
    const SectionSpec& y = b.implant.sections[i];
    CHECK(same_bits(x.length_mm, y.length_mm));
    CHECK(same_bits(x.diameter_start_mm, y.diameter_start_mm));
    CHECK(same_bits(x.diameter_end_mm, y.diameter_end_mm));
    CHECK(same_bits(x.youngs_modulus_MPa, y.youngs_modulus_MPa));
    CHECK(same_bits(x.poisson_ratio, y.poisson_ratio));
    CHECK(same_bits(x.density_kg_m3, y.density_kg_m3));
    CHECK(same_bits(x.rest_curvature_1_mm, y.rest_curvature_1_mm));
  }
  CHECK(same_bits(a.base.position_mm, b.base.position_mm));
  CHECK(same_bits(a.base.axis, b.base.axis));
  CHECK(same_bits(a.base.normal, b.base.normal));
  CHECK(same_bits(a.load.tip_force_N, b.load.tip_force_N));
  CHECK(same_bits(a.load.tip_moment_N_mm, b.load.tip_moment_N_mm));
  CHECK(same_bits(a.load.base_displacement_mm, b.load.base_displacement_mm));
  CHECK(a.load.steps == b.load.steps);
  CHECK(same_bits(a.solver.residual_tolerance, b.solver.residual_tolerance));
  CHECK(same_bits(a.solver.increment_tolerance, b.solver.increment_tolerance));
  CHECK(a.solver.max_iterations == b.solver.max_iterations);
  CHECK(a.solver.max_step_cuts == b.solver.max_step_cuts);
  CHECK(a.solver.newton_budget_per_step == b.solver.newton_budget_per_step);
  CHECK(a.solver.newton_budget_min == b.solver.newton_budget_min);
  CHECK(a.has_cochlea == b.has_cochlea);
  const CochleaSpec& x = a.cochlea;
  const CochleaSpec& y = b.cochlea;
  CHECK(x.source == y.source);
  CHECK(same_bits(x.basal_diameter_mm, y.basal_diameter_mm));
  CHECK(same_bits(x.duct_length_mm, y.duct_length_mm));
  CHECK(same_bits(x.turns, y.turns));
  CHECK(same_bits(x.height_mm, y.height_mm));
  CHECK(same_bits(x.flat_turns, y.flat_turns));
  CHECK(same_bits(x.lumen_height_base_mm, y.lumen_height_base_mm));
  CHECK(same_bits(x.lumen_height_apex_mm, y.lumen_height_apex_mm));
  CHECK(same_bits(x.lumen_height_decay_deg, y.lumen_height_decay_deg));
  CHECK(same_bits(x.width_to_height, y.width_to_height));
  CHECK(same_bits(x.ovoid, y.ovoid));
  CHECK(same_bits(x.membrane_width_base_mm, y.membrane_width_base_mm));
  CHECK(same_bits(x.membrane_width_apex_mm, y.membrane_width_apex_mm));
  CHECK(same_bits(x.hook_length_mm, y.hook_length_mm));
  CHECK(same_bits(x.scale, y.scale));
  CHECK(x.segments_per_turn == y.segments_per_turn);
  CHECK(x.segments_around == y.segments_around);
  CHECK(x.membrane_segments_across == y.membrane_segments_across);
  CHECK(x.wall_mesh == y.wall_mesh);
  CHECK(x.membrane_mesh == y.membrane_mesh);
  CHECK(same_bits(x.mesh_scale, y.mesh_scale));
  CHECK(same_bits(x.mesh_rotation_axis, y.mesh_rotation_axis));
  CHECK(same_bits(x.mesh_rotation_deg, y.mesh_rotation_deg));
  CHECK(same_bits(x.mesh_translation_mm, y.mesh_translation_mm));
  CHECK(x.flip_winding == y.flip_winding);
  CHECK(same_bits(x.entry_point_mm, y.entry_point_mm));
  CHECK(same_bits(x.entry_tangent, y.entry_tangent));
  CHECK(same_bits(x.modiolar_axis, y.modiolar_axis));
  CHECK(a.has_contact == b.has_contact);
  CHECK(same_bits(a.contact.friction, b.contact.friction));
  CHECK(same_bits(a.contact.margin_mm, b.contact.margin_mm));
  CHECK(same_bits(a.contact.point_spacing, b.contact.point_spacing));
  CHECK(same_bits(a.contact.tolerance, b.contact.tolerance));
  CHECK(a.contact.max_iterations == b.contact.max_iterations);
  CHECK(a.contact.mode == b.contact.mode);
  const MembraneSpec& ma = a.membrane;
  const MembraneSpec& mb = b.membrane;
  CHECK(ma.enabled == mb.enabled);
  CHECK(same_bits(ma.thickness_mm, mb.thickness_mm));
  CHECK(same_bits(ma.youngs_modulus_MPa, mb.youngs_modulus_MPa));
  CHECK(same_bits(ma.poisson_ratio, mb.poisson_ratio));
  CHECK(same_bits(ma.drilling_factor, mb.drilling_factor));
  CHECK(same_bits(ma.rupture_force_N, mb.rupture_force_N));
  CHECK(same_bits(ma.rupture_stress_MPa, mb.rupture_stress_MPa));
  CHECK(same_bits(ma.rupture_deflection_mm, mb.rupture_deflection_mm));
}

/// Checks that a cochlea has every default of CochleaSpec (the same bits).
void check_default_cochlea(const CochleaSpec& c) {
  BeamScene expected;
  BeamScene got;
  got.cochlea = c;
  check_identical(got, expected);
}

/// Checks that a contact has every default of ContactSpec (the same bits).
void check_default_contact(const ContactSpec& c) {
  BeamScene expected;
  BeamScene got;
  got.contact = c;
  check_identical(got, expected);
}

/// A scene using every alternative unit, odd directions and awkward decimals.
const std::string alternative_units_scene = R"toml(
title = "alt \"units\"\ttest"
[implant]
elements = 7
[[implant.sections]]
length_um = 25000
diameter_start_m = 0.0008
diameter_end_um = 500.5
youngs_modulus_GPa = 0.25
poisson_ratio = 0.1
density_g_cm3 = 1.1
rest_curvature_1_m = [0.1, -0.0, 3]
[[implant.sections]]
length_m = 0.003
diameter_start_mm = 0.3
youngs_modulus_kPa = 250000
poisson_ratio = -0.2
[[implant.sections]]
length_mm = 0.1
diameter_start_mm = 0.2
youngs_modulus_Pa = 2.5e8
poisson_ratio = 0.3
[base]
position_m = [0.001, -0.002, 0.0003]
axis = [1, 2, 3]
normal = [0.3, -1, 0.7]
[load]
tip_force_mN = [0.1, 0.2, -0.3]
tip_moment_mN_mm = [0.01, 0, 0]
base_displacement_um = [100, -0.0, 33.3]
steps = 3
[solver]
residual_tolerance = 3e-9
max_iterations = 5
max_step_cuts = 0
newton_budget_per_step = 7
newton_budget_min = 300
)toml";

/// A parametric [cochlea] with every key, some in other units; appended to minimal_scene, so
/// [cochlea] is on line 8.
const std::string parametric_cochlea =
    "[cochlea]\n"                              // 8
    "source = \"parametric\"\n"                // 9
    "basal_diameter_mm = 9.5\n"                // 10
    "turns = 2.75\n"                           // 11
    "height_um = 3300\n"                       // 12
    "flat_turns = 0.75\n"                      // 13
    "lumen_height_base_mm = 1.3\n"             // 14
    "lumen_height_apex_mm = 0.55\n"            // 15
    "lumen_height_decay_rad = 3.5\n"           // 16
    "width_to_height = 1.5\n"                  // 17
    "ovoid = 0.25\n"                           // 18
    "membrane_width_base_um = 120\n"           // 19
    "membrane_width_apex_mm = 0.45\n"          // 20
    "hook_length_mm = 1.5\n"                   // 21
    "scale = 1.1\n"                            // 22
    "segments_per_turn = 64\n"                 // 23
    "segments_around = 16\n"                   // 24
    "membrane_segments_across = 3\n"           // 25
    "duct_length_mm = 36\n";                   // 26

/// A mesh [cochlea] with its required keys; appended to minimal_scene ([cochlea] on line 8).
const std::string mesh_cochlea =
    "[cochlea]\n"                              // 8
    "source = \"mesh\"\n"                      // 9
    "wall_mesh = \"/data/wall.stl\"\n"          // 10
    "entry_point_mm = [1, 2, 3]\n"             // 11
    "entry_tangent = [0, 2, 0]\n";             // 12

/// The walls a [contact] needs, and a [contact] with every key, one in another unit; appended
/// to minimal_scene, so [cochlea] is on line 8 and [contact] on line 9.
const std::string walls_and_contact =
    "[cochlea]\n"                              // 8
    "[contact]\n"                              // 9
    "friction = 0.3\n"                         // 10
    "margin_um = 33.3\n"                       // 11
    "point_spacing = 0.7\n"                    // 12
    "tolerance = 3e-10\n"                      // 13
    "max_iterations = 250\n"                   // 14
    "mode = \"single_linearisation\"\n";        // 15

}  // namespace

TEST_CASE("the built-in scene parses with the documented values", "[scene]") {
  const BeamScene s = parse_scene_text(default_scene_toml(), "<built-in>");
  CHECK(s.title == "Built-in example: a tapered electrode array bent by a lateral tip load");
  CHECK(s.source_name == "<built-in>");
  CHECK(s.implant.elements == 40);
  REQUIRE(s.implant.sections.size() == 1);
  const SectionSpec& sec = s.implant.sections[0];
  CHECK(sec.length_mm == 25.0);
  CHECK(sec.diameter_start_mm == 0.8);
  CHECK(sec.diameter_end_mm == 0.5);
  CHECK(sec.youngs_modulus_MPa == 250.0);
  CHECK(sec.poisson_ratio == 0.45);
  CHECK(sec.density_kg_m3 == 1100.0);
  CHECK(sec.rest_curvature_1_mm == Eigen::Vector3d::Zero());
  CHECK(implant_length_mm(s.implant) == 25.0);
  CHECK(s.base.position_mm == Eigen::Vector3d::Zero());
  CHECK(s.base.axis == Eigen::Vector3d::UnitX());
  CHECK(s.base.normal == Eigen::Vector3d::UnitY());
  CHECK(s.load.tip_force_N == Eigen::Vector3d(0.0, 0.002, 0.0));
  CHECK(s.load.tip_moment_N_mm == Eigen::Vector3d::Zero());
  CHECK(s.load.steps == 10);
  CHECK(s.solver.residual_tolerance == 1e-8);
  CHECK(s.solver.increment_tolerance == 1e-12);
  CHECK(s.solver.max_iterations == 30);
  CHECK(s.solver.max_step_cuts == 12);
  CHECK(s.load.base_displacement_mm == Eigen::Vector3d::Zero());
  CHECK_FALSE(s.has_contact);
}

TEST_CASE("optional keys and tables take their defaults", "[scene]") {
  const BeamScene s = parse_scene_text(minimal_scene, "test.toml");
  CHECK(s.title.empty());
  const SectionSpec& sec = s.implant.sections.at(0);
  CHECK(sec.length_mm == 10.0);  // an integer is fine where a float is expected
  CHECK(sec.diameter_end_mm == sec.diameter_start_mm);
  CHECK(sec.density_kg_m3 == 1100.0);
  CHECK(sec.rest_curvature_1_mm == Eigen::Vector3d::Zero());
  CHECK(s.base.axis == Eigen::Vector3d::UnitX());
  CHECK(s.base.normal == Eigen::Vector3d::UnitY());
  CHECK(s.load.steps == 1);
  CHECK(s.load.tip_force_N == Eigen::Vector3d::Zero());
  CHECK(s.load.base_displacement_mm == Eigen::Vector3d::Zero());
  CHECK(s.solver.residual_tolerance == 1e-8);
  CHECK(s.solver.increment_tolerance == 1e-12);
  CHECK(s.solver.max_iterations == 30);
  CHECK(s.solver.max_step_cuts == 12);
}

TEST_CASE("An insertion without a residual tolerance takes 1e-6, the static scene keeps 1e-8", "[scene]") {
  // 1e-8 is below an insertion's rounding floor (about 6e-7 of the soft array's bending force):
  // every insertion failed in its first increment with it.
  const std::string insertion = std::regex_replace(default_insertion_toml(), std::regex("\nresidual_tolerance = [^\n]*"), "");
  REQUIRE(insertion.find("residual_tolerance") == std::string::npos);
  CHECK(parse_scene_text(insertion, "insertion.toml").solver.residual_tolerance == kInsertionResidualTolerance);
  CHECK(kInsertionResidualTolerance == 1e-6);
  // Asked for, a tolerance is kept as it is.
  const std::string asked =
      std::regex_replace(default_insertion_toml(), std::regex("\nresidual_tolerance = [^\n]*"), "\nresidual_tolerance = 1e-7");
  CHECK(parse_scene_text(asked, "asked.toml").solver.residual_tolerance == 1e-7);
  CHECK(parse_scene_text(minimal_scene, "static.toml").solver.residual_tolerance == 1e-8);
}

/// The built-in insertion without its elements, push increment and Newton tolerance, a preset
/// line on top.
std::string insertion_with_preset(const std::string& preset_line) {
  std::string text = default_insertion_toml();
  for (const char* key : {"elements", "step_mm", "residual_tolerance"})
    text = std::regex_replace(text, std::regex(std::string("\n") + key + " = [^\n]*"), "");
  return preset_line + "\n" + text;
}

TEST_CASE("A scene's preset sets the resolution keys it leaves out, and a key written beside it wins", "[scene]") {
  for (const ResolutionPreset& preset : resolution_presets()) {
    INFO(preset.name);
    const BeamScene s = parse_scene_text(insertion_with_preset(fmt_preset(preset.name)), "preset.toml");
    CHECK(s.implant.elements == preset.elements);
    CHECK(s.insertion.step_mm == preset.step_mm);
    CHECK(s.solver.residual_tolerance == preset.residual_tolerance);
    CHECK(s.cochlea.segments_around == preset.segments_around);
    CHECK(s.cochlea.segments_per_turn == preset.segments_per_turn);
  }
  // A patient's mesh keeps its own: the preset sets no wall keys (they would be refused there).
  const std::string mesh_keys = "\nsource = \"mesh\"\nwall_mesh = \"/data/wall.stl\"\nentry_point_mm = [1, 2, 3]\nentry_tangent = [0, 1, 0]\nmembrane_mesh = \"/data/membrane.stl\"";
  const std::string on_mesh = std::regex_replace(insertion_with_preset("preset = \"accurate\""),
                                                 std::regex("\nsource = \"parametric\"[^\n]*"), mesh_keys);
  REQUIRE(on_mesh.find("\"mesh\"") != std::string::npos);
  const BeamScene mesh = parse_scene_text(on_mesh, "on_mesh.toml");
  CHECK(mesh.cochlea.source == "mesh");
  CHECK(mesh.implant.elements == find_resolution_preset("accurate")->elements);
  // The two presets differ in the elements: the knob that sets the peaks' error (results/pareto.md).
  REQUIRE(find_resolution_preset("fast") != nullptr);
  REQUIRE(find_resolution_preset("accurate") != nullptr);
  CHECK(find_resolution_preset("accurate")->elements > find_resolution_preset("fast")->elements);
  // Written keys win, in any unit.
  std::string written = insertion_with_preset("preset = \"accurate\"");
  written = replaced(written, "[implant]", "[implant]\nelements = 30");
  written = replaced(written, "[insertion]", "[insertion]\nstep_um = 500");
  written = replaced(written, "[solver]", "[solver]\nresidual_tolerance = 1e-5");
  const BeamScene s = parse_scene_text(written, "written.toml");
  CHECK(s.implant.elements == 30);
  CHECK(s.insertion.step_mm == 0.5);
  CHECK(s.solver.residual_tolerance == 1e-5);
  // Without a [solver] table the preset's tolerance is still set.
  const std::string no_solver = std::regex_replace(insertion_with_preset("preset = \"accurate\""),
                                                   std::regex("\n\\[solver\\][^\\[]*"), "\n");
  REQUIRE(no_solver.find("[solver]") == std::string::npos);
  CHECK(parse_scene_text(no_solver, "no_solver.toml").solver.residual_tolerance ==
        find_resolution_preset("accurate")->residual_tolerance);
}

TEST_CASE("An unknown preset, a preset that is not a string and a preset without [insertion] are refused", "[scene]") {
  const SceneError unknown = error_of(insertion_with_preset("preset = \"quick\""));
  check_error(unknown, "preset", 1);
  CHECK(std::string(unknown.what()).find("\"fast\", \"accurate\"") != std::string::npos);
  check_error(error_of(insertion_with_preset("preset = 2")), "preset", 1);
  check_error(error_of("preset = \"fast\"\n" + minimal_scene), "preset", 1);
  CHECK(std::string(error_of("preset = \"fast\"\n" + minimal_scene).what()).find("[insertion]") != std::string::npos);
}

TEST_CASE("alternative units convert to the engine's", "[scene]") {
  const BeamScene s = parse_scene_text(alternative_units_scene, "alt.toml");
  REQUIRE(s.implant.sections.size() == 3);
  const SectionSpec& a = s.implant.sections[0];
  CHECK(a.length_mm == 25.0);
  CHECK(a.diameter_start_mm == Approx(0.8));
  CHECK(a.diameter_end_mm == Approx(0.5005));
  CHECK(a.youngs_modulus_MPa == Approx(250.0));
  CHECK(a.density_kg_m3 == Approx(1100.0));
  CHECK(a.rest_curvature_1_mm[0] == Approx(1e-4));
  CHECK(a.rest_curvature_1_mm[2] == Approx(3e-3));
  const SectionSpec& b = s.implant.sections[1];
  CHECK(b.length_mm == Approx(3.0));
  CHECK(b.youngs_modulus_MPa == Approx(250.0));
  CHECK(s.implant.sections[2].youngs_modulus_MPa == Approx(250.0));
  CHECK(implant_length_mm(s.implant) == Approx(28.1));
  CHECK(s.base.position_mm.isApprox(Eigen::Vector3d(1.0, -2.0, 0.3)));
  CHECK(s.load.tip_force_N.isApprox(Eigen::Vector3d(1e-4, 2e-4, -3e-4)));
  CHECK(s.load.tip_moment_N_mm[0] == Approx(1e-5));
  CHECK(s.load.base_displacement_mm.isApprox(Eigen::Vector3d(0.1, 0.0, 0.0333)));
  CHECK(std::signbit(s.load.base_displacement_mm[1]));

  const BeamScene push = parse_scene_text(minimal_scene + "[load]\nbase_displacement_mm = [2, 0, -1]\n",
                                          "test.toml");
  CHECK(push.load.base_displacement_mm == Eigen::Vector3d(2.0, 0.0, -1.0));
  const BeamScene metres = parse_scene_text(minimal_scene + "[load]\nbase_displacement_m = [0.002, 0, 0]\n",
                                            "test.toml");
  CHECK(metres.load.base_displacement_mm[0] == Approx(2.0));

  const BeamScene m = parse_scene_text(replaced("youngs_modulus_MPa = 100", "youngs_modulus_MPa = 1") +
                                           "[load]\ntip_moment_N_m = [0, 0, 0.002]\n",
                                       "test.toml");
  CHECK(m.load.tip_moment_N_mm[2] == Approx(2.0));
}

TEST_CASE("base axis and normal are normalised and made orthogonal", "[scene]") {
  const BeamScene s = parse_scene_text(
      minimal_scene + "[base]\naxis = [0, 0, 2]\nnormal = [1, 0, 5]\n", "test.toml");
  CHECK(s.base.axis == Eigen::Vector3d::UnitZ());
  CHECK(s.base.normal.isApprox(Eigen::Vector3d::UnitX()));
  CHECK(std::abs(s.base.normal.dot(s.base.axis)) < 1e-15);

  const BeamScene t = parse_scene_text(alternative_units_scene, "alt.toml");
  CHECK(t.base.axis.isApprox(Eigen::Vector3d(1, 2, 3).normalized()));
  CHECK(t.base.axis.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(t.base.normal.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(std::abs(t.base.normal.dot(t.base.axis)) < 1e-15);
  // The normal keeps its side: it still points along the given normal's orthogonal part.
  CHECK(t.base.normal.dot(Eigen::Vector3d(0.3, -1, 0.7)) > 0.0);
}

TEST_CASE("printing and reparsing gives the same scene bit for bit", "[scene]") {
  SECTION("the built-in scene") {
    const BeamScene s = parse_scene_text(default_scene_toml(), "<built-in>");
    const std::string text = to_toml(s);
    CHECK(text.rfind("# cisim resolved scene (source: <built-in>)\n", 0) == 0);
    CHECK(text.find("length_mm = 25.0\n") != std::string::npos);
    check_identical(parse_scene_text(text, "<built-in>"), s);
  }
  SECTION("the built-in insertion") {
    const BeamScene s = parse_scene_text(default_insertion_toml(), "<built-in insertion>");
    REQUIRE(s.has_insertion);
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("[base]") == std::string::npos);  // the insertion places the tool
    const BeamScene again = parse_scene_text(text, "<built-in insertion>");
    check_identical(again, s);
    CHECK(again.insertion.angle_deg == s.insertion.angle_deg);
    CHECK(again.insertion.force_limit_N == s.insertion.force_limit_N);
    CHECK(again.insertion.stall_window_mm == s.insertion.stall_window_mm);
    CHECK(to_toml(again) == text);
  }
  SECTION("a scene in alternative units, with a -0.0 and escaped title") {
    const BeamScene s = parse_scene_text(alternative_units_scene, "alt.toml");
    CHECK(std::signbit(s.implant.sections[0].rest_curvature_1_mm[1]));
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("_um") == std::string::npos);  // canonical units only
    CHECK(text.find("\nbase_displacement_mm = [") != std::string::npos);
    const BeamScene again = parse_scene_text(text, "alt.toml");
    check_identical(again, s);
    check_identical(parse_scene_text(to_toml(again), "alt.toml"), s);
  }
}

TEST_CASE("parse_scene_file reads a file and names it in errors", "[scene]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "cisim_test_scene_toml";
  fs::create_directories(dir);
  const std::string good = (dir / "good.toml").string();
  const std::string bad = (dir / "bad.toml").string();
  std::ofstream(good) << default_scene_toml();
  std::ofstream(bad) << replaced("length_mm = 10", "length_mm = -3");

  const BeamScene s = parse_scene_file(good);
  CHECK(s.source_name == good);
  CHECK(s.implant.elements == 40);

  try {
    parse_scene_file(bad);
    FAIL("no error");
  } catch (const SceneError& e) {
    CHECK(e.file() == bad);
    CHECK(std::string(e.what()) ==
          bad + ":4:1: implant.sections[0].length_mm: must be >= 0.001 mm and <= 10000 mm, got -3");
  }
  fs::remove_all(dir);

  SECTION("a missing file") {
    try {
      parse_scene_file(good);
      FAIL("no error");
    } catch (const SceneError& e) {
      CHECK(e.line() == 0);
      CHECK(e.file() == good);
      CHECK(std::string(e.what()).find("not found") != std::string::npos);
    }
  }
  SECTION("a directory") {
    try {
      parse_scene_file(fs::temp_directory_path().string());
      FAIL("no error");
    } catch (const SceneError& e) {
      CHECK(e.line() == 0);
    }
  }
}

TEST_CASE("a TOML syntax error reports toml++'s position", "[scene]") {
  const SceneError e = error_of(replaced("poisson_ratio = 0.3", "poisson_ratio = = 0.3"));
  INFO(e.what());
  CHECK(e.line() == 7);
  CHECK(e.column() > 1);
  CHECK(e.key().empty());
  CHECK(std::string(e.what()).rfind("test.toml:7:", 0) == 0);
  CHECK(std::string(e.what()).find("syntax") != std::string::npos);
}

TEST_CASE("a missing required key points at its table", "[scene]") {
  check_error(error_of(replaced("youngs_modulus_MPa = 100", "")),
              "implant.sections[0].youngs_modulus_MPa", 3);
  check_error(error_of(replaced("elements = 4", "")), "implant.elements", 1);
  check_error(error_of("title = \"no implant\"\n"), "implant", 1);
  check_error(error_of("[implant]\nelements = 3\n"), "implant.sections", 1);
  const SceneError e = error_of(replaced("length_mm = 10", ""));
  CHECK(std::string(e.what()) ==
        "test.toml:3:1: implant.sections[0].length_mm: missing required key");
}

TEST_CASE("an unknown key is refused, with a suggestion when close", "[scene]") {
  const SceneError typo = error_of(replaced("length_mm = 10", "lenght_mm = 10"));
  check_error(typo, "implant.sections[0].lenght_mm", 4);
  CHECK(std::string(typo.what()).find("did you mean 'length_mm'?") != std::string::npos);

  const SceneError table = error_of(minimal_scene + "[solvr]\nmax_iterations = 3\n");
  check_error(table, "solvr", 8);
  CHECK(std::string(table.what()).find("did you mean 'solver'?") != std::string::npos);

  const SceneError far = error_of(minimal_scene + "[base]\ncolour = 3\n");
  check_error(far, "base.colour", 9);
  CHECK(std::string(far.what()).find("did you mean") == std::string::npos);
}

TEST_CASE("a known quantity in an unknown unit is refused", "[scene]") {
  const SceneError cm = error_of(replaced("length_mm = 10", "length_cm = 1"));
  check_error(cm, "implant.sections[0].length_cm", 4);
  CHECK(std::string(cm.what()).find("wrong unit 'cm': give it as length_mm, length_um or length_m") !=
        std::string::npos);

  const SceneError psi = error_of(replaced("youngs_modulus_MPa = 100", "youngs_modulus_psi = 1"));
  check_error(psi, "implant.sections[0].youngs_modulus_psi", 6);
  CHECK(std::string(psi.what()).find("youngs_modulus_MPa, youngs_modulus_kPa, youngs_modulus_GPa "
                                     "or youngs_modulus_Pa") != std::string::npos);

  const SceneError bare = error_of(replaced("length_mm = 10", "length = 10"));
  check_error(bare, "implant.sections[0].length", 4);
  CHECK(std::string(bare.what()).find("wrong unit") != std::string::npos);

  check_error(error_of(minimal_scene + "[load]\ntip_force_kN = [0, 0, 1]\n"), "load.tip_force_kN", 9);
  const SceneError push = error_of(minimal_scene + "[load]\nbase_displacement_cm = [0, 0, 1]\n");
  check_error(push, "load.base_displacement_cm", 9);
  CHECK(std::string(push.what()).find("give it as base_displacement_mm, base_displacement_um or "
                                      "base_displacement_m") != std::string::npos);
}

TEST_CASE("the same quantity in two units is refused", "[scene]") {
  const SceneError e = error_of(replaced("length_mm = 10", "length_mm = 10\nlength_um = 10000"));
  check_error(e, "implant.sections[0].length_um", 5);
  CHECK(std::string(e.what()).find("length_mm") != std::string::npos);
}

TEST_CASE("values of the wrong type are refused", "[scene]") {
  check_error(error_of(replaced("length_mm = 10", "length_mm = \"10\"")),
              "implant.sections[0].length_mm", 4);
  const SceneError fl = error_of(replaced("elements = 4", "elements = 4.0"));
  check_error(fl, "implant.elements", 2);
  CHECK(std::string(fl.what()).find("must be an integer") != std::string::npos);
  const SceneError len = error_of(minimal_scene + "[load]\ntip_force_N = [0, 1]\n");
  check_error(len, "load.tip_force_N", 9);
  CHECK(std::string(len.what()).find("3 numbers, got 2 elements") != std::string::npos);
  check_error(error_of(minimal_scene + "[base]\naxis = [1, \"0\", 0]\n"), "base.axis", 9);
  check_error(error_of(minimal_scene + "[base]\naxis = 1.0\n"), "base.axis", 9);
  check_error(error_of("title = 3\n" + minimal_scene), "title", 1);
  check_error(error_of("implant = 3\n"), "implant", 1);
  check_error(error_of("load = 3\n" + minimal_scene), "load", 1);
  check_error(error_of("[implant]\nelements = 1\n[implant.sections]\nlength_mm = 1\n"),
              "implant.sections", 3);
  check_error(error_of("[implant]\nelements = 1\nsections = []\n"), "implant.sections", 3);
  check_error(error_of(replaced("poisson_ratio = 0.3", "poisson_ratio = true")),
              "implant.sections[0].poisson_ratio", 7);
}

TEST_CASE("values out of range are refused", "[scene]") {
  const std::string length = "implant.sections[0].length_mm";
  check_error(error_of(replaced("length_mm = 10", "length_mm = 0")), length, 4);
  check_error(error_of(replaced("length_mm = 10", "length_mm = nan")), length, 4);
  check_error(error_of(replaced("length_mm = 10", "length_mm = inf")), length, 4);
  check_error(error_of(replaced("length_mm = 10", "length_mm = -inf")), length, 4);
  const SceneError um = error_of(replaced("length_mm = 10", "length_um = -5"));
  check_error(um, "implant.sections[0].length_um", 4);
  CHECK(std::string(um.what()).find("must be >= 1 um and <= 10000000 um, got -5") != std::string::npos);

  check_error(error_of(replaced("diameter_start_mm = 0.5", "diameter_start_mm = -0.5")),
              "implant.sections[0].diameter_start_mm", 5);
  check_error(error_of(replaced("diameter_start_mm = 0.5", "diameter_start_mm = 0.5\ndiameter_end_mm = 0")),
              "implant.sections[0].diameter_end_mm", 6);
  check_error(error_of(replaced("youngs_modulus_MPa = 100", "youngs_modulus_MPa = 0")),
              "implant.sections[0].youngs_modulus_MPa", 6);
  check_error(error_of(replaced("youngs_modulus_MPa = 100", "youngs_modulus_GPa = -1")),
              "implant.sections[0].youngs_modulus_GPa", 6);
  const std::string nu = "implant.sections[0].poisson_ratio";
  const SceneError half = error_of(replaced("poisson_ratio = 0.3", "poisson_ratio = 0.5"));
  check_error(half, nu, 7);
  CHECK(std::string(half.what()).find("must be > -1 and < 0.5, got 0.5") != std::string::npos);
  check_error(error_of(replaced("poisson_ratio = 0.3", "poisson_ratio = -1")), nu, 7);
  CHECK_NOTHROW(parse_scene_text(replaced("poisson_ratio = 0.3", "poisson_ratio = -0.99"), "t"));
  CHECK_NOTHROW(parse_scene_text(replaced("poisson_ratio = 0.3", "poisson_ratio = 0.499"), "t"));
  check_error(error_of(minimal_scene + "density_kg_m3 = -1\n"), "implant.sections[0].density_kg_m3", 8);
  check_error(error_of(minimal_scene + "rest_curvature_1_mm = [0, nan, 0]\n"),
              "implant.sections[0].rest_curvature_1_mm", 8);

  check_error(error_of(replaced("elements = 4", "elements = 0")), "implant.elements", 2);
  check_error(error_of(replaced("elements = 4", "elements = 100001")), "implant.elements", 2);
  check_error(error_of(minimal_scene + "[base]\nposition_mm = [0, inf, 0]\n"), "base.position_mm", 9);
  check_error(error_of(minimal_scene + "[load]\nbase_displacement_mm = [0, 0, nan]\n"),
              "load.base_displacement_mm", 9);
  check_error(error_of(minimal_scene + "[load]\nbase_displacement_um = [-inf, 0, 0]\n"),
              "load.base_displacement_um", 9);
  check_error(error_of(minimal_scene + "[load]\nbase_displacement_mm = [1, 0]\n"),
              "load.base_displacement_mm", 9);
  check_error(error_of(minimal_scene + "[load]\nsteps = 0\n"), "load.steps", 9);
  check_error(error_of(minimal_scene + "[load]\nsteps = 3000000000\n"), "load.steps", 9);
  check_error(error_of(minimal_scene + "[solver]\nresidual_tolerance = 0\n"), "solver.residual_tolerance", 9);
  check_error(error_of(minimal_scene + "[solver]\nresidual_tolerance = 1\n"), "solver.residual_tolerance", 9);
  check_error(error_of(minimal_scene + "[solver]\nmax_iterations = 0\n"), "solver.max_iterations", 9);
  check_error(error_of(minimal_scene + "[solver]\nmax_step_cuts = -1\n"), "solver.max_step_cuts", 9);
  CHECK_NOTHROW(parse_scene_text(minimal_scene + "[solver]\nmax_step_cuts = 0\n", "t"));
  check_error(error_of(minimal_scene + "[solver]\nnewton_budget_per_step = 0\n"), "solver.newton_budget_per_step", 9);
  check_error(error_of(minimal_scene + "[solver]\nnewton_budget_min = -5\n"), "solver.newton_budget_min", 9);
}

TEST_CASE("a degenerate base frame is refused", "[scene]") {
  const SceneError zero = error_of(minimal_scene + "[base]\naxis = [0, 0, 0]\n");
  check_error(zero, "base.axis", 9);
  CHECK(std::string(zero.what()).find("zero") != std::string::npos);

  const SceneError parallel = error_of(minimal_scene + "[base]\naxis = [0, 0, 1]\nnormal = [0, 0, -3]\n");
  check_error(parallel, "base.normal", 10);
  CHECK(std::string(parallel.what()).find("parallel") != std::string::npos);

  // The default normal (y) is parallel to a y axis: the error names the normal, at [base].
  check_error(error_of(minimal_scene + "[base]\naxis = [0, 2, 0]\n"), "base.normal", 8);
  check_error(error_of(minimal_scene + "[base]\nnormal = [0, 0, 0]\n"), "base.normal", 9);
}

TEST_CASE("a parametric cochlea parses into its values, in the engine's units", "[scene]") {
  const BeamScene s = parse_scene_text(minimal_scene + parametric_cochlea, "test.toml");
  REQUIRE(s.has_cochlea);
  const CochleaSpec& c = s.cochlea;
  CHECK(c.source == "parametric");
  CHECK(c.basal_diameter_mm == 9.5);
  CHECK(c.duct_length_mm == 36.0);
  CHECK(c.turns == 2.75);
  CHECK(c.height_mm == Approx(3.3));
  CHECK(c.flat_turns == 0.75);
  CHECK(c.lumen_height_base_mm == 1.3);
  CHECK(c.lumen_height_apex_mm == 0.55);
  CHECK(c.lumen_height_decay_deg == Approx(3.5 * 180.0 / std::numbers::pi));
  CHECK(c.width_to_height == 1.5);
  CHECK(c.ovoid == 0.25);
  CHECK(c.membrane_width_base_mm == Approx(0.12));
  CHECK(c.membrane_width_apex_mm == 0.45);
  CHECK(c.hook_length_mm == 1.5);
  CHECK(c.scale == 1.1);
  CHECK(c.segments_per_turn == 64);
  CHECK(c.segments_around == 16);
  CHECK(c.membrane_segments_across == 3);
  // The mesh keys keep their defaults.
  CHECK(c.wall_mesh.empty());
  CHECK(c.entry_tangent == Eigen::Vector3d::UnitX());

  const BeamScene deg = parse_scene_text(minimal_scene + "[cochlea]\nlumen_height_decay_deg = 180\n",
                                         "test.toml");
  CHECK(deg.cochlea.lumen_height_decay_deg == 180.0);
}

TEST_CASE("an absent [cochlea] or absent keys take CochleaSpec's defaults", "[scene]") {
  const BeamScene none = parse_scene_text(minimal_scene, "test.toml");
  CHECK_FALSE(none.has_cochlea);
  check_default_cochlea(none.cochlea);
  CHECK(to_toml(none).find("[cochlea]") == std::string::npos);
  CHECK_FALSE(parse_scene_text(default_scene_toml(), "<built-in>").has_cochlea);

  const BeamScene empty = parse_scene_text(minimal_scene + "[cochlea]\n", "test.toml");
  CHECK(empty.has_cochlea);
  check_default_cochlea(empty.cochlea);
  CHECK(empty.cochlea.source == "parametric");

  const BeamScene mesh = parse_scene_text(minimal_scene + mesh_cochlea, "test.toml");
  const CochleaSpec& c = mesh.cochlea;
  CHECK(c.source == "mesh");
  CHECK(c.wall_mesh == "/data/wall.stl");
  CHECK(c.membrane_mesh.empty());
  CHECK(c.mesh_scale == 1.0);
  CHECK(c.mesh_rotation_axis == Eigen::Vector3d::UnitZ());
  CHECK(c.mesh_rotation_deg == 0.0);
  CHECK(c.mesh_translation_mm == Eigen::Vector3d::Zero());
  CHECK_FALSE(c.flip_winding);
  CHECK(c.entry_point_mm == Eigen::Vector3d(1, 2, 3));
  CHECK(c.entry_tangent == Eigen::Vector3d::UnitY());  // normalised
  CHECK(c.modiolar_axis == Eigen::Vector3d::UnitZ());
  CHECK(c.basal_diameter_mm == CochleaSpec{}.basal_diameter_mm);
}

TEST_CASE("a mesh cochlea parses, with every key and units", "[scene]") {
  const BeamScene s = parse_scene_text(minimal_scene + mesh_cochlea +
                                           "membrane_mesh = \"/data/bm.ply\"\n"
                                           "mesh_scale = 1000\n"
                                           "mesh_rotation_axis = [0, 3, 4]\n"
                                           "mesh_rotation_rad = -1.5\n"
                                           "mesh_translation_um = [100, 0, -50]\n"
                                           "flip_winding = true\n"
                                           "modiolar_axis = [0, 0, -2]\n",
                                       "test.toml");
  const CochleaSpec& c = s.cochlea;
  CHECK(c.membrane_mesh == "/data/bm.ply");
  CHECK(c.mesh_scale == 1000.0);
  CHECK(c.mesh_rotation_axis.isApprox(Eigen::Vector3d(0, 0.6, 0.8)));
  CHECK(c.mesh_rotation_axis.norm() == Approx(1.0).epsilon(1e-15));
  CHECK(c.mesh_rotation_deg == Approx(-1.5 * 180.0 / std::numbers::pi));
  CHECK(c.mesh_translation_mm.isApprox(Eigen::Vector3d(0.1, 0, -0.05)));
  CHECK(c.flip_winding);
  CHECK(c.modiolar_axis == -Eigen::Vector3d::UnitZ());
}

TEST_CASE("mesh paths are resolved against the scene file's directory", "[scene]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "cisim_test_scene_toml_cochlea";
  fs::create_directories(dir / "scenes");
  const fs::path file = dir / "scenes" / "mesh.toml";
  const std::string cochlea = minimal_scene +
                              "[cochlea]\n"
                              "source = \"mesh\"\n"
                              "wall_mesh = \"meshes/wall.stl\"\n"
                              "membrane_mesh = \"../shared/./membrane.obj\"\n"
                              "entry_point_mm = [0, 0, 0]\n"
                              "entry_tangent = [1, 0, 0]\n";
  std::ofstream(file) << cochlea;
  const BeamScene s = parse_scene_file(file.string());
  fs::remove_all(dir);
  CHECK(s.cochlea.wall_mesh == (dir / "scenes" / "meshes" / "wall.stl").lexically_normal().string());
  CHECK(s.cochlea.membrane_mesh == (dir / "shared" / "membrane.obj").lexically_normal().string());
  CHECK(fs::path(s.cochlea.wall_mesh).is_absolute());

  // Text from no file: relative to the current directory; an absolute path stays as it is.
  const BeamScene t = parse_scene_text(cochlea, "test.toml");
  CHECK(t.cochlea.wall_mesh == (fs::current_path() / "meshes" / "wall.stl").lexically_normal().string());
  CHECK(parse_scene_text(minimal_scene + mesh_cochlea, "t").cochlea.wall_mesh == "/data/wall.stl");

  // The printed scene names the resolved paths, so it reads the same from anywhere.
  const std::string text = to_toml(s);
  INFO(text);
  CHECK(text.find("wall_mesh = \"" + s.cochlea.wall_mesh + "\"\n") != std::string::npos);
  check_identical(parse_scene_text(text, file.string()), s);
}

TEST_CASE("a scene with a cochlea prints and reparses bit for bit", "[scene]") {
  SECTION("parametric, with other units and awkward decimals") {
    const BeamScene s = parse_scene_text(minimal_scene + parametric_cochlea, "test.toml");
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("\n[cochlea]\nsource = \"parametric\"\n") != std::string::npos);
    CHECK(text.find("lumen_height_decay_deg = ") != std::string::npos);
    CHECK(text.find("_rad") == std::string::npos);  // canonical units only
    CHECK(text.find("_um") == std::string::npos);
    CHECK(text.find("wall_mesh") == std::string::npos);  // the other source's keys would be refused
    const BeamScene again = parse_scene_text(text, "test.toml");
    check_identical(again, s);
    check_identical(parse_scene_text(to_toml(again), "test.toml"), s);
  }
  SECTION("mesh, with odd directions") {
    const BeamScene s = parse_scene_text(minimal_scene + mesh_cochlea +
                                             "membrane_mesh = \"/data/a \\\"b\\\".obj\"\n"
                                             "mesh_scale = 0.1\n"
                                             "mesh_rotation_axis = [0.3, -1, 0.7]\n"
                                             "mesh_rotation_rad = 0.1\n"
                                             "mesh_translation_m = [0.001, -0.0, 3e-5]\n"
                                             "flip_winding = true\n"
                                             "modiolar_axis = [1, 2, 3]\n",
                                         "test.toml");
    CHECK(std::signbit(s.cochlea.mesh_translation_mm[1]));
    CHECK(s.cochlea.membrane_mesh == "/data/a \"b\".obj");
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("flip_winding = true\n") != std::string::npos);
    CHECK(text.find("basal_diameter") == std::string::npos);
    const BeamScene again = parse_scene_text(text, "test.toml");
    check_identical(again, s);
    check_identical(parse_scene_text(to_toml(again), "test.toml"), s);
  }
  SECTION("an empty table stays a table") {
    const BeamScene s = parse_scene_text(minimal_scene + "[cochlea]\n", "test.toml");
    check_identical(parse_scene_text(to_toml(s), "test.toml"), s);
  }
}

TEST_CASE("bad [cochlea] keys and values are refused", "[scene]") {
  const std::string p = minimal_scene + "[cochlea]\n";  // keys from line 9

  SECTION("unknown keys and units") {
    const SceneError typo = error_of(p + "trns = 2\n");
    check_error(typo, "cochlea.trns", 9);
    CHECK(std::string(typo.what()).find("did you mean 'turns'?") != std::string::npos);
    check_error(error_of(p + "colour = 2\n"), "cochlea.colour", 9);
    const SceneError unit = error_of(p + "lumen_height_decay_turns = 1\n");
    check_error(unit, "cochlea.lumen_height_decay_turns", 9);
    CHECK(std::string(unit.what()).find("give it as lumen_height_decay_deg or lumen_height_decay_rad") !=
          std::string::npos);
    check_error(error_of(p + "basal_diameter = 9\n"), "cochlea.basal_diameter", 9);
    check_error(error_of("cochlea = 3\n" + minimal_scene), "cochlea", 1);
  }
  SECTION("wrong types") {
    const SceneError text = error_of(p + "turns = \"2.5\"\n");
    check_error(text, "cochlea.turns", 9);
    CHECK(std::string(text.what()).find("must be a number, got a string") != std::string::npos);
    check_error(error_of(p + "segments_per_turn = 64.5\n"), "cochlea.segments_per_turn", 9);
    check_error(error_of(p + "source = 1\n"), "cochlea.source", 9);
    check_error(error_of(replaced(minimal_scene + mesh_cochlea, "wall_mesh = \"/data/wall.stl\"",
                                  "wall_mesh = 3")),
                "cochlea.wall_mesh", 10);
    const SceneError flag = error_of(minimal_scene + mesh_cochlea + "flip_winding = 1\n");
    check_error(flag, "cochlea.flip_winding", 13);
    CHECK(std::string(flag.what()).find("must be true or false, got an integer") != std::string::npos);
    check_error(error_of(minimal_scene + mesh_cochlea + "modiolar_axis = [0, 1]\n"),
                "cochlea.modiolar_axis", 13);
  }
  SECTION("values out of range, NaN and infinity") {
    const SceneError neg = error_of(p + "basal_diameter_mm = -9\n");
    check_error(neg, "cochlea.basal_diameter_mm", 9);
    CHECK(std::string(neg.what()) == "test.toml:9:1: cochlea.basal_diameter_mm: must be > 0 mm, got -9");
    const SceneError um = error_of(p + "hook_length_um = -1\n");
    check_error(um, "cochlea.hook_length_um", 9);
    CHECK(std::string(um.what()).find("must be >= 0 um, got -1") != std::string::npos);
    check_error(error_of(p + "lumen_height_base_mm = nan\n"), "cochlea.lumen_height_base_mm", 9);
    check_error(error_of(p + "height_mm = -0.1\n"), "cochlea.height_mm", 9);
    check_error(error_of(p + "lumen_height_decay_rad = 0\n"), "cochlea.lumen_height_decay_rad", 9);
    check_error(error_of(p + "turns = 0\n"), "cochlea.turns", 9);
    check_error(error_of(p + "turns = 4.5\n"), "cochlea.turns", 9);
    check_error(error_of(p + "turns = inf\n"), "cochlea.turns", 9);
    check_error(error_of(p + "flat_turns = -1\n"), "cochlea.flat_turns", 9);
    check_error(error_of(p + "ovoid = 0.95\n"), "cochlea.ovoid", 9);
    check_error(error_of(p + "scale = 0\n"), "cochlea.scale", 9);
    check_error(error_of(p + "width_to_height = 0\n"), "cochlea.width_to_height", 9);
    check_error(error_of(p + "membrane_width_apex_mm = 0\n"), "cochlea.membrane_width_apex_mm", 9);
    check_error(error_of(p + "segments_per_turn = 7\n"), "cochlea.segments_per_turn", 9);
    check_error(error_of(p + "segments_around = 4\n"), "cochlea.segments_around", 9);
    check_error(error_of(p + "membrane_segments_across = 0\n"), "cochlea.membrane_segments_across", 9);
    CHECK_NOTHROW(parse_scene_text(p + "ovoid = 0.9\nsegments_around = 8\nheight_mm = 0\n", "t"));
    check_error(error_of(minimal_scene + mesh_cochlea + "mesh_scale = -1\n"), "cochlea.mesh_scale", 13);
    check_error(error_of(minimal_scene + mesh_cochlea + "mesh_rotation_deg = nan\n"),
                "cochlea.mesh_rotation_deg", 13);
    check_error(error_of(minimal_scene + mesh_cochlea + "mesh_translation_mm = [0, nan, 0]\n"),
                "cochlea.mesh_translation_mm", 13);
  }
  SECTION("a bad source") {
    const SceneError e = error_of(p + "source = \"stl\"\n");
    check_error(e, "cochlea.source", 9);
    CHECK(std::string(e.what()) ==
          "test.toml:9:1: cochlea.source: must be \"parametric\" or \"mesh\", got \"stl\"");
  }
}

TEST_CASE("[cochlea] keys must fit its source", "[scene]") {
  SECTION("a mesh lacks a required key: the error points at [cochlea]") {
    const std::string no_wall = minimal_scene + "[cochlea]\nsource = \"mesh\"\n"
                                "entry_point_mm = [0, 0, 0]\nentry_tangent = [1, 0, 0]\n";
    const SceneError wall = error_of(no_wall);
    check_error(wall, "cochlea.wall_mesh", 8);
    CHECK(std::string(wall.what()) ==
          "test.toml:8:1: cochlea.wall_mesh: missing required key (with source = \"mesh\")");
    check_error(error_of(minimal_scene + "[cochlea]\nsource = \"mesh\"\nwall_mesh = \"w.stl\"\n"
                         "entry_tangent = [1, 0, 0]\n"),
                "cochlea.entry_point_mm", 8);
    check_error(error_of(minimal_scene + "[cochlea]\nsource = \"mesh\"\nwall_mesh = \"w.stl\"\n"
                         "entry_point_mm = [0, 0, 0]\n"),
                "cochlea.entry_tangent", 8);
    const SceneError empty = error_of(replaced(minimal_scene + mesh_cochlea,
                                               "wall_mesh = \"/data/wall.stl\"", "wall_mesh = \"\""));
    check_error(empty, "cochlea.wall_mesh", 10);
    CHECK(std::string(empty.what()).find("must not be empty") != std::string::npos);
  }
  SECTION("a parametric key with source = \"mesh\"") {
    const SceneError e = error_of(minimal_scene + mesh_cochlea + "turns = 2\n");
    check_error(e, "cochlea.turns", 13);
    CHECK(std::string(e.what()).find("only with source = \"parametric\"") != std::string::npos);
    check_error(error_of(minimal_scene + mesh_cochlea + "hook_length_um = 2\n"),
                "cochlea.hook_length_um", 13);
  }
  SECTION("a mesh key with source = \"parametric\", given or by default") {
    const SceneError e = error_of(minimal_scene + "[cochlea]\nsource = \"parametric\"\n"
                                  "wall_mesh = \"w.stl\"\n");
    check_error(e, "cochlea.wall_mesh", 10);
    CHECK(std::string(e.what()).find("only with source = \"mesh\"") != std::string::npos);
    const SceneError d = error_of(minimal_scene + "[cochlea]\nflip_winding = false\n");
    check_error(d, "cochlea.flip_winding", 9);
    CHECK(std::string(d.what()).find("(the default)") != std::string::npos);
  }
  SECTION("degenerate directions") {
    const std::string no_tangent = minimal_scene + "[cochlea]\nsource = \"mesh\"\n"
                                   "wall_mesh = \"w.stl\"\nentry_point_mm = [0, 0, 0]\n";
    const SceneError zero = error_of(no_tangent + "entry_tangent = [0, 0, 0]\n");
    check_error(zero, "cochlea.entry_tangent", 12);
    CHECK(std::string(zero.what()).find("must not be zero") != std::string::npos);
    check_error(error_of(minimal_scene + mesh_cochlea + "modiolar_axis = [0, 0, 0]\n"),
                "cochlea.modiolar_axis", 13);
    check_error(error_of(minimal_scene + mesh_cochlea + "mesh_rotation_axis = [0, 0, 0]\n"),
                "cochlea.mesh_rotation_axis", 13);
    const SceneError parallel = error_of(no_tangent + "entry_tangent = [0, 0, -1]\n");
    check_error(parallel, "cochlea.entry_tangent", 12);
    CHECK(std::string(parallel.what()).find("parallel to modiolar_axis") != std::string::npos);
  }
}

TEST_CASE("a parametric cochlea whose parts do not fit together is refused", "[scene]") {
  // Keys from line 9. The tests give every value they depend on, not CochleaSpec's defaults.
  const std::string p = minimal_scene + "[cochlea]\n";
  const std::string lumen = p + "width_to_height = 1.6\n"        // 9
                                "lumen_height_base_mm = 1.28\n"  // 10
                                "lumen_height_apex_mm = 0.6\n"   // 11
                                "lumen_height_decay_deg = 203\n" // 12
                                "turns = 2.5\n";                 // 13

  SECTION("a lumen wider than the cochlea") {
    const SceneError e = error_of(lumen + "basal_diameter_mm = 4\n");
    check_error(e, "cochlea.lumen_height_base_mm", 10);  // the first of the keys involved
    const std::string what = e.what();
    CHECK(what.find("wider than half the basal diameter") != std::string::npos);
    CHECK(what.find("width_to_height * lumen_height_base_mm = 1.6 * 1.28 mm = 2.048 mm must be < "
                    "basal_diameter_mm / 2 = 2 mm") != std::string::npos);
    // Only one of them given: reported there.
    check_error(error_of(p + "basal_diameter_mm = 1\n"), "cochlea.basal_diameter_mm", 9);
    check_error(error_of(p + "width_to_height = 10\n"), "cochlea.width_to_height", 9);
    check_error(error_of(p + "basal_diameter_mm = 5\nlumen_height_base_um = 3000\n"),
                "cochlea.lumen_height_base_um", 10);
  }
  SECTION("a lumen growing toward the apex, more flat turns than turns") {
    const SceneError apex = error_of(p + "lumen_height_base_mm = 1.2\nlumen_height_apex_mm = 1.25\n");
    check_error(apex, "cochlea.lumen_height_apex_mm", 10);
    CHECK(std::string(apex.what()).find("lumen_height_apex_mm = 1.25 mm must be <= "
                                        "lumen_height_base_mm = 1.2 mm") != std::string::npos);
    check_error(error_of(p + "lumen_height_apex_mm = 5\n"), "cochlea.lumen_height_apex_mm", 9);
    CHECK_NOTHROW(parse_scene_text(p + "lumen_height_base_mm = 1.2\nlumen_height_apex_mm = 1.2\n", "t"));
    const SceneError flat = error_of(p + "flat_turns = 1\nturns = 0.5\n");
    check_error(flat, "cochlea.flat_turns", 9);
    CHECK(std::string(flat.what()).find("flat_turns = 1 must be <= turns = 0.5") != std::string::npos);
    // flat_turns left at its default: reported at turns.
    const SceneError few = error_of(p + "turns = 0.001\n");
    check_error(few, "cochlea.turns", 9);
    CHECK(std::string(few.what()).find("must be <= turns = 0.001") != std::string::npos);
    CHECK_NOTHROW(parse_scene_text(p + "flat_turns = 2\nturns = 2\n", "t"));
  }
  SECTION("a membrane as wide as the lumen") {
    const SceneError base = error_of(lumen + "membrane_width_base_mm = 2.1\n");
    check_error(base, "cochlea.membrane_width_base_mm", 14);
    CHECK(std::string(base.what()).find("width_to_height * lumen_height_base_mm = 2.048 mm") !=
          std::string::npos);
    // At the apex (900 deg) the lumen is 1.6 * (0.6 + 0.68 exp(-900 / 203)) = 0.9729 mm wide.
    const SceneError apex = error_of(lumen + "membrane_width_apex_mm = 0.975\n");
    check_error(apex, "cochlea.membrane_width_apex_mm", 14);
    CHECK(std::string(apex.what()).find("(900 deg)") != std::string::npos);
    CHECK(std::string(apex.what()).find("= 0.9729") != std::string::npos);
    CHECK_NOTHROW(parse_scene_text(lumen + "membrane_width_apex_mm = 0.972\n", "t"));
    // A membrane narrowing toward the apex, fine at both ends but not in between, where the lumen
    // has already shrunk: at 400 deg the lumen is 1.6 * (0.2 + 1.08 exp(-4)) = 0.352 mm wide and
    // the membrane 0.9 - 0.6 * 400 / 900 = 0.633 mm; at the apex 0.3202 against 0.3 mm.
    const SceneError middle = error_of(p + "width_to_height = 1.6\n"         // 9
                                           "lumen_height_base_mm = 1.28\n"   // 10
                                           "lumen_height_apex_mm = 0.2\n"    // 11
                                           "lumen_height_decay_deg = 100\n"  // 12
                                           "turns = 2.5\n"                   // 13
                                           "membrane_width_base_mm = 0.9\n"  // 14
                                           "membrane_width_apex_mm = 0.3\n");
    check_error(middle, "cochlea.membrane_width_base_mm", 14);
    CHECK(std::string(middle.what()).find("not narrower than the lumen") != std::string::npos);
  }
}

TEST_CASE("a [contact] table parses into its values, in the engine's units", "[scene]") {
  const BeamScene s = parse_scene_text(minimal_scene + walls_and_contact, "test.toml");
  REQUIRE(s.has_contact);
  CHECK(s.has_cochlea);
  const ContactSpec& c = s.contact;
  CHECK(c.friction == 0.3);
  CHECK(c.margin_mm == Approx(0.0333));
  CHECK(c.point_spacing == 0.7);
  CHECK(c.tolerance == 3e-10);
  CHECK(c.max_iterations == 250);
  CHECK(c.mode == "single_linearisation");

  const BeamScene mm = parse_scene_text(minimal_scene + "[cochlea]\n[contact]\nmargin_mm = 0.25\n"
                                        "mode = \"coupled\"\nfriction = 0\n",
                                        "test.toml");
  CHECK(mm.contact.margin_mm == 0.25);
  CHECK(mm.contact.mode == "coupled");
  CHECK(mm.contact.friction == 0.0);
  // The limits themselves are accepted.
  CHECK_NOTHROW(parse_scene_text(minimal_scene + "[cochlea]\n[contact]\nfriction = 10\n"
                                 "point_spacing = 1\nmargin_mm = 0\nmax_iterations = 1\n",
                                 "t"));
  // The tables in either order: the check is on the scene, not on the file's order.
  const BeamScene swapped = parse_scene_text(minimal_scene + "[contact]\nfriction = 0.2\n[cochlea]\n",
                                             "test.toml");
  CHECK(swapped.has_contact);
  CHECK(swapped.contact.friction == 0.2);
}

TEST_CASE("an absent [contact] or absent keys take ContactSpec's defaults", "[scene]") {
  const BeamScene none = parse_scene_text(minimal_scene + "[cochlea]\n", "test.toml");
  CHECK_FALSE(none.has_contact);
  check_default_contact(none.contact);
  CHECK(to_toml(none).find("[contact]") == std::string::npos);

  const BeamScene empty = parse_scene_text(minimal_scene + "[cochlea]\n[contact]\n", "test.toml");
  CHECK(empty.has_contact);
  check_default_contact(empty.contact);
  const ContactSpec& c = empty.contact;
  CHECK(c.friction == 0.0);
  CHECK(c.margin_mm == 0.1);
  CHECK(c.point_spacing == 1.0);
  CHECK(c.tolerance == 1e-8);
  CHECK(c.max_iterations == 1000);
  CHECK(c.mode == "coupled");
}

TEST_CASE("a scene with contact and a base displacement prints and reparses bit for bit", "[scene]") {
  SECTION("every key, other units and awkward decimals") {
    const BeamScene s = parse_scene_text(minimal_scene + walls_and_contact +
                                             "[load]\nbase_displacement_um = [0.1, -0.0, 1e-3]\n",
                                         "test.toml");
    CHECK(std::signbit(s.load.base_displacement_mm[1]));
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("\n[contact]\nfriction = 0.29999999999999999\n") != std::string::npos);
    CHECK(text.find("margin_mm = ") != std::string::npos);
    CHECK(text.find("mode = \"single_linearisation\"\n") != std::string::npos);
    CHECK(text.find("_um") == std::string::npos);  // canonical units only
    const BeamScene again = parse_scene_text(text, "test.toml");
    check_identical(again, s);
    check_identical(parse_scene_text(to_toml(again), "test.toml"), s);
  }
  SECTION("an empty table stays a table, with a mesh cochlea") {
    const BeamScene s = parse_scene_text(minimal_scene + mesh_cochlea + "[contact]\n", "test.toml");
    const BeamScene again = parse_scene_text(to_toml(s), "test.toml");
    CHECK(again.has_contact);
    check_identical(again, s);
  }
}

TEST_CASE("bad [contact] keys and values are refused", "[scene]") {
  const std::string p = minimal_scene + "[cochlea]\n[contact]\n";  // keys from line 10

  SECTION("unknown keys, units and types") {
    const SceneError typo = error_of(p + "frction = 0.3\n");
    check_error(typo, "contact.frction", 10);
    CHECK(std::string(typo.what()).find("did you mean 'friction'?") != std::string::npos);
    check_error(error_of(p + "stiffness = 1\n"), "contact.stiffness", 10);
    const SceneError unit = error_of(p + "margin_cm = 0.01\n");
    check_error(unit, "contact.margin_cm", 10);
    CHECK(std::string(unit.what()).find("give it as margin_mm, margin_um or margin_m") !=
          std::string::npos);
    check_error(error_of(p + "margin = 0.1\n"), "contact.margin", 10);
    check_error(error_of(p + "friction_mm = 0.1\n"), "contact.friction_mm", 10);
    check_error(error_of(p + "max_iterations = 10.5\n"), "contact.max_iterations", 10);
    check_error(error_of(p + "mode = 1\n"), "contact.mode", 10);
    check_error(error_of(p + "friction = \"0.3\"\n"), "contact.friction", 10);
    check_error(error_of("contact = 3\n" + minimal_scene + "[cochlea]\n"), "contact", 1);
  }
  SECTION("values out of range, NaN and infinity") {
    const SceneError neg = error_of(p + "friction = -0.1\n");
    check_error(neg, "contact.friction", 10);
    CHECK(std::string(neg.what()) ==
          "test.toml:10:1: contact.friction: must be >= 0 and <= 10, got -0.1");
    check_error(error_of(p + "friction = 10.5\n"), "contact.friction", 10);
    check_error(error_of(p + "friction = nan\n"), "contact.friction", 10);
    const SceneError nan = error_of(p + "margin_mm = nan\n");
    check_error(nan, "contact.margin_mm", 10);
    CHECK(std::string(nan.what()).find("must be a finite number") != std::string::npos);
    check_error(error_of(p + "margin_mm = inf\n"), "contact.margin_mm", 10);
    const SceneError um = error_of(p + "margin_um = -5\n");
    check_error(um, "contact.margin_um", 10);
    CHECK(std::string(um.what()).find("must be >= 0 um, got -5") != std::string::npos);
    const SceneError coarse = error_of(p + "point_spacing = 1.5\n");
    check_error(coarse, "contact.point_spacing", 10);
    CHECK(std::string(coarse.what()).find("must be > 0 and <= 1, got 1.5") != std::string::npos);
    check_error(error_of(p + "point_spacing = 0\n"), "contact.point_spacing", 10);
    check_error(error_of(p + "tolerance = 0\n"), "contact.tolerance", 10);
    check_error(error_of(p + "tolerance = 1\n"), "contact.tolerance", 10);
    check_error(error_of(p + "max_iterations = 0\n"), "contact.max_iterations", 10);
    check_error(error_of(p + "max_iterations = 3000000000\n"), "contact.max_iterations", 10);
  }
  SECTION("a bad mode names the allowed ones") {
    const SceneError e = error_of(p + "friction = 0.2\nmode = \"decoupled\"\n");
    check_error(e, "contact.mode", 11);
    CHECK(std::string(e.what()) == "test.toml:11:1: contact.mode: must be \"coupled\" or "
                                   "\"single_linearisation\", got \"decoupled\"");
  }
  SECTION("[contact] without [cochlea]: reported at [contact]") {
    const SceneError e = error_of(minimal_scene + "[contact]\nfriction = 0.2\n");
    check_error(e, "contact", 8);
    CHECK(std::string(e.what()) ==
          "test.toml:8:1: contact: [contact] needs walls: add a [cochlea] table");
    check_error(error_of(minimal_scene + "[solver]\nmax_iterations = 3\n[contact]\n"), "contact", 10);
  }
}

TEST_CASE("a [membrane] table parses in the engine's units and reprints bit for bit", "[scene][membrane]") {
  const std::string text = minimal_scene + "[cochlea]\n[contact]\n[membrane]\nthickness_um = 5\n"
                           "youngs_modulus_kPa = 1700\npoisson_ratio = 0.3\ndrilling_factor = 1e-7\n"
                           "rupture_force_mN = 27.5\nrupture_stress_kPa = 12.5\nrupture_deflection_um = 40\n";
  const BeamScene s = parse_scene_text(text, "test.toml");
  CHECK(has_membrane(s));
  const MembraneSpec& m = s.membrane;
  CHECK(m.thickness_mm == Approx(0.005));
  CHECK(m.youngs_modulus_MPa == Approx(1.7));
  CHECK(m.poisson_ratio == 0.3);
  CHECK(m.drilling_factor == 1e-7);
  CHECK(m.rupture_force_N == Approx(0.0275));
  CHECK(m.rupture_stress_MPa == Approx(0.0125));
  CHECK(m.rupture_deflection_mm == Approx(0.04));
  check_identical(parse_scene_text(to_toml(s), "test.toml"), s);
  // Absent: the defaults (parameters.md), and the built-in cochlea brings its membrane.
  const BeamScene d = parse_scene_text(minimal_scene + "[cochlea]\n[contact]\n", "test.toml");
  CHECK(has_membrane(d));
  CHECK(d.membrane.thickness_mm == 0.004);
  CHECK(d.membrane.youngs_modulus_MPa == 1.5);
  CHECK(d.membrane.rupture_force_N == 0.042);
  CHECK(d.membrane.rupture_stress_MPa == 0.0);
  // Switched off, or no contact at all: no membrane.
  CHECK_FALSE(has_membrane(parse_scene_text(minimal_scene + "[cochlea]\n[contact]\n[membrane]\nenabled = false\n", "t")));
  CHECK_FALSE(has_membrane(parse_scene_text(minimal_scene + "[cochlea]\n", "t")));
}

TEST_CASE("bad [membrane] keys and values are refused, naming the key", "[scene][membrane]") {
  const std::string p = minimal_scene + "[cochlea]\n[contact]\n[membrane]\n";  // keys from line 11
  check_error(error_of(p + "thickness_mm = -0.004\n"), "membrane.thickness_mm", 11);
  check_error(error_of(p + "thickness_mm = nan\n"), "membrane.thickness_mm", 11);
  check_error(error_of(p + "youngs_modulus_MPa = 0\n"), "membrane.youngs_modulus_MPa", 11);
  check_error(error_of(p + "poisson_ratio = 0.5\n"), "membrane.poisson_ratio", 11);
  const SceneError drill = error_of(p + "drilling_factor = 1e-3\n");
  check_error(drill, "membrane.drilling_factor", 11);
  CHECK(std::string(drill.what()).find("<= 1e-06") != std::string::npos);
  check_error(error_of(p + "rupture_force_cm = 1\n"), "membrane.rupture_force_cm", 11);
  check_error(error_of(p + "rupture_deflection_um = -1\n"), "membrane.rupture_deflection_um", 11);
  const SceneError typo = error_of(p + "thickness_nm = 4\n");
  check_error(typo, "membrane.thickness_nm", 11);
  // A [membrane] that nothing would use.
  const SceneError alone = error_of(minimal_scene + "[membrane]\n");
  CHECK(alone.key() == "membrane");
  CHECK(std::string(alone.what()).find("add [cochlea] and [contact]") != std::string::npos);
}

TEST_CASE("a dotted key of 40,000 parts is refused before toml++ can overflow its stack", "[scene][toml]") {
  // toml++ 3.3.0 (Debian's) segfaults on such a key; the guard refuses it with its line (issue 18).
  std::string key;
  for (int i = 0; i < 40000; ++i) key += i ? ".a" : "a";
  for (const std::string& text : {"title = \"x\"\n" + key + " = 1\n", "title = \"x\"\n[" + key + "]\n"}) {
    try {
      cisim::parse_scene_text(text, "deep.toml");
      FAIL("no SceneError");
    } catch (const cisim::SceneError& e) {
      CHECK(e.file() == "deep.toml");
      CHECK(e.line() == 2);
      CHECK(std::string(e.what()).find("more than 32 parts") != std::string::npos);
    }
  }
  // Dots in values, strings and comments are not keys; a key of 32 parts passes the guard.
  std::string parts32 = "a";
  for (int i = 1; i < 32; ++i) parts32 += ".a";
  CHECK_NOTHROW(cisim::refuse_deep_toml_keys("x = \"" + std::string(100, '.') + "\" # " + std::string(100, '.') +
                                                 "\nv = [0.5, 1.5, 2.5]\n" + parts32 + " = 1\n",
                                             "ok.toml"));
}

TEST_CASE("a contact scene whose dense arrays exceed the memory budget is refused, naming implant.elements", "[scene][toml]") {
  // elements = 100000 aborted with std::bad_alloc (9 (n+1)^2 doubles of compliance blocks: 720 GB).
  const std::string text = std::regex_replace(cisim::default_insertion_toml(), std::regex("\nelements = [^\n]*"),
                                              "\nelements = 100000");
  try {
    cisim::parse_scene_text(text, "big.toml");
    FAIL("no SceneError");
  } catch (const cisim::SceneError& e) {
    CHECK(e.key() == "implant.elements");
    CHECK(e.line() > 0);
    INFO(e.what());
    CHECK(std::string(e.what()).find("at most 4458 elements") != std::string::npos);
  }
  // Without [contact] the beam alone is O(n) and keeps its own cap.
  CHECK(cisim::contact_memory_bytes(4458) <= cisim::kContactMemoryBudgetBytes);
  CHECK(cisim::contact_memory_bytes(4459) > cisim::kContactMemoryBudgetBytes);
}

TEST_CASE("numbers outside their physical range are refused with the key and the range", "[scene][toml]") {
  // diameter_start_mm = 1e308 ran to "residual -nan"; speed_mm_s = 1e-308 wrote an infinite time.
  for (const auto& [line, key] : {std::pair<std::string, std::string>{"diameter_start_mm = 1e308", "diameter_start_mm"},
                                  {"speed_mm_s = 1e-308", "insertion.speed_mm_s"},
                                  {"youngs_modulus_MPa = 1e9", "youngs_modulus_MPa"},
                                  {"length_mm = 1e-80", "length_mm"}}) {
    const std::string name = line.substr(0, line.find(' '));
    std::string text = cisim::default_insertion_toml();
    text = std::regex_replace(text, std::regex("\n" + name + " = [^\n]*"), "\n" + line,
                              std::regex_constants::format_first_only);
    INFO(line);
    try {
      cisim::parse_scene_text(text, "range.toml");
      FAIL("no SceneError");
    } catch (const cisim::SceneError& e) {
      INFO(e.what());
      CHECK(e.key().find(key) != std::string::npos);
      CHECK(std::string(e.what()).find(" and <= ") != std::string::npos);  // the range, both ends
    }
  }
}
