// The `cisim` command line as a user meets it: the built-in example, bad input, exit codes,
// and no half-written output.
#include "engine/geometry/mesh_io.hpp"
#include "engine/geometry/parametric_cochlea.hpp"
#include "engine/scene/scene.hpp"
#include "studies/io/h5_file.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/python_modules.hpp"
#include "tests/support/shared_data.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <string>
#include <vector>

using cisim::test::TempDir;

namespace {
int run_command(const std::string& args, const TempDir& dir, std::string* log_out = nullptr) {
  const std::string log = dir.file("cmd.log");
  const std::string cmd = "cd '" + dir.path.string() + "' && '" + CISIM_EXE + "' " + args + " > '" + log + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (log_out) {
    std::ifstream in(log);
    log_out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// `text` with the line of `key` (its first, as `cisim example-scene` prints it) set to `value`.
void set_key(std::string& text, const std::string& key, const std::string& value) {
  const std::size_t at = text.find("\n" + key + " = ");
  REQUIRE(at != std::string::npos);
  const std::size_t end = text.find('\n', at + 1);
  text.replace(at + 1, end - at - 1, key + " = " + value);
}

/// The built-in insertion as `cisim example-scene` prints it, with `changes` (key, value) set,
/// written to `dir`/`name`.
void write_example_scene(const TempDir& dir, const std::string& name,
                         std::initializer_list<std::pair<const char*, const char*>> changes) {
  std::string text;
  REQUIRE(run_command("example-scene", dir, &text) == 0);
  for (const auto& [key, value] : changes) set_key(text, key, value);
  std::ofstream(dir.file(name)) << text;
}

}  // namespace

TEST_CASE("The static example (example-scene --static) bends the array under its tip load", "[cli]") {
  TempDir dir;
  std::string scene;
  REQUIRE(run_command("example-scene --static", dir, &scene) == 0);
  const auto run = cisim::test::run_scene(dir, scene, "static.toml");
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  const std::string out = run.output_path;
  REQUIRE(std::filesystem::exists(out));
  cisim::h5::Reader h5(out);
  CHECK(h5.read_string_attribute("/", "status") == "converged");
  CHECK(h5.read_string_attribute("/", "scene").find("[implant]") != std::string::npos);
  // 2 mN on a 25 mm tapered array bends it by millimetres, not by nothing and not off the scale.
  const auto tip = h5.read("/load_history/tip_position");
  const double w = tip[tip.size() - 2];
  CHECK(w > 1.0);
  CHECK(w < 25.0);
  for (const char* path : {"/centreline/position", "/centreline/orientation", "/load_history/tip_position",
                           "/load_history/newton_iterations", "/load_history/residual", "/solver/residual_history"})
    CHECK(h5.has_attribute(path, "units"));
}

TEST_CASE("cisim run with no scene runs the built-in insertion and records its outcome", "[cli]") {
  TempDir dir;
  std::string log;
  REQUIRE(run_command("run", dir, &log) == 0);
  INFO(log);
  const std::string out = dir.file("cisim_default.h5");
  REQUIRE(std::filesystem::exists(out));
  cisim::h5::Reader h5(out);
  const std::string status = h5.read_string_attribute("/insertion", "status");
  CHECK((status == "complete" || status == "blocked" || status == "buckled_outside" || status == "fold_over"));
  CHECK(h5.read_string_attribute("/", "status") == status);
  // Into the basal turn: the straight array reaches the lateral wall after about 5 mm.
  const auto depth = h5.read("/insertion/depth");
  REQUIRE(!depth.empty());
  CHECK(depth.back() > 5.0);
  const auto force = h5.read("/insertion/insertion_force");
  CHECK(*std::max_element(force.begin(), force.end()) > 1.0);  // mN
  // The contact Newton finishes its solves itself: the Gauss-Seidel sweeps, its fallback, are few.
  // 28,071 over the run when Newton's line search was monotone and its scales global (it crawled
  // along the kinks between stick and slip, results/pareto.md), 5,190 with each contact's own
  // scales and the non-monotone search.
  const auto sweeps = h5.read("/insertion/contact_sweeps");
  CHECK(std::accumulate(sweeps.begin(), sweeps.end(), 0.0) < 10000.0);
  for (const char* path : {"/insertion/depth", "/insertion/insertion_force", "/insertion/wall_normal_force",
                           "/insertion/angular_depth", "/insertion/tip_position", "/insertion/force_balance",
                           "/insertion/residual", "/insertion/contacts", "/centreline/position"})
    CHECK(h5.has_attribute(path, "units"));
  CHECK(h5.read_string_attribute("/insertion/insertion_force", "units") == "mN");
  // The built-in cochlea has its membrane: its series are written, in their units, and the
  // aligned insertion never touches it (every increment idle).
  CHECK(h5.read_int64_attribute("/insertion", "has_membrane") == 1);
  for (const char* path : {"/insertion/membrane_force", "/insertion/membrane_max_contact_force",
                           "/insertion/membrane_max_deflection", "/insertion/membrane_max_stress",
                           "/insertion/membrane_contacts"})
    CHECK(h5.read(path).size() == depth.size());
  CHECK(h5.read_string_attribute("/insertion/membrane_max_deflection", "units") == "um");
  CHECK(h5.read_string_attribute("/insertion/membrane_max_stress", "units") == "kPa");
  CHECK(h5.read_int64_attribute("/insertion", "membrane_idle_increments") == static_cast<std::int64_t>(depth.size()));
  CHECK(log.find("membrane shell: 1215 vertices") != std::string::npos);
}

TEST_CASE("The printed example scene runs as a file", "[cli]") {
  TempDir dir;
  std::string scene;
  REQUIRE(run_command("example-scene", dir, &scene) == 0);
  const auto run = cisim::test::run_scene(dir, scene, "example.toml");
  INFO(run.log);
  CHECK(run.exit_code == 0);
  CHECK(std::filesystem::exists(run.output_path));
}

TEST_CASE("cisim run --frames writes every increment's centreline and membrane, and an XDMF sidecar for ParaView",
          "[cli]") {
  TempDir dir;
  std::string scene;
  REQUIRE(run_command("example-scene", dir, &scene) == 0);
  // Tilted toward the roof, so that the membrane deflects within the frames.
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"target_depth_mm = 20.0", "target_depth_mm = 5.0"},
           {"angle_deg = 0.0", "angle_deg = 20.0"},
           {"azimuth_deg = 0.0", "azimuth_deg = -90.0"}}) {
    REQUIRE(scene.find(key) != std::string::npos);
    scene.replace(scene.find(key), key.size(), value);
  }
  const auto run = cisim::test::run_scene(dir, scene, "short.toml", "--frames");
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  cisim::h5::Reader h5(run.output_path);
  const auto depth = h5.read("/insertion/depth");
  const auto nodes = h5.shape("/centreline/position")[0];
  // One frame of every node per increment; the last frame is the final centreline.
  REQUIRE(h5.shape("/frames/centreline_mm") == std::vector<std::size_t>{depth.size() * nodes, 3});
  const auto frames = h5.read("/frames/centreline_mm");
  const auto last = h5.read("/centreline/position");
  for (std::size_t i = 0; i < 3 * nodes; ++i) CHECK(frames[frames.size() - 3 * nodes + i] == last[i]);
  CHECK(h5.shape("/frames/segments") == std::vector<std::size_t>{nodes - 1, 2});
  CHECK(h5.shape("/frames/wall/triangles")[1] == 3u);
  std::ifstream in(dir.file("short.xmf"));
  const std::string xmf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK_THAT(xmf, Catch::Contains("CollectionType=\"Temporal\""));
  CHECK_THAT(xmf, Catch::Contains("CollectionType=\"Spatial\""));
  CHECK_THAT(xmf, Catch::Contains("short.h5:/frames/wall/triangles"));
  // ParaView's copies, one dataset an increment: the same values as the packed frames.
  CHECK_THAT(xmf, Catch::Contains("short.h5:/frames/paraview/implant/000000"));
  CHECK_THAT(xmf, Catch::Contains("short.h5:/frames/paraview/membrane_positions/000000"));
  CHECK_THAT(xmf, Catch::Contains("short.h5:/frames/paraview/membrane_displacement/000000"));
  const std::string last_copy = fmt::format("/frames/paraview/implant/{:06d}", depth.size() - 1);
  CHECK(h5.read(last_copy) == last);
  std::size_t grids = 0;
  for (std::size_t at = xmf.find("<Time Value="); at != std::string::npos; at = xmf.find("<Time Value=", at + 1)) ++grids;
  CHECK(grids == depth.size());  // one time step an increment: wall, implant and membrane
  // The membrane: every vertex in every frame, at rest while no contact presses it, and its largest
  // displacement over the frames is the run's largest deflection; the last frame is the field the
  // file keeps.
  const auto field = h5.read("/membrane/displacement");  // vertices x 6, the last increment
  const std::size_t vertices = field.size() / 6;
  REQUIRE(h5.shape("/frames/membrane/displacement_mm") == std::vector<std::size_t>{depth.size() * vertices, 3});
  REQUIRE(h5.shape("/frames/membrane/positions_mm") == std::vector<std::size_t>{depth.size() * vertices, 3});
  const auto u = h5.read("/frames/membrane/displacement_mm");
  const auto x = h5.read("/frames/membrane/positions_mm");
  const auto forces = h5.read("/insertion/membrane_force");
  REQUIRE(forces.front() == 0.0);
  double largest_mm = 0.0, first_frame_mm = 0.0, rest_drift_mm = 0.0, last_frame_error_mm = 0.0;
  for (std::size_t v = 0; v < vertices; ++v) {
    for (std::size_t f = 0; f < depth.size(); ++f) {
      const double* uv = u.data() + 3 * (f * vertices + v);
      const double size_mm = std::sqrt(uv[0] * uv[0] + uv[1] * uv[1] + uv[2] * uv[2]);
      largest_mm = std::max(largest_mm, size_mm);
      if (f == 0) first_frame_mm = std::max(first_frame_mm, size_mm);
      // positions - displacement: the same rest position in every frame
      for (int d = 0; d < 3; ++d)
        rest_drift_mm = std::max(rest_drift_mm, std::abs((x[3 * (f * vertices + v) + d] - uv[d]) - (x[3 * v + d] - u[3 * v + d])));
    }
    for (int d = 0; d < 3; ++d)
      last_frame_error_mm = std::max(last_frame_error_mm, std::abs(u[3 * ((depth.size() - 1) * vertices + v) + d] - field[6 * v + d]));
  }
  CHECK(first_frame_mm == 0.0);  // nothing touches it yet
  CHECK(rest_drift_mm < 1e-12);
  CHECK(last_frame_error_mm == 0.0);
  CHECK(largest_mm > 1e-3);
  // The compliance cache served blocks: more hits than the 3-per-vertex column solves it made.
  CHECK(h5.read_int64_attribute("/insertion", "membrane_column_hits") >
        h5.read_int64_attribute("/insertion", "membrane_column_solves"));
  CHECK(1e3 * largest_mm == Approx(h5.read_double_attribute("/insertion", "max_membrane_deflection_um")).epsilon(1e-12));
}

