/// @file test_insertion.cpp
/// @brief The insertion through the user's path (scene text -> parser -> cochlea -> run): the
/// tool's pose, the outcomes, and the physical trends of issue 5 with numbers that could fail.

#include "engine/geometry/cochlea.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/insertion/insertion.hpp"
#include "engine/insertion/scene_geometry.hpp"
#include "engine/scene/scene.hpp"
#include "tests/support/insertion_checks.hpp"
#include "tests/support/shared_data.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <regex>
#include <string>
#include <utility>
#include <vector>

namespace {

using namespace cisim;

/// The built-in insertion with some of its keys changed (key = value lines replaced). These tests
/// were written for, and check, the push of a clamped base with no guide (guide = "none"), which
/// stays available; the guided tool has its own tests (built_in_guided). They keep the array they
/// were written for, the seed's 250 MPa (studies/scenes/seed_array_builtin_cochlea.toml), not the
/// built-in array's calibrated 10 MPa.
std::string built_in_with(double mu, double angle_deg, double azimuth_deg, double depth_mm, int elements = 50,
                          double step_mm = 0.25, const std::string& guide = "none") {
  std::string text = std::regex_replace(default_insertion_toml(), std::regex("\nyoungs_modulus_MPa = [^\n]*"),
                                        "\nyoungs_modulus_MPa = 250.0", std::regex_constants::format_first_only);
  auto set = [&](const std::string& key, const std::string& value) {
    const std::regex line("\n" + key + " = [^\n]*");
    REQUIRE(std::regex_search(text, line));
    text = std::regex_replace(text, line, "\n" + key + " = " + value);
  };
  set("friction", fmt::format("{}", mu));
  set("angle_deg", fmt::format("{}", angle_deg));
  set("azimuth_deg", fmt::format("{}", azimuth_deg));
  set("target_depth_mm", fmt::format("{}", depth_mm));
  set("elements", fmt::format("{}", elements));
  set("step_mm", fmt::format("{}", step_mm));
  set("guide", fmt::format("\"{}\"", guide));
  return text;
}

/// Parses and runs an insertion scene.
InsertionResult insert(const BeamScene& scene) {
  // As `cisim run` does: the walls and, where the scene has one, the membrane, which closes the
  // wall's open strip under the basilar membrane. Without it an array that turns toward the
  // membrane finds a gap no user's run has.
  const SceneGeometry geometry = build_scene_geometry(scene);
  return run_insertion(scene, geometry.cochlea, geometry.wall, false, geometry.membrane.get());
}

InsertionResult insert(const std::string& text) { return insert(parse_scene_text(text, "test.toml")); }

/// The insertion force at `depth_mm`, linearly interpolated between increments.
double force_at(const InsertionResult& r, double depth_mm) {
  REQUIRE(!r.increments.empty());
  REQUIRE(r.increments.back().depth_mm >= depth_mm - 1e-12);
  double prev_d = 0.0, prev_f = 0.0;
  for (const InsertionIncrement& i : r.increments) {
    if (i.depth_mm >= depth_mm) {
      const double w = (depth_mm - prev_d) / (i.depth_mm - prev_d);
      return prev_f + w * (i.insertion_force_N - prev_f);
    }
    prev_d = i.depth_mm;
    prev_f = i.insertion_force_N;
  }
  return prev_f;
}

/// The invariants of every increment (tests/support/insertion_checks.hpp).
void check_invariants(const BeamScene& scene, const InsertionResult& r) { cisim::test::check_insertion_invariants(scene, r); }

}  // namespace

TEST_CASE("Insertion pose: the axis makes the insertion angle with the entry tangent", "[insertion]") {
  const BeamScene scene = parse_scene_text(default_insertion_toml(), "built-in");
  const CochleaModel cochlea = build_cochlea(scene.cochlea);
  const Eigen::Vector3d& t = cochlea.entry_tangent;
  for (double angle : {0.0, 30.0, 85.0}) {
    for (double azimuth : {0.0, 90.0, -90.0, 180.0}) {
      InsertionSpec spec = scene.insertion;
      spec.angle_deg = angle;
      spec.azimuth_deg = azimuth;
      const InsertionPose pose = insertion_pose(cochlea, spec, 25.0);
      INFO("angle " << angle << " azimuth " << azimuth);
      CHECK(std::acos(std::clamp(pose.axis.dot(t), -1.0, 1.0)) * 180.0 / std::numbers::pi ==
            Approx(angle).margin(1e-9));
      // The tip starts at the entry point, the tool 25 mm behind it on the axis.
      CHECK((pose.base_position_mm + 25.0 * pose.axis - cochlea.entry_point_mm).norm() < 1e-12);
      CHECK(std::abs(pose.base_normal.dot(pose.axis)) < 1e-12);
    }
  }
  // Azimuth 0 puts the tool outside the spiral (on the side of t x m, away from the modiolus:
  // at the entry point it points outward), azimuth 180 inside, azimuth 90 on the apex side.
  const Eigen::Vector3d m_perp = (cochlea.modiolar_axis - cochlea.modiolar_axis.dot(t) * t).normalized();
  const Eigen::Vector3d e_out = t.cross(m_perp);
  CHECK(e_out.dot(cochlea.entry_point_mm - cochlea.modiolus_origin_mm) > 0.0);
  auto tool_side = [&](double azimuth) -> Eigen::Vector3d {  // a vector, not an expression of a temporary
    InsertionSpec spec = scene.insertion;
    spec.angle_deg = 45.0;
    spec.azimuth_deg = azimuth;
    return insertion_pose(cochlea, spec, 5.0).base_position_mm - cochlea.entry_point_mm;
  };
  CHECK(tool_side(0.0).dot(e_out) == Approx(5.0 * std::sin(std::numbers::pi / 4)));
  CHECK(tool_side(180.0).dot(e_out) == Approx(-5.0 * std::sin(std::numbers::pi / 4)));
  CHECK(tool_side(90.0).dot(m_perp) == Approx(5.0 * std::sin(std::numbers::pi / 4)));
}

