// Tests for engine/scene/scene_checks.hpp: the checks that involve several keys, on the structs.

#include "engine/scene/scene_checks.hpp"

#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace cisim;
using namespace cisim::scene_detail;

namespace {

/// Names keys as "<stem>" so that a message shows which keys it names.
std::string bracketed(std::string_view stem) { return "<" + std::string(stem) + ">"; }

}  // namespace

TEST_CASE("The parametric cochlea's several-key checks blame the keys they involve", "[scene][scene_checks]") {
  const CochleaSpec ok;
  CHECK_FALSE(parametric_cochlea_problem(ok, bracketed));

  CochleaSpec c = ok;
  c.flat_turns = c.turns + 0.5;
  auto p = parametric_cochlea_problem(c, bracketed);
  REQUIRE(p);
  CHECK(p->stems.front() == "flat_turns");
  CHECK_THAT(p->reason, Catch::StartsWith("<flat_turns> = ") && Catch::Contains("must be <= <turns>"));

  c = ok;
  c.lumen_height_apex_mm = c.lumen_height_base_mm * 1.5;
  p = parametric_cochlea_problem(c, bracketed);
  REQUIRE(p);
  CHECK(p->stems.front() == "lumen_height_apex");

  c = ok;
  c.basal_diameter_mm = c.width_to_height * c.lumen_height_base_mm * 2.0;  // exactly twice: not below
  p = parametric_cochlea_problem(c, bracketed);
  REQUIRE(p);
  CHECK_THAT(p->reason, Catch::Contains("wider than half the basal diameter"));
  c.basal_diameter_mm *= 1.0001;
  CHECK_FALSE(parametric_cochlea_problem(c, bracketed));

  c = ok;
  c.membrane_width_apex_mm = 10.0;  // wider than the lumen at the apex
  p = parametric_cochlea_problem(c, bracketed);
  REQUIRE(p);
  CHECK(p->stems.front() == "membrane_width_apex");
}

TEST_CASE("The other tables' several-key checks", "[scene][scene_checks]") {
  SolverSpec solver;
  solver.dynamics = false;
  solver.stability_check = true;
  REQUIRE(solver_problem(solver));
  CHECK(solver_problem(solver)->stems.front() == "stability_check");
  solver.stability_check = false;
  CHECK_FALSE(solver_problem(solver));

  CochleaSpec mesh;
  mesh.source = "mesh";
  mesh.entry_tangent = mesh.modiolar_axis;
  REQUIRE(mesh_cochlea_problem(mesh, bracketed));
  CHECK_THAT(mesh_cochlea_problem(mesh, bracketed)->reason, Catch::StartsWith("<entry_tangent> must not be parallel to <modiolar_axis>"));
  mesh.entry_tangent = Eigen::Vector3d::UnitX();
  CHECK_FALSE(mesh_cochlea_problem(mesh, bracketed));

  ContactSpec contact;
  CHECK_FALSE(contact_problem(contact));
  contact.mode = "loose";
  REQUIRE(contact_problem(contact));
  CHECK(contact_problem(contact)->stems.front() == "mode");

  InsertionSpec in;  // guided: the clamp may reach the guide's end, no farther
  in.start_gap_mm = 1.0;
  in.free_length_mm = 3.0;
  in.target_depth_mm = 20.0;
  CHECK_FALSE(insertion_problem(in, 22.0));
  CHECK_THAT(insertion_problem(in, 21.9)->reason, Catch::Contains("out of its guide"));
  in.guide = "none";  // unguided: the clamp may reach the entry
  CHECK_FALSE(insertion_problem(in, 19.0));
  CHECK_THAT(insertion_problem(in, 18.9)->reason, Catch::Contains("into the cochlea"));
  in.guide = "rail";
  CHECK(insertion_problem(in, 25.0)->stems.front() == "guide");
}

TEST_CASE("The contact memory check names the most elements that fit", "[scene][scene_checks]") {
  CHECK_FALSE(contact_memory_problem(400));
  const auto p = contact_memory_problem(20000);
  REQUIRE(p);
  // The largest n with 27 (n+1)^2 doubles within 4 GiB is 4458.
  int most = 1;
  while (contact_memory_bytes(most + 1) <= kContactMemoryBudgetBytes) ++most;
  CHECK(most == 4458);
  CHECK_THAT(*p, Catch::Contains("at most 4458 elements"));
  CHECK_FALSE(contact_memory_problem(most));
  CHECK(contact_memory_problem(most + 1));
}