TEST_CASE("Bad input exits non-zero with file, line and key, and writes nothing", "[cli]") {
  TempDir dir;
  const std::string good_head = "[implant]\nelements = 8\n[[implant.sections]]\n";
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases{
      {good_head + "length_mm = -3\ndiameter_start_mm = 0.5\nyoungs_modulus_MPa = 250\npoisson_ratio = 0.4\n",
       "bad.toml:4:1: implant.sections[0].length_mm"},
      {good_head + "length_cm = 2\ndiameter_start_mm = 0.5\nyoungs_modulus_MPa = 250\npoisson_ratio = 0.4\n",
       "length_cm: wrong unit"},
      {good_head + "length_mm = nan\ndiameter_start_mm = 0.5\nyoungs_modulus_MPa = 250\npoisson_ratio = 0.4\n",
       "implant.sections[0].length_mm"},
      {good_head + "diameter_start_mm = 0.5\nyoungs_modulus_MPa = 250\npoisson_ratio = 0.4\n",
       "implant.sections[0].length_mm"},
      {"[implant\n", "bad.toml:1:"},
  };
  for (const auto& c : cases) {
    const auto run = cisim::test::run_scene(dir, c.text, "bad.toml");
    INFO(c.text << "\n---\n" << run.log);
    CHECK(run.exit_code == 2);
    CHECK(run.log.find(c.expect) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(run.output_path));
    for (const auto& entry : std::filesystem::directory_iterator(dir.path))
      CHECK(entry.path().string().find(".tmp-") == std::string::npos);
  }
  std::string log;
  CHECK(run_command("run missing.toml", dir, &log) == 2);
  CHECK(log.find("missing.toml") != std::string::npos);
}