TEST_CASE("A frictionless aligned insertion into the built-in cochlea completes, balanced", "[insertion]") {
  const BeamScene scene = parse_scene_text(built_in_with(0.0, 0.0, 0.0, 9.0), "test.toml");
  const InsertionResult r = insert(scene);
  INFO(r.reason);
  REQUIRE(r.status == InsertionStatus::complete);
  CHECK(r.depth_mm == Approx(9.0));
  // Past the hook and into the basal turn: the tip has swept more than 90 deg about the modiolus.
  CHECK(r.angular_depth_deg > 90.0);
  // The array meets the lateral wall of the basal turn: tens of mN, not nothing and not off the scale.
  CHECK(r.peak_insertion_force_N > 0.005);
  CHECK(r.peak_insertion_force_N < 0.1);
  check_invariants(scene, r);
}

TEST_CASE("The built-in insertion at mu = 0.25 needs no step cut and few Newton iterations", "[insertion][contact]") {
  // The pushed implant is past its free buckling load, so its tangent needs the walls' stiffness.
  // Given to every contact within the margin, that stiffness held back open and slipping contacts:
  // Newton converged linearly, 17 increments used all 30 iterations and were cut, and 232 contact
  // solves hit the 1000-sweep cap. Now only pressed contacts get it.
  const BeamScene scene = parse_scene_text(built_in_with(0.25, 0.0, 0.0, 8.5), "test.toml");
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << ": " << r.reason);
  REQUIRE(r.status == InsertionStatus::complete);
  int cuts = 0, worst_newton = 0, unconverged_solves = 0;
  for (const ContactStepRecord& s : r.solve.steps) {
    cuts += s.cuts_before;
    worst_newton = std::max(worst_newton, s.newton_iterations);
    unconverged_solves += s.contact_converged ? 0 : 1;
  }
  INFO(r.solve.steps.size() << " increments, " << cuts << " cuts, at most " << worst_newton << " Newton iterations");
  CHECK(cuts == 0);
  CHECK(worst_newton <= 15);
  CHECK(unconverged_solves == 0);
  check_invariants(scene, r);
}

TEST_CASE("A contact tolerance far below the balanced residual still converges, to the same insertion", "[insertion][contact]") {
  // The contact solve of an iterate far from balance stops at a hundredth of its residual; one of
  // an iterate already balanced must solve to the scene's tolerance. At 1e-9 and 1e-10 every solve
  // of the built-in insertion stayed loose against its balanced residual of 4.3e-7, and it failed
  // at its first contact (4.6 mm): "no dynamic step ... the last contact forces solved loosely".
  const std::string base = default_insertion_toml();
  const auto with_tolerance = [&](const std::string& tolerance) {
    const std::regex line("\ntolerance = [^\n]*");
    REQUIRE(std::regex_search(base, line));
    std::string text = std::regex_replace(base, line, "\ntolerance = " + tolerance);
    return std::regex_replace(text, std::regex("\ntarget_depth_mm = [^\n]*"), "\ntarget_depth_mm = 8.0");
  };
  const InsertionResult scene_default = insert(with_tolerance("1e-6"));
  REQUIRE(scene_default.status == InsertionStatus::complete);
  for (const char* tolerance : {"1e-9", "1e-10"}) {
    const BeamScene scene = parse_scene_text(with_tolerance(tolerance), "test.toml");
    REQUIRE(scene.contact.tolerance == Approx(std::stod(tolerance)));
    const InsertionResult r = insert(scene);
    INFO("contact tolerance " << tolerance << ": " << status_name(r.status) << ": " << r.reason);
    REQUIRE(r.status == InsertionStatus::complete);
    CHECK(r.peak_insertion_force_N > 1e-3);  // 8 mm are past the first contact (2.4 mN of push)
    CHECK(r.peak_wall_force_N > 1e-3);
    CHECK(r.peak_insertion_force_N == Approx(scene_default.peak_insertion_force_N).epsilon(1e-4));
    check_invariants(scene, r);
  }
}

TEST_CASE("The insertion force rises with depth and with friction", "[insertion]") {
  const BeamScene frictionless = parse_scene_text(built_in_with(0.0, 0.0, 0.0, 7.5), "test.toml");
  const BeamScene rough = parse_scene_text(built_in_with(0.25, 0.0, 0.0, 7.5), "test.toml");
  const InsertionResult r0 = insert(frictionless), r25 = insert(rough);
  REQUIRE(r0.status == InsertionStatus::complete);
  REQUIRE(r25.status == InsertionStatus::complete);
  // Before the tip reaches the lateral wall the array moves freely.
  CHECK(std::abs(force_at(r25, 4.0)) < 1e-6);
  // Then the force grows with every millimetre.
  CHECK(force_at(r25, 6.5) > force_at(r25, 6.0));
  CHECK(force_at(r25, 7.0) > force_at(r25, 6.5));
  CHECK(force_at(r25, 7.5) > force_at(r25, 7.0));
  // Friction adds to it: more than a quarter more at mu = 0.25.
  CHECK(force_at(r25, 7.5) > 1.25 * force_at(r0, 7.5));
  check_invariants(rough, r25);
}

TEST_CASE("A wide insertion angle presses the walls harder than an aligned one", "[insertion]") {
  // The seed's Fig. 7 trend: at 45 deg the straight array meets the entrance wall at once.
  const InsertionResult aligned = insert(built_in_with(0.25, 0.0, 0.0, 2.5));
  const InsertionResult wide = insert(built_in_with(0.25, 45.0, 0.0, 2.5));
  REQUIRE(aligned.status == InsertionStatus::complete);
  REQUIRE(wide.status == InsertionStatus::complete);
  CHECK(aligned.peak_wall_force_N < 1e-6);
  CHECK(wide.peak_wall_force_N > 0.005);
}

TEST_CASE("A high friction coefficient jams the insertion short of its depth", "[insertion]") {
  // Jammed, the implant either stalls at the tip (blocked) or gives way outside (buckled): both
  // are the insertion stopped by friction, not by the solver.
  const InsertionResult r = insert(built_in_with(1.0, 0.0, 0.0, 9.0));
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  CHECK((r.status == InsertionStatus::blocked || r.status == InsertionStatus::buckled_outside));
  CHECK(r.depth_mm < 9.0);
  // ... while at mu = 0 the same insertion completes (the test above).
}

