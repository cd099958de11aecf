/// @file test_run_context.cpp
/// @brief Tests of studies/runner/run_context: a study that varies the membrane builds one
/// geometry per value and keeps at most kGeometryCacheSize of them built; every run still succeeds
/// and gives the same record as with nothing evicted.

#include "studies/runner/run_context.hpp"

#include "studies/design/design.hpp"
#include "studies/design/study.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace cisim;

TEST_CASE("A study over the membrane's modulus keeps a bounded number of geometries built", "[studies][runner]") {
  // 12 moduli: 12 geometries (the key is the [cochlea] and [membrane] text), short runs.
  const std::string text = R"(title = "geometry cache"
seed = 3
[[parameter]]
path = "membrane.youngs_modulus_MPa"
values = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.1]
[[parameter]]
path = "insertion.target_depth_mm"
values = [0.5]
[[parameter]]
path = "implant.elements"
values = [10]
)";
  const StudySpec study = parse_study_text(text, "cache.toml");
  const std::vector<RunPlan> plans = plan_runs(study);
  REQUIRE(plans.size() == 12u);
  StudyRunContext context(study);
  std::vector<RunRecord> first;
  for (const RunPlan& plan : plans) {
    first.push_back(context.run(plan));
    CHECK(context.geometries_kept() <= kGeometryCacheSize);
  }
  CHECK(context.geometries_built() == 12);
  CHECK(context.geometries_kept() == kGeometryCacheSize);
  // The first run's geometry was evicted: it is built again, and its record is the same.
  const RunRecord again = context.run(plans.front());
  CHECK(context.geometries_built() == 13);
  for (const RunRecord& r : first) CHECK(r.reason.find("threw") == std::string::npos);
  CHECK(again.status == first.front().status);
  CHECK(again.reason == first.front().reason);
  CHECK(again.trace.values == first.front().trace.values);  // every increment, bit for bit
}
