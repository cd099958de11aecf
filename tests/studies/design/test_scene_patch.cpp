/// @file test_scene_patch.cpp
/// @brief A run's scene from the study's base scene (scene_patch.hpp): the numeric keys a study
/// may vary, and values set at their paths and checked as a scene file's (the tilt's maths:
/// tests/engine/insertion/test_insertion_pose.cpp).

#include "studies/design/scene_patch.hpp"

#include "engine/scene/scene.hpp"
#include "studies/design/study.hpp"

#include <catch2/catch.hpp>

#include <algorithm>

using namespace cisim;

namespace {

ParameterSpec parameter(const std::string& path, bool integer = false) {
  ParameterSpec p;
  p.path = path;
  p.integer = integer;
  return p;
}

}  // namespace

TEST_CASE("The patcher knows the base scene's numeric keys, their kind and their values", "[studies][patch]") {
  const ScenePatcher patcher(default_insertion_toml(), "<built-in insertion>");
  const std::vector<std::string> paths = patcher.numeric_paths();
  for (const char* p : {"insertion.angle_deg", "contact.friction", "implant.elements",
                        "implant.sections[0].youngs_modulus_MPa"})
    CHECK(std::find(paths.begin(), paths.end(), p) != paths.end());
  bool integer = false;
  REQUIRE(patcher.has_number("implant.elements", &integer));
  CHECK(integer);
  REQUIRE(patcher.has_number("contact.friction", &integer));
  CHECK_FALSE(integer);
  CHECK_FALSE(patcher.has_number("insertion.guide"));  // a string
  CHECK_FALSE(patcher.has_number("insertion.no_such_key"));
  const BeamScene base = parse_scene_text(default_insertion_toml(), "<built-in insertion>");
  CHECK(patcher.number("contact.friction") == base.contact.friction);
  CHECK(patcher.number("implant.elements") == base.implant.elements);
}

TEST_CASE("A run's values are set at their paths, integers rounded, the rest left as the base has it",
          "[studies][patch]") {
  const ScenePatcher patcher(default_insertion_toml(), "<built-in insertion>");
  const BeamScene base = parse_scene_text(default_insertion_toml(), "<built-in insertion>");
  const std::vector<ParameterSpec> params{parameter("contact.friction"), parameter("implant.elements", true),
                                          parameter("implant.sections[0].diameter_end_mm")};
  const std::vector<double> values{0.45, 24.6, 0.4};
  const BeamScene s = patcher.scene(params, values, 0.0, 0.0, "run 7");
  CHECK(s.contact.friction == 0.45);
  CHECK(s.implant.elements == 25);
  CHECK(s.implant.sections[0].diameter_end_mm == 0.4);
  CHECK(s.implant.sections[0].diameter_start_mm == base.implant.sections[0].diameter_start_mm);
  CHECK(s.insertion.angle_deg == base.insertion.angle_deg);
  CHECK(s.insertion.target_depth_mm == base.insertion.target_depth_mm);
  CHECK(s.source_name == "run 7");
}

TEST_CASE("A value the scene refuses is refused for the run, naming it and the key", "[studies][patch]") {
  const ScenePatcher patcher(default_insertion_toml(), "<built-in insertion>");
  const std::vector<ParameterSpec> params{parameter("implant.sections[0].length_mm")};
  const std::vector<double> values{-3.0};
  try {
    (void)patcher.scene(params, values, 0.0, 0.0, "run 12");
    FAIL("a negative length was accepted");
  } catch (const SceneError& e) {
    CHECK_THAT(e.what(), Catch::Contains("run 12"));
    CHECK_THAT(e.what(), Catch::Contains("length_mm"));
  }
}