TEST_CASE("A solve that fails numerically is recorded with its reason and exits 3", "[cli]") {
  TempDir dir;
  const auto run = cisim::test::run_scene(dir, R"([implant]
elements = 16
[[implant.sections]]
length_mm = 100
diameter_start_mm = 0.2
youngs_modulus_MPa = 1000
poisson_ratio = 0.3
[load]
tip_force_N = [0, 1e-4, 0]
[solver]
max_iterations = 1
max_step_cuts = 1
)");
  INFO(run.log);
  CHECK(run.exit_code == 3);
  REQUIRE(std::filesystem::exists(run.output_path));
  cisim::h5::Reader h5(run.output_path);
  CHECK(h5.read_string_attribute("/", "status").rfind("failed: Newton failed", 0) == 0);
  CHECK(h5.read_string_attribute("/solver", "failure_kind") == "newton_failed");
}

namespace {

/// Run 337 of the built-in sensitivity study, with the entrance open as it was then: the array
/// wedged between two walls at 33 deg.
void write_wedge_scene(const TempDir& dir, const std::string& name) {
  write_example_scene(dir, name,
                      {{"youngs_modulus_MPa", "20.652839125311594"}, {"friction", "0.26289062499999999"},
                       {"angle_deg", "32.8125"}, {"azimuth_deg", "54.84375"}, {"target_depth_mm", "12.0"},
                       {"free_length_mm", "3.7734375"},
                       {"source", "\"parametric\"\nbasal_diameter_mm = 8.703125\nround_window_bone_mm = 0.0"}});
}

}  // namespace