TEST_CASE("Refining the push increment and the elements converges the peak insertion force", "[insertion]") {
  // (50 elements, 0.25 mm) against (100 elements, 0.125 mm), frictionless to 8 mm.
  const InsertionResult coarse = insert(built_in_with(0.0, 0.0, 0.0, 8.0, 50, 0.25));
  const InsertionResult fine = insert(built_in_with(0.0, 0.0, 0.0, 8.0, 100, 0.125));
  REQUIRE(coarse.status == InsertionStatus::complete);
  REQUIRE(fine.status == InsertionStatus::complete);
  const double change = std::abs(coarse.peak_insertion_force_N - fine.peak_insertion_force_N) / fine.peak_insertion_force_N;
  INFO("peak " << 1e3 * coarse.peak_insertion_force_N << " mN -> " << 1e3 * fine.peak_insertion_force_N << " mN");
  CHECK(change < 0.03);
  // Two more halvings and doublings: each change is smaller than the one before, the last under
  // 1 %. On the 64-segment wall: 1.76 %, 1.12 %, 0.81 % (25.39, 25.84, 26.13, 25.92 mN). The peak
  // oscillates as collision points pass the wall's facets, so only the changes shrink: on the old
  // 24-segment wall the 200-element step was 0.02 % and the 400-element one 0.50 % again.
  const InsertionResult finer = insert(built_in_with(0.0, 0.0, 0.0, 8.0, 200, 0.0625));
  const InsertionResult finest = insert(built_in_with(0.0, 0.0, 0.0, 8.0, 400, 0.03125));
  REQUIRE(finer.status == InsertionStatus::complete);
  REQUIRE(finest.status == InsertionStatus::complete);
  const double next = std::abs(fine.peak_insertion_force_N - finer.peak_insertion_force_N) / finer.peak_insertion_force_N;
  const double last = std::abs(finer.peak_insertion_force_N - finest.peak_insertion_force_N) / finest.peak_insertion_force_N;
  INFO("-> " << 1e3 * finer.peak_insertion_force_N << " mN -> " << 1e3 * finest.peak_insertion_force_N << " mN");
  CHECK(next < change);
  CHECK(last < next);
  CHECK(last < 0.01);
}

TEST_CASE("The insertion into the real segmented cochlea ends with an outcome, not a failure", "[insertion]") {
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  const BeamScene scene =
      parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/insert_into_beamadapter_cochlea.toml");
  const InsertionResult r = insert(scene);
  INFO(r.reason);
  CHECK(r.status != InsertionStatus::failed);
  CHECK(r.depth_mm > 1.0);
  check_invariants(scene, r);
}

/// BeamAdapter's scene in the CT cochlea with one run of the 1024-run stress map
/// (studies/scenes/stress_beamadapter_1024_study.toml, `cisim design ... --run-scene N`): its
/// array (elements, diameters base to tip, modulus), tool pose, increment, friction and membrane.
BeamScene ct_stress_run(int elements, double base_diameter_mm, double tip_diameter_mm, double modulus_MPa,
                        double angle_deg, double azimuth_deg, double step_mm, double mu, double membrane_MPa) {
  BeamScene scene =
      parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/insert_into_beamadapter_cochlea.toml");
  scene.implant.elements = elements;
  scene.implant.sections[0].diameter_start_mm = base_diameter_mm;
  scene.implant.sections[0].diameter_end_mm = tip_diameter_mm;
  scene.implant.sections[0].youngs_modulus_MPa = modulus_MPa;
  scene.insertion.angle_deg = angle_deg;
  scene.insertion.azimuth_deg = azimuth_deg;
  scene.insertion.step_mm = step_mm;
  scene.contact.friction = mu;
  scene.contact.margin_mm = 0.16;
  scene.membrane.youngs_modulus_MPa = membrane_MPa;
  return scene;
}

TEST_CASE("A tip 0.05 mm before a wall of the CT cochlea is not carried through it by a 0.58 mm step", "[insertion]") {
  // Run 25 of the 1024-run CT map: the rigid predictor of a 0.576 mm step took the tip, 46 um
  // before a wall facing it, 0.5 mm on, where the closest facet had the tip on its free side:
  // it had tunnelled, and the state held 2.57e-5 mJ against 2.55e-7 mJ put in (refused as
  // implausible). The step is now shortened so that no point's centre passes a wall it has seen.
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  const BeamScene scene = ct_stress_run(41, 0.9186, 0.5179, 174.79, 22.860, -1.661, 0.57596, 0.10867, 0.05636);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  CHECK(r.status != InsertionStatus::failed);
  CHECK(r.solve.steps_shortened_before_walls > 0);
  CHECK(r.depth_mm > 2.0);  // past the wall it met at 1.1 mm
  check_invariants(scene, r);
}

TEST_CASE("A state holding more energy than a long step's ledger put in is retried at half the step", "[insertion]") {
  // Run 207 of the 1024-run CT map: a 1.3 mm array at mu 0.0075 sliding over an open rim of the
  // mesh hands its contact from one point to the next within a 0.2 mm step; the trapezoid of the
  // clamp's force then errs by as much as the energies held (1.155e-5 against 6.83e-6 mJ at
  // 2.2 mm, refused). Halved, the step's state balances its ledger and the run goes on.
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  const BeamScene scene = ct_stress_run(18, 1.3633, 1.3015, 9.6094, 44.394, 0.1157, 0.20256, 0.0074951, 18.027);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  CHECK(r.status != InsertionStatus::failed);
  CHECK(r.solve.energy_cuts > 0);
  CHECK(r.depth_mm > 2.3);
  CHECK(r.solve.max_energy_ratio <= 1.5);
  check_invariants(scene, r);
}

