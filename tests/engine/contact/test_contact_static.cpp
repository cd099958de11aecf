// The implant against rigid walls, solved by the engine: known answers (a rod on a plane, a
// cantilever stopped by a plane) and the Signorini, Coulomb and balance invariants at every step.
#include "engine/contact/contact_static_solver.hpp"
#include "engine/geometry/mesh_io.hpp"
#include "tests/support/capstan_scene.hpp"
#include "tests/support/shared_data.hpp"
#include "tests/support/test_meshes.hpp"

#include <catch2/catch.hpp>
#include <spdlog/spdlog.h>

#include <cstdlib>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

namespace {

using cisim::ContactSpec;
using cisim::ContactStaticResult;
using cisim::SurfaceIndex;
using cisim::TriangleMesh;
using cisim::test::cylinder_mesh;
using cisim::test::plane_mesh;

/// A straight round rod along +x from `base`, 20 mm, d = 0.5 mm, E = 250 MPa.
cisim::BeamModel rod(const Eigen::Vector3d& base, int elements = 20, double length_mm = 20.0, double diameter_mm = 0.5) {
  cisim::ImplantSpec implant;
  implant.elements = elements;
  implant.sections.push_back({length_mm, diameter_mm, diameter_mm, 250.0, 0.3, 1100.0, Eigen::Vector3d::Zero()});
  cisim::BaseSpec b;
  b.position_mm = base;
  return cisim::build_beam_model(implant, b);
}

/// Every step balances and obeys Signorini and Coulomb to these tolerances. Newton stops when
/// the 2-norm of the nodal residuals is 1e-8 of the force scale; the global balance sums them,
/// so it is bounded by sqrt(nodes) times that.
void check_invariants(const ContactStaticResult& r) {
  const double balance_bound = std::sqrt(static_cast<double>(r.final_state.node_count())) * 1e-8;
  for (const auto& s : r.steps) {
    INFO("load factor " << s.load_factor);
    CHECK(s.force_balance < balance_bound);
    CHECK(s.moment_balance < balance_bound);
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
  INFO(cisim::describe(r.failure));
  REQUIRE(r.converged);
  check_invariants(r);
  const auto& last = r.steps.back();
  // The plane takes the whole load; the clamp takes nothing.
  CHECK(last.wall_force_N.z() == Approx(2e-3).epsilon(1e-9));
  CHECK(last.base_reaction_force_N.norm() < 1e-12);
  CHECK(last.contacts >= 1);
  CHECK(std::abs(last.tip_position_mm.z() - radius) < 1e-7);
}

TEST_CASE("A rod pressed into a V-groove: each wall takes F / (2 cos beta)", "[contact][validation]") {
  // The rod lies in the crease of two walls tilted beta from the horizontal; its centreline is
  // r from both. A downward tip load presses it in; by symmetry each wall takes half the vertical
  // load along its normal. The crease is where a linearisation on the closest facet alone cycles
  // (each update, made against one wall, drives the point through the other); the contact memory
  // keeps both planes.
  const double radius = 0.25, force_N = 2e-3;
  for (double beta_deg : {15.0, 30.0, 45.0}) {
    const double beta = beta_deg * std::numbers::pi / 180.0;
    const SurfaceIndex wall(cisim::test::v_groove_mesh(-5, 30, 2.0, beta));
    const cisim::BeamModel model = rod({0, 0, radius / std::cos(beta)});
    cisim::LoadSpec load;
    load.tip_force_N = {0, 0, -force_N};
    load.steps = 4;
    const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, ContactSpec{}, wall);
    INFO("beta = " << beta_deg << " deg: " << cisim::describe(r.failure));
    REQUIRE(r.converged);
    check_invariants(r);
    double plus_N = 0.0, minus_N = 0.0;  // normal force on the +y wall and on the -y wall
    for (const auto& c : r.final_contacts) (c.normal.y() < 0.0 ? plus_N : minus_N) += c.normal_force_N;
    const double expected_N = force_N / (2.0 * std::cos(beta));
    const double balance_bound = std::sqrt(static_cast<double>(r.final_state.node_count())) * 1e-8;
    INFO("+y wall " << plus_N << " N, -y wall " << minus_N << " N, expected " << expected_N << " N each");
    CHECK(plus_N == Approx(expected_N).epsilon(balance_bound));
    CHECK(minus_N == Approx(expected_N).epsilon(balance_bound));
    CHECK(r.steps.back().base_reaction_force_N.norm() < balance_bound * force_N);
  }
}

TEST_CASE("A rod compressed beyond its free buckling load is held by a tube", "[contact][stress]") {
  // Axial compression of 4 times the clamped-free buckling load pi^2 EI / (4 L^2) buckles the rod
  // against the tube. The tangent of the rod alone is then indefinite (the walls hold the mode),
  // which the solver stabilises; the equilibrium it finds must balance: frictionless walls
  // parallel to the axis take no axial force, so the clamp takes all of it.
  if (std::getenv("CISIM_TEST_DEBUG")) spdlog::set_level(spdlog::level::debug);
  const double tube_radius = 0.6, length_mm = 20.0;  // the rod has radius 0.25 mm
  const cisim::BeamModel model = rod({0, 0, 0}, 40, length_mm);
  const double ei = model.elements.bending_stiffness_N_mm2[0];
  const double critical_N = std::numbers::pi * std::numbers::pi * ei / (4.0 * length_mm * length_mm);
  const SurfaceIndex wall(cylinder_mesh(tube_radius, -5, 30, 48, 70, true, 0));
  cisim::LoadSpec load;
  load.tip_force_N = {-4.0 * critical_N, 0.01 * critical_N, 0};  // a small lateral nudge picks the direction
  load.steps = 20;
  const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, ContactSpec{}, wall);
  INFO(cisim::describe(r.failure));
  REQUIRE(r.converged);
  check_invariants(r);
  int stabilised = 0;
  for (const auto& s : r.steps) stabilised += s.stabilised_iterations;
  const auto& last = r.steps.back();
  INFO("critical load " << critical_N << " N; " << stabilised << " stabilised iterations; "
       << last.contacts << " contacts; tip " << last.tip_position_mm.transpose());
  CHECK(stabilised > 0);
  CHECK(last.contacts >= 1);
  CHECK(last.base_reaction_force_N.x() == Approx(4.0 * critical_N).epsilon(1e-6));
  CHECK(last.tip_position_mm.x() < length_mm);  // it buckled: the tip came back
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
  INFO(cisim::describe(r.failure));
  REQUIRE(r.converged);
  check_invariants(r);
  const auto& last = r.steps.back();
  INFO("wall force " << last.wall_force_N.z() << " N, linear theory " << stop_force << " N");
  CHECK(last.wall_force_N.z() == Approx(stop_force).epsilon(2e-3));
  CHECK(last.tip_position_mm.z() == Approx(radius).margin(1e-6));
  // Before the tip reaches the plane (load factor 0.5) nothing touches.
  CHECK(r.steps.front().contacts == 0);
}

