/// @file test_scene_toml.cpp
/// @brief The scene parser: the built-in scene, unit conversion, every refusal, the round trip.

#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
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

/// minimal_scene with one exact line replaced (an empty replacement drops the line's text).
std::string replaced(const std::string& line, const std::string& with) {
  std::string text = minimal_scene;
  const auto at = text.find(line + "\n");
  REQUIRE(at != std::string::npos);
  text.replace(at, line.size(), with);
  return text;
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
  CHECK(a.load.steps == b.load.steps);
  CHECK(same_bits(a.solver.residual_tolerance, b.solver.residual_tolerance));
  CHECK(a.solver.max_iterations == b.solver.max_iterations);
  CHECK(a.solver.max_step_cuts == b.solver.max_step_cuts);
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
steps = 3
[solver]
residual_tolerance = 3e-9
max_iterations = 5
max_step_cuts = 0
)toml";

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
  CHECK(s.solver.residual_tolerance == 1e-8);
  CHECK(s.solver.increment_tolerance == 1e-12);
  CHECK(s.solver.max_iterations == 30);
  CHECK(s.solver.max_step_cuts == 12);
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
  SECTION("a scene in alternative units, with a -0.0 and escaped title") {
    const BeamScene s = parse_scene_text(alternative_units_scene, "alt.toml");
    CHECK(std::signbit(s.implant.sections[0].rest_curvature_1_mm[1]));
    const std::string text = to_toml(s);
    INFO(text);
    CHECK(text.find("_um") == std::string::npos);  // canonical units only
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
          bad + ":4:1: implant.sections[0].length_mm: must be > 0 mm, got -3");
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
  CHECK(std::string(um.what()).find("must be > 0 um, got -5") != std::string::npos);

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
  check_error(error_of(minimal_scene + "[load]\nsteps = 0\n"), "load.steps", 9);
  check_error(error_of(minimal_scene + "[load]\nsteps = 3000000000\n"), "load.steps", 9);
  check_error(error_of(minimal_scene + "[solver]\nresidual_tolerance = 0\n"), "solver.residual_tolerance", 9);
  check_error(error_of(minimal_scene + "[solver]\nresidual_tolerance = 1\n"), "solver.residual_tolerance", 9);
  check_error(error_of(minimal_scene + "[solver]\nmax_iterations = 0\n"), "solver.max_iterations", 9);
  check_error(error_of(minimal_scene + "[solver]\nmax_step_cuts = -1\n"), "solver.max_step_cuts", 9);
  CHECK_NOTHROW(parse_scene_text(minimal_scene + "[solver]\nmax_step_cuts = 0\n", "t"));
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