TEST_CASE("A straight array laid behind the CT cochlea's outer face is refused at placement", "[insertion]") {
  // Run 439 of the 1024-run CT map: at 84 deg the straight array, 2.4 mm thick at the tip, lay
  // 2.1 mm behind the lumen mesh's outer face (the bone round the cochlea, not the middle ear),
  // beyond its radius from the face, so the placement check, which looked only that far, let it
  // start there: the first contact solve met 3.4 mm of penetration and diverged (failed).
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  const BeamScene scene = ct_stress_run(13, 0.5143, 2.4226, 2379.9, 83.857, -0.1698, 0.041573, 0.65041, 2.9509);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  CHECK(r.status == InsertionStatus::blocked);
  CHECK(r.depth_mm == 0.0);
  CHECK(r.reason.find("cannot be placed") != std::string::npos);
  CHECK(r.reason.find("mm behind the wall") != std::string::npos);
  CHECK(r.increments.empty());
}

TEST_CASE("A tip that slides off the CT cochlea's entrance is stopped once it has left the mesh's bounds", "[insertion]") {
  // Run 618 of the 1024-run CT map: a stiff 2.6 mm array at 82 deg misses the round window and
  // goes 12 mm on through what the lumen mesh leaves out (the bone), until its shaft met a face
  // of the mesh from behind, 3.5 mm deep: no time step converged there (failed). 415 runs of the
  // map went to the target depth so and ended "not inside the cochlea". Stopped where the tip
  // has gone a diameter farther from the mesh's bounding box than it started, it is blocked.
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  const BeamScene scene = ct_stress_run(24, 2.5948, 0.61983, 13848.67, 81.5887, 0.034532, 0.095586, 0.67541, 28.285);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  REQUIRE(r.status == InsertionStatus::blocked);
  CHECK(r.reason.find("the tip has left the cochlea") != std::string::npos);
  // It starts 0.943 mm outside the bounds (the scene's entry point lies before the mesh) and is
  // stopped within an increment of 0.943 + 0.620 mm: at 3.8 mm of 20, long before the wall behind.
  const InsertionIncrement& last = r.increments.back();
  CHECK(r.depth_mm < 5.0);
  CHECK(r.depth_mm > 1.0);
  const double before_mm = r.increments.size() > 1 ? r.increments[r.increments.size() - 2].depth_mm : 0.0;
  CHECK(last.depth_mm - before_mm < 0.1);
  check_invariants(scene, r);
}

TEST_CASE("SOFA's scene, fed at the entry point, goes all the way frictionless", "[insertion][sofa]") {
  // Issue 15: the wire of BeamAdapter's scene into the real segmented wall (open, non-manifold,
  // with doubled sheets), fed out at the entry. It used to fail at 3.7 mm.
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  BeamScene scene = parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/sofa_beamadapter_scene.toml");
  scene.contact.friction = 0.0;
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  REQUIRE(r.status == InsertionStatus::complete);
  CHECK(r.depth_mm == Approx(20.0));
  CHECK(std::abs(r.angular_depth_deg) > 270.0);
  // The push of a stiff wire (EI = 7.36 N mm^2) bent to curvatures of 1/3 to 1/1 mm^-1:
  // EI kappa^2 / 2 = 0.41 to 3.7 N.
  CHECK(r.peak_insertion_force_N > 0.41);
  CHECK(r.peak_insertion_force_N < 3.7);
  check_invariants(scene, r);
}

TEST_CASE("[insertion] refuses a depth that would push the tool into the cochlea, naming the key", "[insertion]") {
  try {
    (void)parse_scene_text(built_in_with(0.25, 0.0, 0.0, 26.0), "deep.toml");
    FAIL("accepted");
  } catch (const SceneError& e) {
    CHECK(e.key() == "insertion.target_depth_mm");
    CHECK(std::string(e.what()).find("deep.toml:") == 0);
  }
  try {
    (void)parse_scene_text(built_in_with(0.25, 95.0, 0.0, 5.0), "steep.toml");
    FAIL("accepted");
  } catch (const SceneError& e) {
    CHECK(e.key() == "insertion.angle_deg");
  }
  try {  // the insertion places and moves the tool: a [load] beside it would be silently ignored
    (void)parse_scene_text(built_in_with(0.25, 0.0, 0.0, 5.0) + "\n[load]\nsteps = 4\n", "both.toml");
    FAIL("accepted");
  } catch (const SceneError& e) {
    CHECK(e.key() == "load");
    CHECK(std::string(e.what()).find("set by [insertion]") != std::string::npos);
  }
}

/// The same scene with the entrance an open end, as before the bone round the window was built.
std::string with_open_entrance(std::string text) {
  const std::string source = "\nsource = \"parametric\"";
  const std::size_t at = text.find(source);
  REQUIRE(at != std::string::npos);
  return text.insert(text.find('\n', at + 1), "\nround_window_bone_mm = 0.0");
}

TEST_CASE("With bone round the window a steep array goes in, an open entrance's rim made it buckle out",
          "[insertion][guide]") {
  // The built-in array at 70 deg from outside the spiral, mu 0.1, pushed 8 mm. An open mesh's rim
  // has a one-sided normal: it takes the middle ear beside the rim for bone (next test), and the
  // array, which lies there on its way in at this angle, meets a wall that is not there. Measured:
  // with the bone, complete at 8 mm with a 7.0 mN peak push; with the entrance open, buckled
  // outside at 5.75 mm, pushing 43.8 mN. (At 60 deg, where this test was made, the open rim
  // buckled the array at 7.5 mm before the guide tube's penalty was made continuous; since, the
  // array slides past the rim there, as it does at 55, 58 and 65 deg. 62, 68 and 70 deg buckle;
  // 70 deg did with the old penalty too, at 5.75 mm and 43.0 mN.)
  std::string text = default_insertion_toml();
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"friction", "0.1"},
                                   {"angle_deg", "70.0"},
                                   {"azimuth_deg", "0.0"},
                                   {"target_depth_mm", "8.0"}}) {
    const std::regex line("\n" + key + " = [^\n]*");
    REQUIRE(std::regex_search(text, line));
    text = std::regex_replace(text, line, "\n" + key + " = " + value);
  }
  const BeamScene bone = parse_scene_text(text, "bone.toml"), open = parse_scene_text(with_open_entrance(text), "open.toml");
  REQUIRE(bone.cochlea.round_window_bone_mm == 3.0);
  REQUIRE(open.cochlea.round_window_bone_mm == 0.0);
  const InsertionResult in = insert(bone), out = insert(open);
  INFO("bone: " << status_name(in.status) << " at " << in.depth_mm << " mm, peak " << 1e3 * in.peak_insertion_force_N
                << " mN: " << in.reason);
  INFO("open: " << status_name(out.status) << " at " << out.depth_mm << " mm, peak " << 1e3 * out.peak_insertion_force_N
                << " mN: " << out.reason);
  check_invariants(bone, in);
  CHECK(in.status == InsertionStatus::complete);
  CHECK(in.peak_insertion_force_N < 0.010);
  CHECK(out.status == InsertionStatus::buckled_outside);
  CHECK(out.peak_insertion_force_N > 5.0 * in.peak_insertion_force_N);
}