TEST_CASE("A rod pushed along a straight tube against a lateral load needs mu times the load",
          "[contact][validation]") {
  // The rod lies on the tube's bottom facet; a tip load presses it down, the clamp pushes it
  // 1 mm along the tube. At slip the wall's friction, mu N, is all the push has to overcome.
  const double tube_radius = 1.0, radius = 0.25, mu = 0.3, load_N = 2e-3;
  const int facets = 32;
  const double bottom = tube_radius * std::cos(std::numbers::pi / facets);
  TriangleMesh tube = cylinder_mesh(tube_radius, -5, 30, facets, 35, true, 0, -0.5 * std::numbers::pi);
  const SurfaceIndex wall(tube);
  const cisim::BeamModel model = rod({0, 0, -(bottom - radius)});
  cisim::LoadSpec load;
  load.tip_force_N = {0, 0, -load_N};
  load.base_displacement_mm = {1.0, 0, 0};
  load.steps = 10;
  ContactSpec contact;
  contact.friction = mu;
  const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, contact, wall);
  INFO(cisim::describe(r.failure));
  REQUIRE(r.converged);
  check_invariants(r);
  for (const auto& s : r.steps) {
    const double push_N = s.base_reaction_force_N.x();
    INFO("load factor " << s.load_factor << ": push " << push_N << " N, mu N " << mu * s.wall_normal_force_N << " N");
    CHECK(s.wall_normal_force_N == Approx(s.load_factor * load_N).epsilon(1e-9));
    CHECK(push_N == Approx(mu * s.wall_normal_force_N).epsilon(1e-6));
    CHECK(s.slip >= 1);
    CHECK(s.stick == 0);
  }
  CHECK(r.steps.back().base_position_mm.x() == Approx(1.0).epsilon(1e-12));
}

