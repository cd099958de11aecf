// The implant against rigid walls, solved by the engine: known answers (a rod on a plane, a
// cantilever stopped by a plane) and the Signorini, Coulomb and balance invariants at every step.
#include "engine/contact/contact_static_solver.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

namespace {

using cisim::ContactSpec;
using cisim::ContactStaticResult;
using cisim::SurfaceIndex;
using cisim::TriangleMesh;

/// A rectangle z = height over [x0, x1] x [y0, y1], split in triangles, normal +z (the free side).
TriangleMesh plane_mesh(double x0, double x1, double y0, double y1, double height, int divisions = 4) {
  TriangleMesh m;
  m.name = "plane";
  for (int j = 0; j <= divisions; ++j)
    for (int i = 0; i <= divisions; ++i)
      m.vertices_mm.emplace_back(x0 + (x1 - x0) * i / divisions, y0 + (y1 - y0) * j / divisions, height);
  for (int j = 0; j < divisions; ++j)
    for (int i = 0; i < divisions; ++i) {
      const int a = j * (divisions + 1) + i, b = a + 1, c = a + divisions + 1, d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

/// A straight round rod along +x from `base`, 20 mm, d = 0.5 mm, E = 250 MPa.
cisim::BeamModel rod(const Eigen::Vector3d& base, int elements = 20, double length_mm = 20.0, double diameter_mm = 0.5) {
  cisim::ImplantSpec implant;
  implant.elements = elements;
  implant.sections.push_back({length_mm, diameter_mm, diameter_mm, 250.0, 0.3, 1100.0, Eigen::Vector3d::Zero()});
  cisim::BaseSpec b;
  b.position_mm = base;
  return cisim::build_beam_model(implant, b);
}

/// Every step balances and obeys Signorini and Coulomb to these tolerances.
void check_invariants(const ContactStaticResult& r) {
  for (const auto& s : r.steps) {
    INFO("load factor " << s.load_factor);
    CHECK(s.force_balance < 1e-8);
    CHECK(s.moment_balance < 1e-8);
    CHECK(s.max_penetration_mm < 1e-6);
    CHECK(s.max_cone_violation < 1e-8);
    CHECK(s.contact_converged);
  }
}

}  // namespace

TEST_CASE("A rod lying on a plane carries a tip load entirely by contact", "[contact][validation]") {
  const double radius = 0.25;
  const SurfaceIndex wall(plane_mesh(-5, 30, -5, 5, 0.0));
  const cisim::BeamModel model = rod({0, 0, radius});
  cisim::LoadSpec load;
  load.tip_force_N = {0, 0, -2e-3};
  load.steps = 4;
  const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, ContactSpec{}, wall);
  INFO(r.failure_reason);
  REQUIRE(r.converged);
  check_invariants(r);
  const auto& last = r.steps.back();
  // The plane takes the whole load; the clamp takes nothing.
  CHECK(last.wall_force_N.z() == Approx(2e-3).epsilon(1e-9));
  CHECK(last.base_reaction_force_N.norm() < 1e-12);
  CHECK(last.contacts >= 1);
  CHECK(std::abs(last.tip_position_mm.z() - radius) < 1e-7);
}

TEST_CASE("A cantilever stopped by a plane below its tip shares the load with the clamp", "[contact][validation]") {
  // Linear theory: the free tip would sink P L^3 / 3EI; with a stop at depth delta the plane
  // carries P - 3 EI delta / L^3. Here delta is 1 % of L, so geometric effects are ~1e-4.
  const double radius = 0.25, length = 20.0, delta = 0.2;
  const cisim::BeamModel model = rod({0, 0, radius + delta}, 40);
  const double ei = model.elements.bending_stiffness_N_mm2[0];
  const double stop_force = 3.0 * ei * delta / (length * length * length);
  const SurfaceIndex wall(plane_mesh(-5, 30, -5, 5, 0.0));
  cisim::LoadSpec load;
  load.tip_force_N = {0, 0, -2.0 * stop_force};  // twice what reaches the plane
  load.steps = 8;
  const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, ContactSpec{}, wall);
  INFO(r.failure_reason);
  REQUIRE(r.converged);
  check_invariants(r);
  const auto& last = r.steps.back();
  INFO("wall force " << last.wall_force_N.z() << " N, linear theory " << stop_force << " N");
  CHECK(last.wall_force_N.z() == Approx(stop_force).epsilon(2e-3));
  CHECK(last.tip_position_mm.z() == Approx(radius).margin(1e-6));
  // Before the tip reaches the plane (load factor 0.5) nothing touches.
  CHECK(r.steps.front().contacts == 0);
}