TEST_CASE("A failed insertion reports the contact forces of its last accepted state", "[cli][contact]") {
  // The wedge below, on a work budget of 100 Newton iterations: it fails at 5.25 mm, pressed on
  // the walls. The failed attempts' forces are undone with their steps; the file once reported
  // them (2.5e11 mN in one such run's picture, when this scene failed by its squeeze).
  TempDir dir;
  write_wedge_scene(dir, "wedge.toml");
  {
    std::ifstream in(dir.file("wedge.toml"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = text.find("[solver]\n");
    REQUIRE(at != std::string::npos);
    text.insert(at + 9, "newton_budget_per_step = 1\nnewton_budget_min = 100\n");
    std::ofstream(dir.file("budget.toml")) << text;
  }
  std::string log;
  CHECK(run_command("run budget.toml -o budget.h5", dir, &log) == 3);
  INFO(log);
  REQUIRE(log.find("failed at") != std::string::npos);
  const cisim::h5::Reader h5(dir.file("budget.h5"));
  CHECK(h5.read_string_attribute("/solver", "failure_kind") == "work_budget");
  const std::vector<double> normal = h5.read("/contact/final_normal_force");
  const std::vector<int> surface = h5.read_int("/contact/final_surface");
  const std::vector<double> wall_history = h5.read("/insertion/wall_normal_force");
  REQUIRE(!normal.empty());
  REQUIRE(!wall_history.empty());
  // The final contacts' wall forces add up to the last accepted increment's wall force (both mN).
  CHECK(h5.read_string_attribute("/contact/final_normal_force", "units") == "mN");
  double wall_sum_mN = 0.0;
  for (std::size_t i = 0; i < normal.size(); ++i) wall_sum_mN += surface[i] == 0 ? normal[i] : 0.0;
  CHECK(wall_sum_mN > 0.0);
  CHECK(wall_sum_mN == Approx(wall_history.back()).epsilon(1e-9));
  CHECK(wall_sum_mN < 1e3);  // an accepted state's, not a failed iterate's
}

TEST_CASE("A wedged array's squeeze between two walls is released and the run ends at the force limit", "[cli][contact]") {
  // The same wedge failed as "no dynamic step" while each contact solve returned one of the many
  // squeezes the rigid section allows (2.75 N on the walls under a 100 mN push in its last
  // accepted state). With the least squeeze kept (contact_squeeze.hpp) it is blocked at the
  // force limit, 6.98 mm, with 247 mN on the walls: 2.5 times the push, as a capstan of 81 deg
  // and the wedge at the tip explain.
  TempDir dir;
  write_wedge_scene(dir, "wedge.toml");
  std::string log;
  REQUIRE(run_command("run wedge.toml -o wedge.h5", dir, &log) == 0);
  INFO(log);
  CHECK(log.find("removed a squeeze between walls") != std::string::npos);
  const cisim::h5::Reader h5(dir.file("wedge.h5"));
  CHECK(h5.read_string_attribute("/insertion", "status") == "blocked");
  CHECK(h5.read_int64_attribute("/stability", "squeezes_released") > 0);
  const double push_mN = h5.read_double_attribute("/insertion", "peak_insertion_force_mN");
  const double wall_mN = h5.read_double_attribute("/insertion", "peak_wall_force_mN");
  CHECK(push_mN > 99.0);
  CHECK(wall_mN < 5.0 * push_mN);
}

TEST_CASE("cisim geometry exports the built-in cochlea's wall and membrane", "[cli][geometry]") {
  TempDir dir;
  for (const std::string name : {"cochlea.stl", "cochlea.obj", "cochlea.ply"}) {
    std::string log;
    REQUIRE(run_command("geometry -o " + name, dir, &log) == 0);
    INFO(log);
    // The log gives the fitted dimensions with units.
    CHECK(log.find("basal-turn diameter A 9.000 mm") != std::string::npos);
    CHECK(log.find("duct length 34.7") != std::string::npos);
    const cisim::CochleaModel model = cisim::generate_cochlea(cisim::CochleaSpec{});
    const cisim::TriangleMesh back = cisim::load_mesh(dir.file(name));
    // One file holds both meshes; loading welds the membrane's edge nodes onto the wall's, and
    // the membrane's interior nodes at the apex and at the window onto the cap's and the
    // collar's copies of them.
    CHECK(back.triangle_count() == model.wall.triangle_count() + model.membrane.triangle_count());
    const int shared_edge_nodes = 2 * static_cast<int>(model.rings.size()) +
                                  2 * (cisim::CochleaSpec{}.membrane_segments_across - 1);
    CHECK(back.vertex_count() ==
          model.wall.vertex_count() + model.membrane.vertex_count() - shared_edge_nodes);
  }
}

TEST_CASE("cisim geometry refuses bad cochlea parameters and a bad format, writing nothing",
          "[cli][geometry]") {
  TempDir dir;
  std::ofstream(dir.file("flat.toml")) << "[implant]\nelements = 4\n[[implant.sections]]\nlength_mm = 20\n"
                                          "diameter_start_mm = 0.5\nyoungs_modulus_MPa = 250\npoisson_ratio = 0.3\n"
                                          "[cochlea]\nheight_mm = 0\n";
  std::string log;
  CHECK(run_command("geometry flat.toml -o flat.stl", dir, &log) == 2);
  CHECK(log.find("flat.toml") != std::string::npos);
  CHECK(log.find("cuts into the turn") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.file("flat.stl")));
  CHECK(run_command("geometry -o cochlea.vtk", dir, &log) == 2);
  CHECK(log.find("unknown mesh format") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.file("cochlea.vtk")));
}