namespace {

/// Pull at the clamp over the tip load in the capstan scene, and the tip's final angle about
/// the post.
std::pair<double, double> capstan_ratio(double stretch, double mu, int elements = 80, double channel_slope_rad = 0.0) {
  const cisim::test::CapstanScene c = cisim::test::capstan_scene(stretch, mu, elements, channel_slope_rad);
  const ContactStaticResult r = cisim::solve_contact_static(c.model, c.load, cisim::SolverSpec{}, c.contact, c.wall);
  INFO("stretch " << stretch << ": " << cisim::describe(r.failure));
  REQUIRE(r.converged);
  check_invariants(r);
  CHECK(r.steps.back().stick == 0);
  const Eigen::Vector3d tip = r.steps.back().tip_position_mm;
  return {-r.steps.back().base_reaction_force_N.y() / c.tip_load_N, std::atan2(tip.y(), tip.x())};
}

}  // namespace

TEST_CASE("A soft rod drawn around a rigid post follows the capstan law", "[contact][validation]") {
  // Sliding back 1 mm takes the tip round from 90 deg to phi_t, where the dead load (along -x)
  // meets the rod at delta = 90 deg - phi_t: the tip's own contact gives a tension
  // T0 (cos delta + mu sin delta) there, and the wrap from 0 to phi_t multiplies it by
  // exp(mu phi_t) (Euler-Eytelwein).
  if (std::getenv("CISIM_TEST_DEBUG")) spdlog::set_level(spdlog::level::debug);
  const double mu = 0.3;
  std::vector<double> error;
  for (double stretch : {0.006, 0.024}) {
    const auto [ratio, tip_angle] = capstan_ratio(stretch, mu);
    const double delta = 0.5 * std::numbers::pi - tip_angle;
    const double expected = (std::cos(delta) + mu * std::sin(delta)) * std::exp(mu * tip_angle);
    error.push_back(ratio / expected - 1.0);
    UNSCOPED_INFO("stretch " << stretch << ": pull / T0 " << ratio << ", tip at " << tip_angle << " rad, capstan "
                  << expected << ", relative error " << error.back());
  }
  // The rod's bending stiffness is what separates it from a string: the error falls with
  // EI / (R^2 T0), and the softer rod follows the string's law to 1e-3.
  CHECK(std::abs(error[1]) < 0.5 * std::abs(error[0]));
  CHECK(std::abs(error[1]) < 1e-3);
}

TEST_CASE("A rod drawn in a V-shaped channel follows the V-belt's capstan law", "[contact][validation]") {
  // The ridge capstan: every collision point presses both faces of the channel, 20 deg off the
  // radial direction, along a ridge of vertices. Each face takes N / (2 cos 20 deg) of the radial
  // load N, so the friction acts as mu / cos(20 deg), 6.4 % more than on the round post: the
  // pull is 3 % above the plain capstan's.
  const double mu = 0.3, slope = 20.0 * std::numbers::pi / 180.0;
  // Plain variables, not a structured binding: clang 14 cannot capture one in the lambda.
  const std::pair<double, double> pull = capstan_ratio(0.024, mu, 40, slope);
  const double ratio = pull.first, tip_angle = pull.second;
  const double delta = 0.5 * std::numbers::pi - tip_angle;
  auto law = [&](double m) { return (std::cos(delta) + m * std::sin(delta)) * std::exp(m * tip_angle); };
  const double v_belt = law(mu / std::cos(slope)), round_post = law(mu);
  INFO("pull / T0 " << ratio << ", tip at " << tip_angle << " rad; V-belt law " << v_belt << ", round post's "
                    << round_post);
  CHECK(std::abs(ratio / v_belt - 1.0) < 3e-3);
  CHECK(ratio / round_post - 1.0 > 0.02);
}

