// Tests for studies/io/run_quantities.hpp: each quantity an insertion measures is defined once,
// and the single-run file and a study's record of the same run hold the same numbers under it.

#include "studies/io/run_quantities.hpp"

#include "engine/insertion/scene_geometry.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/io/insertion_output.hpp"
#include "studies/runner/run_record.hpp"
#include "tests/support/cli_runner.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

using namespace cisim;

TEST_CASE("Every quantity a run records has one name, a unit and a description", "[run_quantities]") {
  std::set<std::string> names;
  for (const IncrementQuantity& q : increment_quantities()) {
    INFO(q.name);
    CHECK(names.insert(std::string(q.name)).second);
    CHECK_FALSE(q.units.empty());
    CHECK_FALSE(q.description.empty());
  }
  for (const SummaryQuantity& q : summary_quantities()) {
    INFO(q.name);
    CHECK(names.insert(std::string(q.name)).second);
    CHECK_FALSE(q.units.empty());
    CHECK_FALSE(q.description.empty());
  }
  CHECK(name_with_units(increment_quantity("depth")) == "depth_mm");
  CHECK(name_with_units(increment_quantity("residual")) == "residual");
  CHECK_THROWS_AS(increment_quantity("no_such_quantity"), std::logic_error);
  // The study's summary columns are the run's quantities, then its own three, in the enum's order.
  CHECK(summary_fields()[summary_peak_wall_force_mN].name == "peak_wall_force_mN");
  CHECK(summary_fields()[summary_membrane_beyond_linear_increments].name == "membrane_beyond_linear_increments");
  CHECK(summary_fields()[summary_tool_angle_deg].name == "tool_angle_deg");
  CHECK(trace_fields()[trace_membrane_max_stress_kPa].name == "membrane_max_stress_kPa");
}

TEST_CASE("A run's file and a study's record of it hold the same values under the same names", "[run_quantities]") {
  // The built-in insertion, 8 mm deep: it meets the outer wall past 5 mm.
  std::string text = default_insertion_toml();
  const std::string depth = "target_depth_mm = 20.0";
  REQUIRE(text.find(depth) != std::string::npos);
  text.replace(text.find(depth), depth.size(), "target_depth_mm = 8.0");
  const BeamScene scene = parse_scene_text(text, "built-in");
  const SceneGeometry geometry = build_scene_geometry(scene);
  const InsertionResult result =
      run_insertion(scene, geometry.cochlea, geometry.wall, false, geometry.membrane.get());
  INFO(status_name(result.status) << ": " << result.reason);
  REQUIRE(result.increments.size() > 5);
  REQUIRE(result.has_membrane);
  RunPlan plan;
  const RunRecord record = make_record(plan, scene, result, 0.0);

  cisim::test::TempDir dir;
  write_insertion_result(dir.file("run.h5"), scene, result, "", "test", nullptr, nullptr);
  const h5::Reader file(dir.file("run.h5"));
  const auto summary = summary_quantities();
  for (std::size_t f = 0; f < summary.size(); ++f) {
    const std::string name(summary[f].name);
    INFO(name);
    const double in_file = summary[f].count ? static_cast<double>(file.read_int64_attribute("/insertion", name))
                                            : file.read_double_attribute("/insertion", name);
    CHECK(in_file == record.summary[f]);
  }
  for (int f = 0; f < kTraceFields; ++f) {
    const std::string study_name(trace_fields()[f].name);
    INFO(study_name);
    // The study's trace is the file's column of the quantity it is named after.
    const auto& q = *std::find_if(increment_quantities().begin(), increment_quantities().end(),
                                  [&](const IncrementQuantity& c) { return name_with_units(c) == study_name; });
    const std::string path = "/insertion/" + std::string(q.name);
    CHECK(file.read_string_attribute(path, "units") == std::string(trace_fields()[f].units));
    CHECK(file.read(path) == record.trace.values[f]);
  }
  // Forces in mN in every group: the walls' normal force, increment by increment, per group.
  const std::vector<double> contact_group = file.read("/contact/wall_normal_force");
  const std::vector<double> insertion_group = file.read("/insertion/wall_normal_force");
  CHECK(file.read_string_attribute("/contact/wall_normal_force", "units") == "mN");
  REQUIRE(contact_group.size() == insertion_group.size());
  CHECK(*std::max_element(insertion_group.begin(), insertion_group.end()) > 0.0);
  for (std::size_t i = 0; i < contact_group.size(); ++i) CHECK(contact_group[i] == insertion_group[i]);
}
