/// @file test_study_toml.cpp
/// @brief Study files: the built-in study, and refusals that name the file, line and key.

#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace cisim;

namespace {

/// The error parsing `text` raises (empty when it parses).
std::string refusal(const std::string& text) {
  try {
    parse_study_text(text, "s.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the built-in study: 9 angles x 6 frictions x 2 repetitions of the built-in insertion", "[studies][toml]") {
  const StudySpec s = parse_study_text(default_study_toml(), "<built-in study>");
  CHECK(s.design == DesignKind::grid);
  CHECK(s.samples == 54);
  CHECK(s.repetitions.count == 2);
  CHECK(s.repetitions.tool_tilt_sd_deg == 1.0);
  REQUIRE(s.parameters.size() == 3u);
  CHECK(s.parameters[0].values.size() == 9u);
  CHECK(s.parameters[0].values.back() == 80.0);
  CHECK(s.parameters[1].path == "contact.friction");
  CHECK(s.parameters[2].path == "insertion.azimuth_deg");
  CHECK(s.parameters[2].values == std::vector<double>{-90.0});
  CHECK(s.scene_source == "<built-in insertion>");
  // The study's identity is its resolved form: parsing it again gives the same JSON.
  CHECK(study_json(s) == study_json(parse_study_text(default_study_toml(), "<built-in study>")));
}

TEST_CASE("a study names scene keys by their path, integers stay integers", "[studies][toml]") {
  const StudySpec s = parse_study_text(R"(
[[parameter]]
path = "implant.sections[0].youngs_modulus_MPa"
values = [100.0, 250.0]
[[parameter]]
path = "implant.elements"
values = [20, 40]
)", "s.toml");
  CHECK_FALSE(s.parameters[0].integer);
  CHECK(s.parameters[1].integer);
  const ScenePatcher patcher(s.base_scene_toml, "base");
  const std::vector<double> values{100.0, 40.0};
  const BeamScene scene = patcher.scene(s.parameters, values, 0.0, 0.0, "run");
  CHECK(scene.implant.sections[0].youngs_modulus_MPa == 100.0);
  CHECK(scene.implant.elements == 40);
  CHECK(units_of_key("insertion.angle_deg") == "deg");
  CHECK(units_of_key("implant.sections[0].youngs_modulus_MPa") == "MPa");
  CHECK(units_of_key("insertion.speed_mm_s") == "mm/s");
  CHECK(units_of_key("contact.friction") == "1");
}

TEST_CASE("bad study files are refused with the file, line and key", "[studies][toml]") {
  SECTION("a misspelt scene path, with a suggestion") {
    const std::string e = refusal("[[parameter]]\npath = \"insertion.angel_deg\"\nvalues = [1.0]\n");
    CHECK_THAT(e, Catch::Contains("s.toml:2:8: parameter[0].path"));
    CHECK_THAT(e, Catch::Contains("did you mean 'insertion.angle_deg'"));
  }
  SECTION("a grid value the scene refuses, naming the scene key and its range") {
    const std::string e = refusal("\n[[parameter]]\npath = \"insertion.angle_deg\"\nvalues = [10.0, 95.0]\n");
    CHECK_THAT(e, Catch::Contains("s.toml:2:1: parameter[0]"));
    CHECK_THAT(e, Catch::Contains("insertion.angle_deg = 95"));
  }
  SECTION("an unknown key") {
    CHECK_THAT(refusal("sead = 3\n"), Catch::Contains("s.toml:1:1: sead: unknown key (did you mean 'seed'?)"));
  }
  SECTION("a random design without samples") {
    CHECK_THAT(refusal("design = \"sobol\"\n"), Catch::Contains("samples: missing"));
  }
  SECTION("a distribution that lacks its parameters") {
    const std::string e = refusal("design = \"monte_carlo\"\nsamples = 4\n[[parameter]]\npath = \"contact.friction\"\ndistribution = \"normal\"\nmean = 0.2\n");
    CHECK_THAT(e, Catch::Contains("needs mean and sd"));
  }
  SECTION("a negative range step") {
    CHECK_THAT(refusal("[[parameter]]\npath = \"contact.friction\"\nrange = [0.0, 1.0, -0.1]\n"),
               Catch::Contains("s.toml:3:9: parameter[0].range: the step must be > 0"));
  }
  SECTION("the same key twice") {
    CHECK_THAT(refusal("[[parameter]]\npath = \"contact.friction\"\nvalues = [0.1]\n[[parameter]]\npath = \"contact.friction\"\nvalues = [0.2]\n"),
               Catch::Contains("varied twice"));
  }
  SECTION("a NaN") {
    CHECK_THAT(refusal("[[parameter]]\npath = \"contact.friction\"\nvalues = [nan]\n"), Catch::Contains("finite"));
  }
  SECTION("a missing base scene") {
    CHECK_THAT(refusal("scene = \"/nonexistent/scene.toml\"\n"), Catch::Contains("the base scene is refused"));
  }
  SECTION("a fractional value for an integer key") {
    CHECK_THAT(refusal("[[parameter]]\npath = \"implant.elements\"\nvalues = [20.5]\n"), Catch::Contains("is an integer"));
  }
}

TEST_CASE("a study's dotted key of 40,000 parts is refused before the parser, with its line", "[studies][study_toml]") {
  std::string key = "a";
  for (int i = 1; i < 40000; ++i) key += ".a";
  const std::string why = refusal("title = \"x\"\n" + key + " = 1\n");
  INFO(why);
  CHECK(why.find("s.toml:2:") == 0);
  CHECK(why.find("more than 32 parts") != std::string::npos);
}

TEST_CASE("a range of 10^6 steps is checked at its ends and between, not value by value", "[studies][study_toml]") {
  // 890,001 angles, all inside the scene's 0-89 deg: the study parses with every value (each
  // value's scene was built, 0.3 ms each, before: 5 min for this range).
  const StudySpec s = parse_study_text("[[parameter]]\npath = \"insertion.angle_deg\"\nrange = [0.0, 89.0, 0.0001]\n", "s.toml");
  REQUIRE(s.parameters.size() == 1u);
  CHECK(s.parameters[0].values.size() == 890001u);
  CHECK(s.parameters[0].values.back() == Approx(89.0));
  // One past the scene's range, 8000 steps in: refused, naming the largest value (found by the fuzzer
  // as a 23 s check under ASan).
  const std::string e = refusal("[[parameter]]\npath = \"insertion.angle_deg\"\nrange = [9.0, 8878.0, 0.01]\n");
  CHECK_THAT(e, Catch::Contains("s.toml:1:1: parameter[0]"));
  CHECK_THAT(e, Catch::Contains("insertion.angle_deg = 8878"));
}

TEST_CASE("A study's preset sets its base scene's resolution, over the scene's own keys", "[studies][toml]") {
  const ResolutionPreset* accurate = find_resolution_preset("accurate");
  REQUIRE(accurate != nullptr);
  // The built-in insertion writes 50 elements: the study's preset replaces them in every run.
  const StudySpec s = parse_study_text("preset = \"accurate\"\n[[parameter]]\npath = \"contact.friction\"\nvalues = [0.1, 0.3]\n",
                                       "s.toml");
  const ScenePatcher patcher(s.base_scene_toml, "base");
  const std::vector<double> values{0.3};
  const BeamScene scene = patcher.scene(std::span(s.parameters), values, 0.0, 0.0, "run");
  CHECK(scene.contact.friction == 0.3);
  CHECK(scene.implant.elements == accurate->elements);
  CHECK(scene.insertion.step_mm == accurate->step_mm);
  CHECK(scene.solver.residual_tolerance == accurate->residual_tolerance);
  CHECK(scene.cochlea.segments_around == accurate->segments_around);
  CHECK(scene.cochlea.segments_per_turn == accurate->segments_per_turn);
  CHECK(parse_scene_text(default_insertion_toml(), "built-in").implant.elements != accurate->elements);
  // A name it does not know is refused at its line.
  const std::string bad = refusal("title = \"t\"\npreset = \"precise\"\n");
  CHECK(bad.find("s.toml:2") != std::string::npos);
  CHECK(bad.find("preset") != std::string::npos);
  CHECK(bad.find("\"fast\", \"accurate\"") != std::string::npos);
}