TEST_CASE("One linearisation per step: its error against the coupled solve is measured", "[contact][validation]") {
  // A cantilever bent far (the plane 4 mm, 20 % of its length, below it) onto a plane, in 8 and 32
  // load steps: the single-linearisation mode takes one Newton and one contact solve per step and
  // carries its residual forward.
  const double radius = 0.25, delta = 4.0;
  const cisim::BeamModel model = rod({0, 0, radius + delta}, 40);
  const SurfaceIndex wall(plane_mesh(-5, 30, -5, 5, 0.0));
  cisim::LoadSpec load;
  load.tip_force_N = {0, 0, -6.0 * model.elements.bending_stiffness_N_mm2[0] * delta / 8000.0};
  ContactSpec coupled, single;
  single.mode = "single_linearisation";
  std::vector<double> error;
  for (int steps : {8, 32}) {
    load.steps = steps;
    const ContactStaticResult a = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, coupled, wall);
    const ContactStaticResult b = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, single, wall);
    REQUIRE(a.converged);
    REQUIRE(b.converged);
    const double fa = a.steps.back().wall_force_N.z(), fb = b.steps.back().wall_force_N.z();
    error.push_back(std::abs(fb - fa) / fa);
    UNSCOPED_INFO(steps << " steps: wall force coupled " << fa << " N, single " << fb << " N, relative error "
                  << error.back() << "; final residual " << b.steps.back().final_residual << ", penetration "
                  << b.steps.back().max_penetration_mm << " mm");
  }
  // Finer steps make the one-shot scheme's lag smaller; it is an approximation, never exact here.
  CHECK(error[1] < error[0]);
  CHECK(error[0] > 0.0);
}

TEST_CASE("Stress: a rod pushed into the real segmented cochlea at mu = 0.65 and 1.5", "[contact][stress]") {
  // The BeamAdapter scene's wire (radius 0.44 mm, E 250 MPa) from its start pose (-3, 1.5, 0.3)
  // along +x, here with its whole 20 mm outside and pushed 6 mm in: the mesh is open, has
  // non-manifold edges and large holes. What must hold: no NaN, no explosion, and either an
  // equilibrium that satisfies the invariants or a failure that says why.
  if (std::getenv("CISIM_TEST_DEBUG")) spdlog::set_level(spdlog::level::debug);
  const auto wall_path = cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj");
  if (!wall_path) return;
  const SurfaceIndex wall(cisim::load_mesh(*wall_path));
  for (double mu : {0.65, 1.5}) {
    const cisim::BeamModel model = rod({-23.0, 1.5, 0.3}, 20, 20.0, 0.88);
    cisim::LoadSpec load;
    load.base_displacement_mm = {6.0, 0, 0};
    load.steps = 24;
    ContactSpec contact;
    contact.friction = mu;
    const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, contact, wall);
    const auto& last = r.steps.back();
    UNSCOPED_INFO("mu " << mu << ": " << (r.converged ? "converged" : cisim::describe(r.failure)) << "; " << r.steps.size()
                  << " steps, tip " << last.tip_position_mm.transpose() << " mm, contacts " << last.contacts
                  << ", push " << last.base_reaction_force_N.x() * 1e3 << " mN, queries " << last.queries_made << " made / "
                  << last.queries_skipped << " skipped");
    for (const auto& s : r.steps) {
      CHECK(std::isfinite(s.tip_position_mm.norm()));
      CHECK(s.tip_position_mm.norm() < 100.0);
    }
    if (r.converged) check_invariants(r);
    else CHECK(r.failure.failed());
  }
}

