// Tests for engine/scene/scene_paths.hpp: a scene's numbers by their dotted paths, set in the
// parsed scene as a scene file's text would set them, and checked as the reader checks.

#include "engine/scene/scene_paths.hpp"

#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>

using namespace cisim;

namespace {

/// The dotted path of every number in a TOML table, as a study names it (arrays of tables get [i]).
void toml_numbers(const toml::node& node, const std::string& path, std::set<std::string>& out) {
  if (node.is_integer() || node.is_floating_point()) {
    out.insert(path);
  } else if (const auto* table = node.as_table()) {
    for (const auto& [key, child] : *table)
      toml_numbers(child, path.empty() ? std::string(key.str()) : path + "." + std::string(key.str()), out);
  } else if (const auto* array = node.as_array(); array && array->is_array_of_tables()) {
    for (std::size_t i = 0; i < array->size(); ++i)
      toml_numbers(*array->get(i), path + "[" + std::to_string(i) + "]", out);
  }
}

/// The scene the printed text gives with `value` written at `path`: a study's run as it was made
/// before scene_paths (print, patch the TOML, parse again).
std::string patched_as_text(const BeamScene& scene, const std::string& path, double value, bool& refused) {
  toml::table table = toml::parse(to_toml(scene));
  toml::node_view<toml::node> node = toml::at_path(table, path);
  if (auto* i = node.as_integer()) *i = static_cast<std::int64_t>(std::llround(value));
  else if (auto* f = node.as_floating_point()) *f = value;
  std::ostringstream text;
  text << table;
  refused = false;
  try {
    BeamScene back = parse_scene_text(text.str(), "text");
    back.source_name = scene.source_name;
    return to_toml(back);
  } catch (const SceneError&) {
    refused = true;
    return {};
  }
}

/// A mesh cochlea scene: its meshes are named, not read, by the parser.
const char* kMeshScene = R"(
[implant]
elements = 12
[[implant.sections]]
length_mm = 20.0
diameter_start_mm = 0.6
youngs_modulus_MPa = 250.0
poisson_ratio = 0.3
[cochlea]
source = "mesh"
wall_mesh = "/nowhere/wall.stl"
mesh_scale = 1.0
mesh_rotation_deg = 10.0
entry_point_mm = [-3.0, 1.5, 0.3]
entry_tangent = [1.0, 0.0, 0.0]
[contact]
friction = 0.1
[insertion]
target_depth_mm = 12.0
)";

}  // namespace

TEST_CASE("A scene's number paths are the numbers its printed file holds", "[scene][scene_paths]") {
  for (const auto& [name, text] : {std::pair{"insertion", default_insertion_toml()},
                                   std::pair{"static", default_scene_toml()}, std::pair{"mesh", std::string(kMeshScene)}}) {
    INFO(name);
    const BeamScene scene = parse_scene_text(text, name);
    const std::vector<std::string> paths = scene_number_paths(scene);
    std::set<std::string> printed;
    toml_numbers(toml::parse(to_toml(scene)), "", printed);
    CHECK(std::set<std::string>(paths.begin(), paths.end()) == printed);
    CHECK(paths.size() == printed.size());  // none twice
  }
  const BeamScene scene = parse_scene_text(default_insertion_toml(), "built-in");
  bool integer = false;
  REQUIRE(scene_has_number(scene, "implant.elements", &integer));
  CHECK(integer);
  REQUIRE(scene_has_number(scene, "insertion.angle_deg", &integer));
  CHECK_FALSE(integer);
  CHECK(scene_number(scene, "contact.friction") == scene.contact.friction);
  CHECK(scene_number(scene, "implant.sections[0].youngs_modulus_MPa") == scene.implant.sections[0].youngs_modulus_MPa);
  CHECK_FALSE(scene_has_number(scene, "insertion.guide"));         // a string
  CHECK_FALSE(scene_has_number(scene, "cochlea.entry_point_mm"));  // a vector
  CHECK_FALSE(scene_has_number(scene, "base.position_mm"));        // no [base] beside [insertion]
  CHECK_FALSE(scene_has_number(scene, "implant.sections[9].length_mm"));
  CHECK(std::isnan(scene_number(scene, "insertion.no_such_key")));
}

