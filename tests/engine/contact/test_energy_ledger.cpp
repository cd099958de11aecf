/// @file test_energy_ledger.cpp
/// @brief Tests of engine/contact/energy_ledger through the built-in insertion, run as a user runs
/// it: the tool's work is the trapezoid of its force over its advance, and the implant holds at
/// most that work: nearly all of it without friction (the rigid walls do no work), less with.

#include "engine/geometry/cochlea.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/insertion/insertion.hpp"
#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <regex>
#include <string>

namespace {

using namespace cisim;

/// The built-in insertion (its calibrated array, its guide, to 20 mm) at friction mu.
InsertionResult built_in_insertion(double mu) {
  const std::string text = std::regex_replace(default_insertion_toml(), std::regex("\nfriction = [^\n]*"),
                                              fmt::format("\nfriction = {}", mu), std::regex_constants::format_first_only);
  const BeamScene scene = parse_scene_text(text, "test.toml");
  const CochleaModel cochlea = build_cochlea(scene.cochlea);
  const SurfaceIndex wall(cochlea.wall);
  return run_insertion(scene, cochlea, wall);
}

}  // namespace

TEST_CASE("The tool's work is its force over its advance, and a frictionless insertion keeps nearly all of it",
          "[contact][energy]") {
  const InsertionResult r = built_in_insertion(0.0);
  INFO(status_name(r.status) << ": " << r.reason);
  REQUIRE(r.status == InsertionStatus::complete);
  REQUIRE(r.increments.size() > 40);
  // The clamp moves along the insertion axis only, so its work is the axial force's integral over
  // the depth, the trapezoid of the two outputs (the ledger takes the whole wrench, in 3D).
  double work_mJ = 0.0, prev_depth = 0.0, prev_force = 0.0, min_kept = 1.0;
  for (const InsertionIncrement& i : r.increments) {
    work_mJ += 0.5 * (prev_force + i.insertion_force_N) * (i.depth_mm - prev_depth);
    prev_depth = i.depth_mm;
    prev_force = i.insertion_force_N;
    CHECK(i.input_work_mJ == Approx(work_mJ).epsilon(1e-9).margin(1e-15));
    CHECK(i.stored_energy_mJ >= -1e-12);
    CHECK(i.stored_energy_mJ <= i.input_work_mJ + 1e-12);  // not more than was put in
    if (i.input_work_mJ > 1e-3) min_kept = std::min(min_kept, i.stored_energy_mJ / i.input_work_mJ);
  }
  // Rigid frictionless walls do no work: the implant and the guide hold what the tool put in, less
  // what the trapezoid overestimates on a stiffening curve and the few dynamic steps damp
  // (0.925 to 0.972 of it measured past 1 uJ).
  INFO("the least kept past 1 uJ: " << min_kept);
  CHECK(min_kept > 0.9);
  CHECK(r.solve.energy_checks == static_cast<int>(r.solve.steps.size()));
  CHECK(r.solve.max_energy_ratio <= 1.0);
}

TEST_CASE("Friction takes its share of the tool's work", "[contact][energy]") {
  const InsertionResult smooth = built_in_insertion(0.0), rough = built_in_insertion(0.25);
  REQUIRE(smooth.status == InsertionStatus::complete);
  REQUIRE(rough.status == InsertionStatus::complete);
  const InsertionIncrement &s = smooth.increments.back(), &g = rough.increments.back();
  INFO("kept at 20 mm: " << s.stored_energy_mJ / s.input_work_mJ << " frictionless, " << g.stored_energy_mJ / g.input_work_mJ
                         << " at mu 0.25; work " << s.input_work_mJ << " and " << g.input_work_mJ << " mJ");
  // The rough push does more work, and keeps less than half of it (0.28 measured).
  CHECK(g.input_work_mJ > 1.5 * s.input_work_mJ);
  CHECK(g.stored_energy_mJ < 0.5 * g.input_work_mJ);
  CHECK(g.stored_energy_mJ / g.input_work_mJ < s.stored_energy_mJ / s.input_work_mJ);
}