TEST_CASE("An open entrance's rim takes the middle ear beside it for bone, the bone round the window does not",
          "[insertion][geometry]") {
  // Points 0.2 mm behind the window's plane, 0.2 mm radially beyond its rim, all round it: the
  // middle ear, where an array coming in at a steep angle lies. An open rim's pseudo-normal is
  // its one lumen face's, pointing to the axis, so these points lie "behind" it: inside bone.
  CochleaSpec spec;
  const CochleaModel closed = generate_cochlea(spec);
  spec.round_window_bone_mm = 0.0;
  const CochleaModel open = generate_cochlea(spec);
  const SurfaceIndex closed_wall(closed.wall), open_wall(open.wall);
  const Eigen::Vector3d c = closed.entry_point_mm, t = closed.entry_tangent;
  int open_behind = 0, closed_behind = 0, samples = 0;
  for (int j = 0; j <= spec.segments_around; ++j) {  // the window's wall points
    const Eigen::Vector3d rim = closed.wall.vertices_mm[j];
    const Eigen::Vector3d q = rim + 0.2 * (rim - c).normalized() - 0.2 * t;
    const SurfaceHit a = open_wall.closest_point(q, 1.0), b = closed_wall.closest_point(q, 1.0);
    REQUIRE(a.found);
    REQUIRE(b.found);
    ++samples;
    open_behind += a.signed_distance_mm < 0.0 ? 1 : 0;
    closed_behind += b.signed_distance_mm < 0.0 ? 1 : 0;
  }
  INFO(open_behind << " of " << samples << " taken for bone with the entrance open, " << closed_behind << " with the bone");
  CHECK(open_behind == samples);
  CHECK(closed_behind == 0);
}

TEST_CASE("The tool's guide tube holds the array on the axis, and its reaction closes the balance", "[insertion][guide]") {
  // At 30 deg the array leaves the guide 3 mm before the entry and meets the entrance wall at
  // an angle: the wall pushes it sideways, and the guide's end takes the moment.
  const BeamScene scene = parse_scene_text(built_in_with(0.25, 30.0, 0.0, 3.0, 50, 0.25, "tube"), "guided.toml");
  const CochleaModel cochlea = build_cochlea(scene.cochlea);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  REQUIRE(!r.solve.steps.empty());
  check_invariants(scene, r);
  const double bound = std::sqrt(scene.implant.elements + 1.0) * scene.solver.residual_tolerance;
  double largest_guide_N = 0.0;
  int carried = 0;
  // The solver's force scale (its residual is relative to it): the stiffest section's EI / L^2.
  const SectionSpec& base_section = scene.implant.sections.front();
  const double force_scale_N = base_section.youngs_modulus_MPa * std::numbers::pi *
                               std::pow(std::max(base_section.diameter_start_mm, base_section.diameter_end_mm), 4) / 64.0 /
                               std::pow(implant_length_mm(scene.implant), 2);
  for (const ContactStepRecord& s : r.solve.steps) {
    if (s.dynamic) continue;  // a time step's balance has the inertia forces too
    // Tool + walls + membrane + guide = 0 (no tip load); without the guide it does not close.
    const Eigen::Vector3d sum = s.base_reaction_force_N + s.wall_force_N + s.membrane_force_N + s.guide_force_N;
    // Relative to the largest force in play, as the record's own balance is (a contact's force
    // can exceed the walls' resultant: the sum of the normal forces bounds it).
    const double scale = std::max({s.base_reaction_force_N.norm(), s.wall_normal_force_N, s.guide_force_N.norm(),
                                   s.membrane_normal_force_N, force_scale_N});
    CHECK(sum.norm() / scale < bound);
    if ((sum - s.guide_force_N).norm() / scale > 100.0 * bound) ++carried;
    largest_guide_N = std::max(largest_guide_N, s.guide_force_N.norm());
    // The guide is frictionless and straight: its force is lateral. (10 nN: the round-off of
    // k (I - a a^T) (x - end) for nodes 20 mm behind the end is about 2.5e5 N/mm x 2e-15 mm.)
    CHECK(std::abs(s.guide_force_N.dot(r.pose.axis)) <= 1e-8);
  }
  INFO("largest guide force " << 1e3 * largest_guide_N << " mN; " << carried << " increments it carried load in");
  CHECK(largest_guide_N > 1e-3);
  CHECK(carried > 0);
  // Inside the guide (behind its end, 3 mm before the entry) the array lies on the axis.
  const Eigen::Vector3d guide_end = cochlea.entry_point_mm - scene.insertion.free_length_mm * r.pose.axis;
  int inside = 0;
  for (const Eigen::Vector3d& p : r.solve.final_state.position_mm) {
    const Eigen::Vector3d d = p - guide_end;
    if (d.dot(r.pose.axis) > 0.0) continue;
    ++inside;
    CHECK((d - d.dot(r.pose.axis) * r.pose.axis).norm() < 1e-4);
  }
  CHECK(inside > 10);
}