TEST_CASE("cisim geometry loads a patient's meshes placed by the scene", "[cli][geometry]") {
  const auto wall = cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj");
  const auto membrane = cisim::test::shared_data_file("beamadapter-cochlea/basilar_membrane.obj");
  if (!wall || !membrane) return;
  TempDir dir;
  // The scene BeamAdapter ships with these meshes starts the wire at (-3, 1.5, 0.3) and pushes it
  // along +x (SOURCE.md); here the meshes are also moved 10 mm along z.
  std::ofstream(dir.file("patient.toml"))
      << "[implant]\nelements = 4\n[[implant.sections]]\nlength_mm = 20\ndiameter_start_mm = 0.5\n"
         "youngs_modulus_MPa = 250\npoisson_ratio = 0.3\n[cochlea]\nsource = \"mesh\"\n"
      << "wall_mesh = \"" << *wall << "\"\nmembrane_mesh = \"" << *membrane << "\"\n"
      << "mesh_translation_mm = [0, 0, 10]\nentry_point_mm = [-3, 1.5, 0.3]\nentry_tangent = [1, 0, 0]\n";
  std::string log;
  REQUIRE(run_command("geometry patient.toml -o patient.obj", dir, &log) == 0);
  INFO(log);
  CHECK(log.find("wall: 4986 vertices, 10241 triangles") != std::string::npos);
  CHECK(log.find("membrane: 698 vertices, 1176 triangles") != std::string::npos);
  CHECK(log.find("entry point [-3.0000, 1.5000, 10.3000] mm") != std::string::npos);
  // Reading goes through assimp's single-precision floats. The original file, near z = 1 mm,
  // keeps every sliver of the segmented wall apart; the export, shifted to z near 10 mm where a
  // float's step is 1e-6 mm, collapses one of them to zero area, and loading drops it.
  cisim::MeshLoadReport report;
  const cisim::TriangleMesh back = cisim::load_mesh(dir.file("patient.obj"), {}, &report);
  CHECK(report.degenerate_dropped == 1);
  CHECK(back.triangle_count() == 10241 + 1176 - 1);
  // SOURCE.md: the wall's z runs from -4.28 to 1.47 before the move.
  double z_min = 1e300;
  for (const auto& v : back.vertices_mm) z_min = std::min(z_min, v.z());
  CHECK(z_min == Approx(10.0 - 4.282963).margin(1e-5));
}

namespace {

/// Writes a rectangle z = 0 over [-5, 30] x [-5, 5] mm as an OBJ, 4 x 4 quads split in
/// triangles, wound counter-clockwise seen from +z so that the free side (the "lumen") is +z.
void write_plane_obj(const std::string& path) {
  constexpr int n = 4;
  std::ofstream obj(path);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) obj << "v " << -5.0 + 35.0 * i / n << ' ' << -5.0 + 10.0 * j / n << " 0\n";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1, b = a + 1, c = a + n + 1, d = c + 1;  // OBJ counts from 1
      obj << "f " << a << ' ' << b << ' ' << d << "\nf " << a << ' ' << d << ' ' << c << '\n';
    }
}

/// A 20 mm rod (d 0.5 mm, E 250 MPa) clamped 0.2 mm above lying on the plane of `wall_mesh`,
/// pressed onto it by a tip load about twice what the plane ends up carrying.
std::string rod_over_plane_scene(const std::string& wall_mesh) {
  return "title = \"rod stopped by a plane\"\n"
         "[implant]\nelements = 20\n[[implant.sections]]\nlength_mm = 20\ndiameter_start_mm = 0.5\n"
         "youngs_modulus_MPa = 250\npoisson_ratio = 0.3\n"
         "[base]\nposition_mm = [0, 0, 0.45]\n"
         "[load]\ntip_force_N = [0, 0, -3.6e-4]\nsteps = 8\n"
         "[cochlea]\nsource = \"mesh\"\nwall_mesh = \"" + wall_mesh + "\"\n"
         "entry_point_mm = [0, 0, 0.25]\nentry_tangent = [1, 0, 0]\n"
         "[contact]\n";
}

}  // namespace