TEST_CASE("A rod on a plane, loaded at an angle, sticks for tan(alpha) < mu and slides beyond",
          "[contact][validation]") {
  // The tip load leans alpha from the plane's normal, along the rod. Stuck, the tip cannot move,
  // the rod does not stretch and the contact carries all of F sin(alpha). Sliding, the contact
  // carries mu F cos(alpha) and the rest stretches the rod: the tip moves by the excess times L / EA.
  const double radius = 0.25, mu = 0.3, force_N = 2e-3, length_mm = 20.0;
  const SurfaceIndex wall(plane_mesh(-5, 30, -5, 5, 0.0));
  const cisim::BeamModel model = rod({0, 0, radius});
  const double ea = model.elements.axial_stiffness_N[0];
  ContactSpec contact;
  contact.friction = mu;
  for (double tan_alpha : {0.5 * mu, 2.0 * mu}) {
    const double alpha = std::atan(tan_alpha);
    cisim::LoadSpec load;
    load.tip_force_N = {force_N * std::sin(alpha), 0, -force_N * std::cos(alpha)};
    load.steps = 4;
    const ContactStaticResult r = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, contact, wall);
    INFO("tan(alpha) = " << tan_alpha << ": " << cisim::describe(r.failure));
    REQUIRE(r.converged);
    check_invariants(r);
    const auto& last = r.steps.back();
    const double tip_move_mm = last.tip_position_mm.x() - length_mm;
    const double friction_N = -last.wall_force_N.x();
    INFO("friction " << friction_N << " N, tip moved " << tip_move_mm << " mm, " << last.stick << " stick, "
         << last.slip << " slip");
    // Newton stops at a relative residual of 1e-8 on the nodal forces, so the wall's share of the
    // load is known to the global balance bound, not better.
    const double balance_bound = std::sqrt(static_cast<double>(r.final_state.node_count())) * 1e-8;
    CHECK(last.wall_normal_force_N == Approx(force_N * std::cos(alpha)).epsilon(balance_bound));
    if (tan_alpha < mu) {
      // Two collision points may share the load, and how they share it is not unique: one of
      // them may sit on its cone. Together they stay inside: friction below mu N.
      CHECK(last.stick >= 1);
      CHECK(friction_N < mu * last.wall_normal_force_N);
      CHECK(friction_N == Approx(force_N * std::sin(alpha)).epsilon(1e-6));
      CHECK(std::abs(tip_move_mm) < 1e-9);
    } else {
      const double excess_N = force_N * (std::sin(alpha) - mu * std::cos(alpha));
      CHECK(last.stick == 0);
      CHECK(friction_N == Approx(mu * force_N * std::cos(alpha)).epsilon(1e-6));
      CHECK(tip_move_mm == Approx(excess_N * length_mm / ea).epsilon(1e-3));
    }
  }
}

TEST_CASE("Far from every wall, collision points are not queried again, mu = 0 has no friction",
          "[contact]") {
  // The plane is 3 mm below a cantilever whose tip sinks 0.1 mm: after the first query every
  // point is provably farther than radius + margin, and its queries are skipped and counted.
  const cisim::BeamModel model = rod({0, 0, 3.25}, 20);
  const SurfaceIndex wall(plane_mesh(-5, 30, -5, 5, 0.0));
  cisim::LoadSpec load;
  load.tip_force_N = {0, 0, -0.1 * 3.0 * model.elements.bending_stiffness_N_mm2[0] / 8000.0};
  load.steps = 5;
  const ContactStaticResult far = cisim::solve_contact_static(model, load, cisim::SolverSpec{}, ContactSpec{}, wall);
  REQUIRE(far.converged);
  long long made = 0, skipped = 0;
  for (const auto& s : far.steps) {
    made += s.queries_made;
    skipped += s.queries_skipped;
    CHECK(s.contacts == 0);
  }
  INFO(made << " queries made in the steps, " << far.start_queries << " at the start, " << skipped << " skipped, "
            << far.collision_points << " points");
  // Each point is queried once, at the start (its first look finds the wall beyond radius +
  // margin + skin), and never in a step.
  CHECK(far.start_queries == far.collision_points);
  CHECK(made == 0);
  CHECK(skipped > 4 * made);

  // The rod on the plane again with mu = 0: contacts press, no friction force anywhere.
  const cisim::BeamModel lying = rod({0, 0, 0.25});
  cisim::LoadSpec lean;
  lean.tip_force_N = {1e-3, 0, -2e-3};
  lean.steps = 2;
  const ContactStaticResult frictionless =
      cisim::solve_contact_static(lying, lean, cisim::SolverSpec{}, ContactSpec{}, wall);
  REQUIRE(frictionless.converged);
  const auto& last = frictionless.steps.back();
  CHECK(last.contacts >= 1);
  CHECK(last.wall_friction_force_N == 0.0);
  // No tangential row exists; the x component is the round-off tilt of edge normals (1e-29).
  INFO("wall force x " << last.wall_force_N.x() << " N");
  CHECK(std::abs(last.wall_force_N.x()) <= 1e-15 * 2e-3);
  CHECK(last.stick == 0);
}