TEST_CASE("A tool whose guide would lie in the bone is refused, not pushed", "[insertion][guide]") {
  // At 85 deg toward the roof the straight 3 mm between the guide's end and the entry point passes
  // closer to the entrance wall than the array's radius: the rigid guide would hold the array in
  // the bone, and the first push increment put 12.8 N on the wall with -2 mN of push.
  const InsertionResult steep = insert(built_in_with(0.45, 85.0, -90.0, 5.0, 50, 0.25, "tube"));
  INFO(status_name(steep.status) << " at " << steep.depth_mm << " mm: " << steep.reason);
  CHECK(steep.status == InsertionStatus::blocked);
  CHECK(steep.increments.empty());
  CHECK(steep.reason.find("cannot be placed") != std::string::npos);
  // An aligned tool is clear of the wall. The unguided push at 85 deg is refused too: its
  // straight array would pass through the window's rim just as well, with or without the guide.
  const InsertionResult aligned = insert(built_in_with(0.45, 0.0, -90.0, 2.0, 50, 0.25, "tube"));
  CHECK(aligned.reason.find("cannot be placed") == std::string::npos);
  CHECK(!aligned.increments.empty());
  const InsertionResult unguided = insert(built_in_with(0.45, 85.0, -90.0, 1.0));
  INFO(unguided.reason);
  CHECK(unguided.reason.find("cannot be placed") != std::string::npos);
  CHECK(unguided.reason.find("(unguided)") != std::string::npos);
  CHECK(unguided.increments.empty());
}

TEST_CASE("stop_rules = false runs past the force limit to the target depth", "[insertion][guide]") {
  // With its rules the built-in insertion is blocked by the 100 mN limit at 11.1 mm; without them
  // (SOFA's scenes have none) it goes on to its depth, past that force, and says complete.
  std::string text = built_in_with(0.25, 0.0, 0.0, 11.5, 50, 0.25, "tube");
  text = std::regex_replace(text, std::regex("\nstop_rules = [^\n]*"), "\nstop_rules = false");
  const BeamScene scene = parse_scene_text(text, "no_rules.toml");
  REQUIRE_FALSE(scene.insertion.stop_rules);
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  CHECK(r.status == InsertionStatus::complete);
  CHECK(r.depth_mm == Approx(11.5));
  CHECK(r.peak_insertion_force_N > scene.insertion.force_limit_N);
  check_invariants(scene, r);
}

namespace {

/// The guided built-in insertion to 20 mm at friction `mu` with an untapered array of diameter
/// `diameter_mm` and modulus `modulus_MPa` (the first such keys are the implant's; the membrane's
/// modulus comes after).
BeamScene guided_rod(double mu, double diameter_mm, double modulus_MPa) {
  std::string text = built_in_with(mu, 0.0, 0.0, 20.0, 50, 0.25, "tube");
  for (const auto& [key, value] : {std::pair<std::string, double>{"diameter_start_mm", diameter_mm},
                                   {"diameter_end_mm", diameter_mm}, {"youngs_modulus_MPa", modulus_MPa}}) {
    const std::regex line("\n" + key + " = [^\n]*");
    REQUIRE(std::regex_search(text, line));
    text = std::regex_replace(text, line, fmt::format("\n{} = {:.4f}", key, value), std::regex_constants::format_first_only);
  }
  return parse_scene_text(text, "rod.toml");
}

/// Runs a scene and checks that it went past `min_depth_mm` in equilibrium steps alone, ending
/// blocked by the force limit or complete.
InsertionResult insert_without_time_steps(const BeamScene& scene, double min_depth_mm) {
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  REQUIRE((r.status == InsertionStatus::blocked || r.status == InsertionStatus::complete));
  if (r.status == InsertionStatus::blocked) CHECK(r.reason.find("exceeds the limit") != std::string::npos);
  CHECK(r.depth_mm > min_depth_mm);
  CHECK(r.solve.dynamic_steps == 0);
  check_invariants(scene, r);
  return r;
}

}  // namespace

TEST_CASE("An array slipping along the wall is followed by equilibrium steps, not in time", "[insertion][contact]") {
  // The seed's array (0.5 mm, 250 MPa) at mu = 0.05, guided: its tip slips in a crease of two wall
  // facets from 12.6 mm on. With the walls' tangential stiffness at the slipping contacts too,
  // Newton converged at 0.74 an iteration there, failed after 30, and the run went on in 3130
  // time steps (74.7 s). Only the sticking tangents get it now, and the pressed normals with them.
  // It goes into the first turn until the force limit (100 mN) stops it.
  const InsertionResult r = insert_without_time_steps(guided_rod(0.05, 0.5, 250.0), 16.0);
  CHECK(r.status == InsertionStatus::blocked);
}

TEST_CASE("A soft array pressed along the wall has every contact solve converged", "[insertion][contact]") {
  // 100 MPa, 0.5 mm, mu = 0.2: 241 contacts within the margin (four planes a point) and about 30
  // pressed. Solved whole (600 rows), Gauss-Seidel hit its 1000-sweep cap, Newton was cut and
  // went dynamic (111 time steps, 178.5 s); on the contacts that can press, 1.3 s.
  const InsertionResult r = insert_without_time_steps(guided_rod(0.2, 0.5, 100.0), 16.0);
  // Since the guide tube's penalty is continuous, 2 of its 81 steps end with Gauss-Seidel stalled
  // at 2.9e-6 and 3.5e-6 (tolerance 1e-6, 7000 sweeps), which the step accepts as it accepts any
  // solve within 10x of its tolerance (newton_with_contact) and records as not converged; none
  // had before. Every other solve converges, and none is past what the step accepts.
  const double tolerance = guided_rod(0.2, 0.5, 100.0).contact.tolerance;
  int unconverged_solves = 0, most_contacts = 0;
  std::string unconverged;
  for (const ContactStepRecord& s : r.solve.steps) {
    if (!s.contact_converged) {
      CHECK(s.contact_residual <= 10.0 * tolerance);
      ++unconverged_solves;
      unconverged += fmt::format(" (load {:.6f}: residual {:.3e}, {} iterations)", s.load_factor, s.contact_residual,
                                 s.contact_iterations);
    }
    most_contacts = std::max(most_contacts, s.contacts);
  }
  INFO("at most " << most_contacts << " pressed contacts; contact solves not converged:" << unconverged);
  CHECK(most_contacts > 20);
  CHECK(unconverged_solves <= 2);
}