TEST_CASE("cisim run with [contact] solves against the wall and writes the contact file", "[cli][contact]") {
  TempDir dir;
  write_plane_obj(dir.file("plane.obj"));
  const auto run = cisim::test::run_scene(dir, rod_over_plane_scene(dir.file("plane.obj")), "plane.toml");
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  CHECK(run.log.find("contacts") != std::string::npos);
  CHECK(run.log.find("max penetration") != std::string::npos);
  REQUIRE(std::filesystem::exists(run.output_path));
  cisim::h5::Reader h5(run.output_path);
  CHECK(h5.read_string_attribute("/", "status") == "converged");
  CHECK(h5.read_string_attribute("/", "scene").find("[contact]") != std::string::npos);
  CHECK(h5.read_string_attribute("/", "title") == "rod stopped by a plane");
  CHECK(h5.read_int64_attribute("/", "collision_points") > 0);
  CHECK(h5.read_double_attribute("/solver", "solve_time_ms") > 0.0);
  for (const char* path :
       {"/centreline/position", "/centreline/orientation", "/centreline/deformed_arc_length",
        "/load_history/load_factor", "/load_history/base_position", "/load_history/tip_position",
        "/load_history/tip_force", "/load_history/tip_moment", "/load_history/push_force",
        "/load_history/base_reaction_force", "/load_history/base_reaction_moment",
        "/load_history/newton_iterations", "/load_history/residual", "/load_history/step_cuts",
        "/contact/contacts", "/contact/stick", "/contact/slip", "/contact/solver_iterations",
        "/contact/solver_converged", "/contact/solver_residual", "/contact/wall_force",
        "/contact/wall_normal_force", "/contact/wall_friction_force", "/contact/force_balance",
        "/contact/moment_balance", "/contact/max_penetration", "/contact/max_cone_violation",
        "/contact/queries_made", "/contact/queries_skipped", "/contact/final_position",
        "/contact/final_normal", "/contact/final_force", "/contact/final_normal_force", "/contact/final_gap",
        "/contact/final_slipping", "/solver/residual_history"}) {
    INFO(path);
    CHECK(h5.has_attribute(path, "units"));
    CHECK(h5.has_attribute(path, "description"));
  }
  CHECK(h5.shape("/load_history/base_position") == std::vector<std::size_t>{8, 3});
  CHECK(h5.shape("/contact/wall_force") == std::vector<std::size_t>{8, 3});
  const auto wall_force = h5.read("/contact/wall_force");
  REQUIRE(wall_force.size() == 8 * 3);
  CHECK(wall_force.back() > 0.0);
  // Linear theory: the clamp carries 3 EI delta / L^3 of the load (the rod stops 0.2 mm lower), the
  // plane the rest; 1 % covers the geometric and discretisation effects.
  const double ei_N_mm2 = 250.0 * std::numbers::pi * std::pow(0.5, 4) / 64.0;
  CHECK(wall_force.back() == Approx(1e3 * (3.6e-4 - 3.0 * ei_N_mm2 * 0.2 / 8000.0)).epsilon(0.01));  // mN
  for (const double balance : h5.read("/contact/force_balance")) CHECK(balance < 1e-8);
  for (const double penetration : h5.read("/contact/max_penetration")) CHECK(penetration < 1e-6);
  for (const int converged : h5.read_int("/contact/solver_converged")) CHECK(converged == 1);
  const auto contacts = h5.read_int("/contact/contacts");
  CHECK(contacts.back() >= 1);
  // The final contacts are the last step's, each pressed on from +z.
  const auto final_shape = h5.shape("/contact/final_force");
  REQUIRE(final_shape.size() == 2);
  CHECK(final_shape[0] == static_cast<std::size_t>(contacts.back()));
  CHECK(final_shape[1] == 3);
  for (const double normal_force : h5.read("/contact/final_normal_force")) CHECK(normal_force > 0.0);
  // The clamp stays put and every load is along z (no friction): nothing pushes along the axis.
  for (const double push : h5.read("/load_history/push_force")) CHECK(std::abs(push) < 1e-3);  // mN: 1e-6 N as before
}

TEST_CASE("cisim run with [contact] refuses a wall mesh that does not exist, writing nothing", "[cli][contact]") {
  TempDir dir;
  const auto run = cisim::test::run_scene(dir, rod_over_plane_scene("no_such_wall.obj"), "nowall.toml");
  INFO(run.log);
  CHECK(run.exit_code == 2);
  CHECK(run.log.find("no_such_wall.obj") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(run.output_path));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path))
    CHECK(entry.path().extension() != ".h5");
  for (const auto& entry : std::filesystem::directory_iterator(dir.path))
    CHECK(entry.path().string().find(".tmp-") == std::string::npos);
}

TEST_CASE("A contact solve that fails is recorded with its reason and exits 3", "[cli][contact]") {
  TempDir dir;
  write_plane_obj(dir.file("plane.obj"));
  // One Newton iteration and no cuts cannot bend the rod onto the plane in the first step.
  const auto run = cisim::test::run_scene(
      dir, rod_over_plane_scene(dir.file("plane.obj")) + "[solver]\nmax_iterations = 1\nmax_step_cuts = 0\n",
      "stuck.toml");
  INFO(run.log);
  CHECK(run.exit_code == 3);
  CHECK(run.log.find("not converged") != std::string::npos);
  REQUIRE(std::filesystem::exists(run.output_path));
  cisim::h5::Reader h5(run.output_path);
  CHECK(h5.read_string_attribute("/", "status").rfind("failed: no equilibrium at load factor", 0) == 0);
  CHECK(h5.read_string_attribute("/solver", "failure_kind") == "no_equilibrium");
  CHECK(h5.exists("/contact/force_balance"));
}