TEST_CASE("Setting a number in the parsed scene gives the scene that patching its text gave", "[scene][scene_paths]") {
  // Every number of three scenes, moved up and down: set in the struct, or written into the printed
  // TOML and parsed again, the two scenes print the same, bit for bit, or both are refused.
  int compared = 0, refused_both = 0;
  for (const std::string& text : {default_insertion_toml(), default_scene_toml(), std::string(kMeshScene)}) {
    const BeamScene base = parse_scene_text(text, "base");
    for (const std::string& path : scene_number_paths(base)) {
      const double x = scene_number(base, path);
      for (const double value : {x * 1.1 + 0.1, x * 0.7, -x - 1.0, x + 1e-9}) {
        INFO(path << " = " << value);
        bool refused_text = false;
        const std::string by_text = patched_as_text(base, path, value, refused_text);
        BeamScene scene = base;
        bool refused_struct = false;
        try {
          set_scene_number(scene, path, value, "base");
          check_scene(scene, "base");
        } catch (const SceneError&) {
          refused_struct = true;
        }
        CHECK(refused_struct == refused_text);
        if (!refused_struct && !refused_text) CHECK(to_toml(scene) == by_text);
        ++compared;
        refused_both += refused_struct && refused_text;
      }
    }
  }
  CHECK(compared > 400);
  CHECK(refused_both > 50);  // the limits are exercised, not only the happy path
}

TEST_CASE("A value a key's limits refuse is refused, naming the source and the path", "[scene][scene_paths]") {
  BeamScene scene = parse_scene_text(default_insertion_toml(), "built-in");
  try {
    set_scene_number(scene, "implant.sections[0].length_mm", -3.0, "run 12");
    FAIL("a negative length was accepted");
  } catch (const SceneError& e) {
    CHECK(e.key() == "implant.sections[0].length_mm");
    CHECK_THAT(e.what(), Catch::StartsWith("run 12: implant.sections[0].length_mm: must be >= 0.001 mm"));
  }
  CHECK_THROWS_WITH(set_scene_number(scene, "contact.friction", std::nan(""), "run 3"),
                    Catch::Contains("must be a finite number"));
  CHECK_THROWS_WITH(set_scene_number(scene, "implant.elements", 1e12, "run 4"), Catch::Contains("must be >= 1 and <= 100000"));
  CHECK_THROWS_WITH(set_scene_number(scene, "insertion.nothing_mm", 1.0, "run 5"), Catch::Contains("names no number"));
  set_scene_number(scene, "implant.elements", 24.6, "run 6");  // an integer key takes the nearest
  CHECK(scene.implant.elements == 25);
}

TEST_CASE("check_scene refuses what only several keys together make wrong", "[scene][scene_paths]") {
  const BeamScene base = parse_scene_text(default_insertion_toml(), "built-in");
  CHECK_NOTHROW(check_scene(base, "built-in"));
  auto refusal = [&](const std::string& path, double value) {
    BeamScene scene = base;
    set_scene_number(scene, path, value, "run");  // within the key's own limits
    try {
      check_scene(scene, "run");
    } catch (const SceneError& e) {
      return e.key() + ": " + std::string(e.what());
    }
    return std::string("accepted");
  };
  // An implant shorter than the depth the tool pushes it to.
  CHECK_THAT(refusal("implant.sections[0].length_mm", 5.0), Catch::StartsWith("insertion.target_depth_mm: ") &&
                                                              Catch::Contains("would push the tool"));
  // More flat turns than turns.
  CHECK_THAT(refusal("cochlea.flat_turns", 3.9), Catch::StartsWith("cochlea.flat_turns: ") &&
                                                   Catch::Contains("flat_turns = 3.9 must be <= turns"));
  // A lumen wider than the cochlea can hold.
  CHECK_THAT(refusal("cochlea.basal_diameter_mm", 1.0), Catch::Contains("wider than half the basal diameter"));
  // Elements whose dense contact arrays would not fit their budget.
  CHECK_THAT(refusal("implant.elements", 90000), Catch::StartsWith("implant.elements: ") && Catch::Contains("GB"));
  CHECK(refusal("contact.friction", 0.6) == "accepted");
}