TEST_CASE("A soft array goes less deep as friction rises, and a wide tool is stopped in the first quarter turn", "[insertion]") {
  // studies/scenes/soft_array_builtin_cochlea.toml (the seed's 0.5 mm rod at 100 MPa), as its study
  // runs it (results/study.md, "A soft array"): the seed's "the coefficient of friction has an
  // influence on the completeness of the insertion", and its wide angles. (At mu = 0.05 the aligned
  // run completes: the next test.)
  const BeamScene soft =
      parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/soft_array_builtin_cochlea.toml");
  auto run = [&](double mu, double angle_deg) {
    BeamScene scene = soft;
    scene.contact.friction = mu;
    scene.insertion.angle_deg = angle_deg;
    scene.insertion.azimuth_deg = -90.0;
    const InsertionResult r = insert(scene);
    INFO("mu " << mu << ", " << angle_deg << " deg: " << status_name(r.status) << " at " << r.depth_mm
               << " mm, " << r.angular_depth_deg << " deg: " << r.reason);
    CHECK(r.status == InsertionStatus::blocked);
    CHECK(r.reason.find("exceeds the limit") != std::string::npos);
    check_invariants(scene, r);
    return r;
  };
  const InsertionResult low = run(0.1, 0.0), mid = run(0.3, 0.0), high = run(0.6, 0.0);
  // Into the second half of the first turn at mu 0.1, half a turn at 0.6 (19.7, 15.2, 11.7 mm).
  CHECK(low.angular_depth_deg > 300.0);
  CHECK(low.depth_mm > mid.depth_mm + 2.0);
  CHECK(mid.depth_mm > high.depth_mm + 2.0);
  CHECK(high.angular_depth_deg < 180.0);
  // At 60 deg the array is stopped in the hook's first quarter turn: 5.29 mm, 57 deg. (At 50 deg
  // it stopped at 6.0 mm, 63 deg, on the machine this test was made on; on an AVX-512 one (AMD
  // family 26) the same build of the same code completes at 50 deg (20 mm, 358 deg), and at 55 deg
  // it stops at 10.2 mm, 126 deg: 50 deg is at the edge between the outcomes, 60 deg is not, with
  // either guide penalty (5.26 mm and 5.29 mm). With the entrance an open end it stopped at 2.0 mm,
  // 16 deg at 50 deg: the open rim pressed on the array beside it, where there is no bone.)
  const InsertionResult wide = run(0.05, 60.0);
  CHECK(wide.depth_mm < 0.5 * low.depth_mm);
  CHECK(wide.angular_depth_deg < 90.0);
}

TEST_CASE("A soft array at low friction goes all the way in equilibrium steps", "[insertion]") {
  // The soft array's aligned run at mu = 0.05 (results/insertion.md, "The true tangent's step"):
  // its last 0.3 mm, with 35-45 contacts pressed along the lateral wall, converged at 0.94 an
  // iteration on the stabilised tangent, went dynamic and took 262 time steps (102 s); with the
  // true tangent's step for a slow iteration it completes in equilibrium steps in about 6 s.
  BeamScene scene = parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/soft_array_builtin_cochlea.toml");
  scene.contact.friction = 0.05;
  scene.insertion.azimuth_deg = -90.0;
  const InsertionResult r = insert_without_time_steps(scene, 19.9);
  CHECK(r.status == InsertionStatus::complete);
  // Into the end of the first turn (351 deg), under the force limit (78 mN against 100 mN).
  CHECK(r.angular_depth_deg > 330.0);
  CHECK(r.peak_insertion_force_N < scene.insertion.force_limit_N);
  int most_contacts = 0;
  for (const ContactStepRecord& s : r.solve.steps) most_contacts = std::max(most_contacts, s.contacts);
  INFO("at most " << most_contacts << " pressed contacts");
  CHECK(most_contacts > 30);
}

TEST_CASE("The built-in insertion completes with a peak force in the in-vivo range it is calibrated on", "[insertion]") {
  // The built-in array's effective modulus (10 MPa) is calibrated so that the built-in insertion
  // (aligned, mu = 0.25) completes with its peak force inside the in-vivo peak range, 45-102 mN
  // (4 patients, Front Neurol 2024, 10.3389/fneur.2024.1400455; README, "The built-in array").
  const BeamScene scene = parse_scene_text(default_insertion_toml(), "<built-in insertion>");
  const InsertionResult r = insert_without_time_steps(scene, 19.9);
  CHECK(r.status == InsertionStatus::complete);
  CHECK(1e3 * r.peak_insertion_force_N > 45.0);
  CHECK(1e3 * r.peak_insertion_force_N < 102.0);
  // The end of the first turn, as a 20 mm insertion of a lateral-wall array reaches it.
  CHECK(r.angular_depth_deg > 330.0);
}

TEST_CASE("The seed's folded tip goes in folded, shallower and pressing harder than the straight array", "[insertion][fold]") {
  // studies/scenes/seed_folded_tip.toml: the seed's fold-over case (Goury et al. 2016, Fig. 6), the
  // built-in insertion with its last 1.5 mm preplaced folded back by 180 deg, stop rules off.
  BeamScene folded = parse_scene_file(std::string(CISIM_SOURCE_DIR) + "/studies/scenes/seed_folded_tip.toml");
  REQUIRE(folded.implant.sections.size() == 2);
  REQUIRE_FALSE(folded.insertion.stop_rules);
  const InsertionResult f = insert(folded);
  INFO("folded: " << status_name(f.status) << " at " << f.depth_mm << " mm: " << f.reason);
  // It reaches the depth with the tip still folded: a fold-over, not a complete insertion.
  REQUIRE(f.status == InsertionStatus::fold_over);
  CHECK(f.depth_mm == Approx(folded.insertion.target_depth_mm));
  for (const InsertionIncrement& i : f.increments) CHECK(i.tip_turn_deg > folded.insertion.fold_angle_deg);
  check_invariants(folded, f);

  // The same array unfolded (same elements and sections) completes.
  BeamScene straight = folded;
  straight.implant.sections[1].rest_curvature_1_mm.setZero();
  const InsertionResult s = insert(straight);
  INFO("straight: " << status_name(s.status) << " at " << s.depth_mm << " mm, " << s.angular_depth_deg << " deg, "
                    << 1e3 * s.peak_insertion_force_N << " mN");
  REQUIRE(s.status == InsertionStatus::complete);
  // Measured: folded 288.9 deg, 103.0 mN, wall 371.8 mN; straight 346.5 deg, 81.2 mN, 276.4 mN.
  // The fold doubles the section that enters first and wedges it in the turn.
  CHECK(f.angular_depth_deg < s.angular_depth_deg - 30.0);
  CHECK(f.peak_insertion_force_N > 1.1 * s.peak_insertion_force_N);
  CHECK(f.peak_wall_force_N > 1.1 * s.peak_wall_force_N);
}