TEST_CASE("An insertion scene that leaves the residual tolerance out runs (its default is 1e-6)", "[cli][contact]") {
  TempDir dir;
  std::string text;
  REQUIRE(run_command("example-scene", dir, &text) == 0);
  const std::size_t at = text.find("\nresidual_tolerance = ");
  REQUIRE(at != std::string::npos);
  text.erase(at, text.find('\n', at + 1) - at);
  set_key(text, "target_depth_mm", "3.0");
  std::ofstream(dir.file("no_tolerance.toml")) << text;
  std::string log;
  CHECK(run_command("run no_tolerance.toml -o out.h5", dir, &log) == 0);
  INFO(log);
  const cisim::h5::Reader h5(dir.file("out.h5"));
  CHECK(h5.read_string_attribute("/insertion", "status") == "complete");
  CHECK_THAT(h5.read_string_attribute("/", "scene"), Catch::Contains("residual_tolerance = 9.9999999999999995e-07"));
}

TEST_CASE("A 200-element insertion is not failed by its residual's rounding floor", "[cli][contact]") {
  // The guide's and the axial stiffness leave a rounding floor in the out-of-balance force that
  // grows with the elements: 1.4-1.6e-6 of the force scale at 200 elements, above the default
  // 1e-6. Newton then wanders at the floor, and before the floor was recognised every 200-element
  // insertion failed at 0.000 mm ("no dynamic step at load factor 4.9e-09"). Free of the walls,
  // to 3 mm: every increment is the floor's.
  TempDir dir;
  write_example_scene(dir, "fine.toml", {{"elements", "200"}, {"target_depth_mm", "3.0"}});
  std::string log;
  CHECK(run_command("run fine.toml -o fine.h5", dir, &log) == 0);
  INFO(log);
  const cisim::h5::Reader h5(dir.file("fine.h5"));
  CHECK(h5.read_string_attribute("/insertion", "status") == "complete");
  const auto depth = h5.read("/insertion/depth");
  REQUIRE(!depth.empty());
  CHECK(depth.back() == Approx(3.0).margin(1e-9));
  // Accepted at the floor, not far above it: every increment's residual within 10 x 1e-6.
  const auto residual = h5.read("/insertion/residual");
  CHECK(*std::max_element(residual.begin(), residual.end()) <= 1e-5);
}

TEST_CASE("An insertion whose solve creeps is failed by kind, with its numbers in the reason", "[cli][contact]") {
  // The built-in insertion with one Newton iteration an increment and no dynamics to fall back on:
  // once the array meets the wall every step is cut, and the load factor creeps.
  TempDir dir;
  write_example_scene(dir, "creep.toml",
                      {{"max_iterations", "1\ndynamics = false\nstability_check = false"}, {"target_depth_mm", "8.0"}});
  std::string log;
  CHECK(run_command("run creep.toml -o creep.h5", dir, &log) == 3);
  INFO(log);
  const cisim::h5::Reader h5(dir.file("creep.h5"));
  CHECK(h5.read_string_attribute("/insertion", "status") == "failed");
  CHECK(h5.read_string_attribute("/solver", "failure_kind") == "creep");
  const std::string reason = h5.read_string_attribute("/insertion", "reason");
  CHECK(reason.rfind("creep at load factor ", 0) == 0);
  CHECK(reason.find("the last 16 load steps each advanced it less than 1/64 of the nominal increment") !=
        std::string::npos);
}

TEST_CASE("An insertion past its Newton budget is failed as work_budget with the count in the reason", "[cli][contact]") {
  // The built-in insertion spends 516 Newton iterations on its 80 increments (6.5 a step): with
  // a budget of 100 in all it stops where the 101st would be spent, keeps the last accepted
  // state, and says so (the default budget, 200 a step and at least 40,000, leaves it complete).
  TempDir dir;
  write_example_scene(dir, "budget.toml",
                      {{"max_iterations", "30\nnewton_budget_per_step = 1\nnewton_budget_min = 100"}});
  std::string log;
  CHECK(run_command("run budget.toml -o budget.h5", dir, &log) == 3);
  INFO(log);
  const cisim::h5::Reader h5(dir.file("budget.h5"));
  CHECK(h5.read_string_attribute("/insertion", "status") == "failed");
  CHECK(h5.read_string_attribute("/solver", "failure_kind") == "work_budget");
  const std::string reason = h5.read_string_attribute("/insertion", "reason");
  CHECK_THAT(reason, Catch::Contains("work budget spent at load factor") &&
                         Catch::Contains("Newton iterations over every attempt (at most 100"));
  const auto depth = h5.read("/insertion/depth");
  REQUIRE(!depth.empty());
  CHECK(depth.back() > 0.5);   // it went some way: 100 iterations are 10-30 increments
  CHECK(depth.back() < 19.0);  // ... not all of it
  CHECK_THAT(h5.read_string_attribute("/", "scene"), Catch::Contains("newton_budget_per_step = 1"));
  // The counts are in the file: the attempt that passed the budget is counted, then undone.
  CHECK(h5.read_int64_attribute("/insertion", "newton_budget") == 100);
  CHECK(h5.read_int64_attribute("/insertion", "newton_iterations") > 100);
  CHECK(h5.read_int64_attribute("/insertion", "newton_iterations") <= 130);  // at most one attempt's 30 more
}

