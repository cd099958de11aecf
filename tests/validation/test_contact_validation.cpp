// Contact validation through the user's path: a wall mesh file, a scene, `cisim run`, the HDF5
// file. The rod pushed along a straight tube against a lateral load: push = mu N at slip.
#include "engine/geometry/mesh_io.hpp"
#include "studies/io/h5_file.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/test_meshes.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>

TEST_CASE("cisim run: a rod pushed along a tube against a lateral load needs mu times the load",
          "[validation][contact][cli]") {
  cisim::test::TempDir dir;
  const int facets = 32;
  const double tube_radius = 1.0, radius = 0.25, mu = 0.3, load_N = 2e-3;
  const double bottom = tube_radius * std::cos(std::numbers::pi / facets);
  cisim::TriangleMesh tube =
      cisim::test::cylinder_mesh(tube_radius, -5, 30, facets, 35, true, 0, -0.5 * std::numbers::pi);
  cisim::save_mesh(dir.file("tube.obj"), {&tube});
  const std::string scene = fmt::format(R"(title = "rod pushed along a tube"
[implant]
elements = 20
[[implant.sections]]
length_mm = 20
diameter_start_mm = 0.5
youngs_modulus_MPa = 250
poisson_ratio = 0.3
[base]
position_mm = [0, 0, {}]
[load]
tip_force_N = [0, 0, {}]
base_displacement_mm = [1, 0, 0]
steps = 10
[cochlea]
source = "mesh"
wall_mesh = "tube.obj"
entry_point_mm = [0, 0, 0]
entry_tangent = [1, 0, 0]
[contact]
friction = {}
)",
                                        -(bottom - radius), -load_N, mu);
  const cisim::test::CliRun run = cisim::test::run_scene(dir, scene, "tube.toml");
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  cisim::h5::Reader h5(run.output_path);
  const auto push = h5.read("/load_history/push_force");        // mN
  const auto normal = h5.read("/contact/wall_normal_force");  // mN
  const auto factor = h5.read("/load_history/load_factor");
  const auto balance = h5.read("/contact/force_balance");
  const auto penetration = h5.read("/contact/max_penetration");
  const auto slip = h5.read("/contact/slip");
  REQUIRE(push.size() == 10);
  for (std::size_t s = 0; s < push.size(); ++s) {
    INFO("step " << s << ": push " << push[s] << " mN, wall normal " << normal[s] << " mN");
    // assimp reads the OBJ's coordinates as floats: the bottom facets are flat only to 1e-7 mm,
    // and the rod, clamped on them, presses by up to 3e-7 N more than the load (the engine-level
    // test on an exact mesh asserts 1e-9). Push = mu N holds whatever N is.
    CHECK(normal[s] == Approx(1e3 * factor[s] * load_N).epsilon(2e-3));
    CHECK(push[s] == Approx(mu * normal[s]).epsilon(1e-6));
    CHECK(balance[s] < 1e-7);
    CHECK(penetration[s] < 1e-6);
    CHECK(slip[s] >= 1);
  }
}