TEST_CASE("A long free stretch buckles outside at high friction, near its Euler load, under the force limit", "[insertion][guide]") {
  // The built-in insertion held 8 mm before the round window (forceps, rather than the tool's
  // tube 3 mm before it), pushed 16.5 mm (the array's base then nears the guide's end) at mu 0.6.
  // The tube's free stretch buckles only above 20 EI / L^2 = 0.45 N, beyond the force limit; 8 mm
  // of it buckles below. Measured: buckled outside at 14.59 mm, peak push 63.0 mN. (At mu 0.45 it
  // now completes 16.5 mm with pushes up to 75 mN: with the bone round the window, the window
  // holds the array's end nearly clamped. With the entrance an open end, the wall's one-sided
  // rim took the space behind it for bone and the stretch buckled at 50.7 mN.)
  std::string text = default_insertion_toml();
  auto set = [&](const std::string& key, const std::string& value) {
    const std::regex line("\n" + key + " = [^\n]*");
    REQUIRE(std::regex_search(text, line));
    text = std::regex_replace(text, line, "\n" + key + " = " + value);
  };
  const double free_mm = 8.0;
  set("free_length_mm", fmt::format("{}", free_mm));
  set("target_depth_mm", "16.5");
  set("friction", "0.6");
  const BeamScene scene = parse_scene_text(text, "forceps.toml");
  const InsertionResult r = insert(scene);
  INFO(status_name(r.status) << " at " << r.depth_mm << " mm: " << r.reason);
  REQUIRE(r.status == InsertionStatus::buckled_outside);
  CHECK(r.peak_insertion_force_N < scene.insertion.force_limit_N);
  check_invariants(scene, r);

  // The free stretch is a column clamped in the guide and held by the window, whose hold lies
  // between a pin and a clamp: 20.19 EI / L^2 and 4 pi^2 EI / L^2 (Timoshenko & Gere). The array
  // tapers, so the stretch's EI lies between its two ends' values when the push peaked; the
  // critical load is bounded by the pinned soft end and the clamped stiff end.
  const InsertionIncrement* peak = &r.increments.front();
  for (const InsertionIncrement& i : r.increments)
    if (i.insertion_force_N > peak->insertion_force_N) peak = &i;
  REQUIRE(scene.implant.sections.size() == 1);
  const SectionSpec& sec = scene.implant.sections[0];
  auto bending_stiffness_N_mm2 = [&](double from_base_mm) {
    const double d = sec.diameter_start_mm + (sec.diameter_end_mm - sec.diameter_start_mm) * from_base_mm / sec.length_mm;
    return sec.youngs_modulus_MPa * std::numbers::pi * std::pow(d, 4) / 64.0;
  };
  // The tip started at the entry: the stretch spans depth .. depth + L from the tip.
  const double stiff = bending_stiffness_N_mm2(sec.length_mm - peak->depth_mm - free_mm);
  const double soft = bending_stiffness_N_mm2(sec.length_mm - peak->depth_mm);
  const double pinned = 20.19 / (free_mm * free_mm), clamped = 4.0 * std::numbers::pi * std::numbers::pi / (free_mm * free_mm);
  INFO("peak push " << 1e3 * peak->insertion_force_N << " mN at " << peak->depth_mm << " mm; bounds "
                    << 1e3 * pinned * soft << " (pinned, soft end) - " << 1e3 * clamped * stiff << " mN (clamped, stiff end)");
  CHECK(peak->insertion_force_N > pinned * soft);
  CHECK(peak->insertion_force_N < clamped * stiff);
}

namespace {

/// The built-in insertion (calibrated array, guided) with its friction, angle and array modulus set.
InsertionResult built_in_insertion(double mu, double angle_deg, double modulus_MPa) {
  std::string text = default_insertion_toml();
  for (const auto& [key, value] : {std::pair<std::string, double>{"friction", mu}, {"angle_deg", angle_deg},
                                   {"youngs_modulus_MPa", modulus_MPa}}) {
    const std::regex line("\n" + key + " = [^\n]*");
    REQUIRE(std::regex_search(text, line));
    text = std::regex_replace(text, line, fmt::format("\n{} = {}", key, value), std::regex_constants::format_first_only);
  }
  return insert(text);
}

}  // namespace

TEST_CASE("A run blocked by the force limit lands on it, not past it", "[insertion]") {
  // The limit was checked once per 0.25 mm increment: a stiff array (25 GPa) at 60 deg and mu 1.5
  // jams at 1 mm and its last increment ended at 48,283 mN, reported as "blocked at 100 mN". A step
  // past the limit by more than 2 % is now halved, down to 1/1024 of the increment.
  const InsertionResult jam = built_in_insertion(1.5, 60.0, 25000.0);
  INFO(status_name(jam.status) << " at " << jam.depth_mm << " mm: " << jam.reason);
  REQUIRE(jam.status == InsertionStatus::blocked);
  CHECK(jam.reason.find("exceeds the limit") != std::string::npos);
  CHECK(jam.solve.force_cap_cuts > 0);
  // The force jumps from below the limit to 143 mN within 0.24 um there: a contact arriving on a
  // stiff array, which no shorter step resolves.
  CHECK(jam.peak_insertion_force_N < 2.0 * 0.1);
  // The built-in array at mu 0.6 rises smoothly into the limit: it lands within 2 % (103.7 mN before).
  const InsertionResult rough = built_in_insertion(0.6, 0.0, 10.0);
  INFO(status_name(rough.status) << " at " << rough.depth_mm << " mm: " << rough.reason);
  REQUIRE(rough.status == InsertionStatus::blocked);
  CHECK(rough.peak_insertion_force_N > 0.1);
  CHECK(rough.peak_insertion_force_N <= 0.1 * (1.0 + kToolForceCapTolerance));
}