TEST_CASE("Every scene and study shipped in studies/scenes is accepted as it stands", "[cli][scene]") {
  // A shipped file that the reader refuses (a key renamed, a range tightened) fails here, not in
  // a user's night. Scenes are parsed; studies are planned (cisim design reads their base scene).
  // Those on SOFA's CT cochlea need ../shared: skipped without it, failed with CI=true.
  if (!cisim::test::shared_data_file("beamadapter-cochlea/cochlea_wall.obj")) return;
  TempDir dir;
  int scenes = 0, studies = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(CISIM_SOURCE_DIR) + "/studies/scenes")) {
    const std::string path = entry.path().string();
    if (entry.path().extension() != ".toml") continue;
    INFO(path);
    if (path.size() > 11 && path.compare(path.size() - 11, 11, "_study.toml") == 0) {
      std::string csv;
      CHECK(run_command("design '" + path + "'", dir, &csv) == 0);
      CHECK(csv.rfind("run_id,cell,repetition", 0) == 0);
      ++studies;
    } else {
      CHECK_NOTHROW(cisim::parse_scene_file(path));
      ++scenes;
    }
  }
  CHECK(scenes >= 8);
  CHECK(studies >= 7);
}

TEST_CASE("cisim run --png draws an insertion's final configuration, a scene without one is refused", "[cli][plots]") {
  if (!cisim::test::have_python_modules("matplotlib, h5py, numpy")) return;
  TempDir dir;
  std::string scene, log;
  REQUIRE(run_command("example-scene", dir, &scene) == 0);
  const std::string from = "target_depth_mm = 20.0";
  REQUIRE(scene.find(from) != std::string::npos);
  scene.replace(scene.find(from), from.size(), "target_depth_mm = 6.0");
  std::ofstream(dir.file("six.toml")) << scene;
  REQUIRE(run_command("run six.toml -o six.h5 --png six.png", dir, &log) == 0);
  INFO(log);
  CHECK_THAT(log, Catch::Contains("wrote ") && Catch::Contains("six.png"));
  CHECK(std::filesystem::file_size(dir.file("six.png")) > 30000u);
  CHECK(std::filesystem::exists(dir.file("six.xmf")));  // --png implies --frames
  std::string static_scene;
  REQUIRE(run_command("example-scene --static", dir, &static_scene) == 0);
  std::ofstream(dir.file("static.toml")) << static_scene;
  CHECK(run_command("run static.toml -o s.h5 --png s.png", dir, &log) == 2);
  CHECK_THAT(log, Catch::Contains("--png draws an insertion"));
  CHECK_FALSE(std::filesystem::exists(dir.file("s.h5")));
  CHECK_FALSE(std::filesystem::exists(dir.file("s.png")));
}

TEST_CASE("cisim run --preset runs an insertion at the preset's resolution, a static scene is refused", "[cli]") {
  TempDir dir;
  const cisim::ResolutionPreset* fast = cisim::find_resolution_preset("fast");
  REQUIRE(fast != nullptr);
  // 30 elements written, 1 mm of push: the preset's elements replace the scene's.
  write_example_scene(dir, "short.toml", {{"elements", "30"}, {"target_depth_mm", "1.0"}});
  std::string log;
  REQUIRE(run_command("run short.toml --preset fast -o short.h5", dir, &log) == 0);
  INFO(log);
  CHECK(log.find("preset fast") != std::string::npos);
  cisim::h5::Reader h5(dir.file("short.h5"));
  const cisim::BeamScene ran = cisim::parse_scene_text(h5.read_string_attribute("/", "scene"), "short.h5");
  CHECK(ran.implant.elements == fast->elements);
  CHECK(ran.insertion.step_mm == fast->step_mm);
  CHECK(ran.solver.residual_tolerance == fast->residual_tolerance);
  CHECK(ran.cochlea.segments_around == fast->segments_around);
  CHECK(ran.cochlea.segments_per_turn == fast->segments_per_turn);
  // A static scene has no increment to set: refused, nothing written.
  std::string scene;
  REQUIRE(run_command("example-scene --static", dir, &scene) == 0);
  std::ofstream(dir.file("static.toml")) << scene;
  CHECK(run_command("run static.toml --preset accurate -o static.h5", dir, &log) == 2);
  CHECK(log.find("--preset") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.file("static.h5")));
  // An unknown name is refused by the command line itself.
  CHECK(run_command("run short.toml --preset quick -o quick.h5", dir, &log) != 0);
  CHECK_FALSE(std::filesystem::exists(dir.file("quick.h5")));
}
