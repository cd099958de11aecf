/// @file test_mesh_io.cpp
/// @brief Loading and saving meshes: the shared real cochlea, round trips, placement, bad input.

#include "engine/geometry/mesh_io.hpp"

#include "tests/support/cli_runner.hpp"
#include "tests/support/shared_data.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace {

using cisim::MeshError;
using cisim::MeshLoadReport;
using cisim::MeshPlacement;
using cisim::TriangleMesh;
using cisim::test::TempDir;
using cisim::test::shared_data_file;

/// Writes text to a file and returns its path.
std::string write_text(const TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = dir.file(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// How many edges are shared by exactly k triangles, for each k that occurs.
std::map<int, int> edge_valence_histogram(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> triangles_per_edge;
  for (const auto& tri : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k];
      const int b = tri[(k + 1) % 3];
      ++triangles_per_edge[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::map<int, int> histogram;
  for (const auto& [edge, count] : triangles_per_edge) ++histogram[count];
  return histogram;
}

/// Componentwise bounding box of the mesh's vertices.
std::pair<Eigen::Vector3d, Eigen::Vector3d> bounding_box(const TriangleMesh& mesh) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (const auto& p : mesh.vertices_mm) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  return {low, high};
}

/// A triangle rotated so its smallest index comes first (same orientation).
std::array<int, 3> canonical(std::array<int, 3> tri) {
  std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
  return tri;
}

/// For each loaded vertex, the index of the expected position within `tolerance_mm`; fails if none.
std::vector<int> match_vertices(const std::vector<Eigen::Vector3d>& loaded, const std::vector<Eigen::Vector3d>& expected,
                                double tolerance_mm) {
  std::vector<int> match;
  for (const auto& p : loaded) {
    int found = -1;
    for (std::size_t e = 0; e < expected.size(); ++e) {
      if ((p - expected[e]).cwiseAbs().maxCoeff() <= tolerance_mm) found = static_cast<int>(e);
    }
    INFO("loaded vertex (" << p.transpose() << ")");
    REQUIRE(found >= 0);
    match.push_back(found);
  }
  return match;
}

/// The loaded triangles in expected numbering, canonical and sorted.
std::vector<std::array<int, 3>> renumbered_triangles(const TriangleMesh& loaded, const std::vector<int>& match) {
  std::vector<std::array<int, 3>> out;
  for (const auto& tri : loaded.triangles) out.push_back(canonical({match[tri[0]], match[tri[1]], match[tri[2]]}));
  std::sort(out.begin(), out.end());
  return out;
}

/// The triangles canonical and sorted, optionally each reversed.
std::vector<std::array<int, 3>> sorted_triangles(const TriangleMesh& mesh, bool reversed = false) {
  std::vector<std::array<int, 3>> out;
  for (const auto& tri : mesh.triangles) {
    out.push_back(canonical(reversed ? std::array<int, 3>{tri[0], tri[2], tri[1]} : tri));
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// An open box (no lid), 8 vertices and 10 triangles, with coordinates that are not round in binary.
TriangleMesh open_box() {
  TriangleMesh box;
  box.name = "open box";
  const double x0 = -1.1, x1 = 2.3, y0 = 0.7, y1 = 3.9, z0 = -0.35, z1 = 1.45;
  box.vertices_mm = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
                     {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}};
  box.triangles = {{0, 2, 1}, {0, 3, 2},   // bottom
                   {0, 1, 5}, {0, 5, 4},   // y = y0
                   {1, 2, 6}, {1, 6, 5},   // x = x1
                   {2, 3, 7}, {2, 7, 6},   // y = y1
                   {3, 0, 4}, {3, 4, 7}};  // x = x0
  return box;
}

/// The float a double is stored as in STL/PLY, or parsed as by assimp.
double as_float(double value) { return static_cast<double>(static_cast<float>(value)); }

}  // namespace

TEST_CASE("load_mesh reads the shared real cochlea wall", "[geometry][mesh_io]") {
  const auto path = shared_data_file("beamadapter-cochlea/cochlea_wall.obj");
  if (!path) return;
  MeshLoadReport report;
  const TriangleMesh wall = cisim::load_mesh(*path, {}, &report);

  CHECK(wall.name == "cochlea_wall");
  // SOURCE.md's counts hold after welding: the OBJ has no two vertices at the same position, no
  // degenerate triangle and no vertex unused by a triangle.
  CHECK(wall.vertex_count() == 4986);
  CHECK(wall.triangle_count() == 10241);
  CHECK(report.vertices == 4986);
  CHECK(report.triangles == 10241);
  CHECK(report.duplicate_vertices_merged == 0);
  CHECK(report.degenerate_dropped == 0);
  CHECK(report.non_triangles_dropped == 0);

  // The file names a material library that does not exist: a warning, not an error.
  REQUIRE(report.warnings.size() == 1);
  CHECK(report.warnings[0].find("cochleeCompleteTroueeSimpleOrientationMegaTrou.mtl") != std::string::npos);

  const auto [low, high] = bounding_box(wall);
  CHECK(low.x() == Approx(-2.06).margin(0.005));
  CHECK(high.x() == Approx(7.51).margin(0.005));
  CHECK(low.y() == Approx(-3.54).margin(0.005));
  CHECK(high.y() == Approx(3.67).margin(0.005));
  CHECK(low.z() == Approx(-4.28).margin(0.005));
  CHECK(high.z() == Approx(1.47).margin(0.005));

  // SOURCE.md: 60 boundary edges, 119 edges shared by 4 triangles, 33 by 3, 1 by 6.
  const std::map<int, int> valence = edge_valence_histogram(wall);
  CHECK(valence.at(1) == 60);
  CHECK(valence.at(3) == 33);
  CHECK(valence.at(4) == 119);
  CHECK(valence.at(6) == 1);
  CHECK(valence.at(2) == 15041);  // the rest: counted here, not in SOURCE.md
  CHECK(valence.count(5) == 0);
  CHECK(valence.rbegin()->first == 6);
  // Euler: every triangle has 3 edge uses.
  int edge_uses = 0;
  for (const auto& [k, edges] : valence) edge_uses += k * edges;
  CHECK(edge_uses == 3 * 10241);
}

TEST_CASE("load_mesh reads the shared basilar membrane", "[geometry][mesh_io]") {
  const auto path = shared_data_file("beamadapter-cochlea/basilar_membrane.obj");
  if (!path) return;
  MeshLoadReport report;
  const TriangleMesh membrane = cisim::load_mesh(*path, {}, &report);

  CHECK(membrane.name == "basilar_membrane");
  // SOURCE.md's 699 counts the file's "v" lines; one of them (line 545, at (4.680912, -0.092589,
  // -2.754510)) is used by no face, and the loader keeps only vertices that triangles use.
  CHECK(membrane.vertex_count() == 698);
  const Eigen::Vector3d unused_vertex = Eigen::Vector3d(4.680912, -0.092589, -2.754510).unaryExpr(&as_float);
  CHECK(std::none_of(membrane.vertices_mm.begin(), membrane.vertices_mm.end(),
                     [&](const Eigen::Vector3d& p) { return (p - unused_vertex).norm() < 1e-6; }));
  CHECK(membrane.triangle_count() == 1176);
  CHECK(report.duplicate_vertices_merged == 0);
  CHECK(report.degenerate_dropped == 0);
  CHECK(report.non_triangles_dropped == 0);
  const std::map<int, int> valence = edge_valence_histogram(membrane);
  CHECK(valence.at(1) == 218);
  // An open ribbon: every other edge is shared by exactly two triangles.
  CHECK(valence.size() == 2);
  CHECK(valence.at(2) == (3 * 1176 - 218) / 2);
}

TEST_CASE("load_mesh gives the same mesh bit for bit on every load", "[geometry][mesh_io]") {
  const auto path = shared_data_file("beamadapter-cochlea/cochlea_wall.obj");
  if (!path) return;
  const TriangleMesh first = cisim::load_mesh(*path);
  const TriangleMesh second = cisim::load_mesh(*path);
  CHECK(first.vertices_mm == second.vertices_mm);
  CHECK(first.triangles == second.triangles);
}

TEST_CASE("save_mesh then load_mesh round-trips an open box in STL, OBJ and PLY", "[geometry][mesh_io]") {
  const TempDir dir;
  const TriangleMesh box = open_box();
  std::vector<Eigen::Vector3d> stored_positions;
  for (const auto& p : box.vertices_mm) stored_positions.push_back(p.unaryExpr(&as_float));

  for (const std::string name : {"box.stl", "box.obj", "box.ply", "BOX.STL"}) {
    SECTION(name) {
      const std::string path = dir.file(name);
      cisim::save_mesh(path, {&box});
      MeshLoadReport report;
      const TriangleMesh loaded = cisim::load_mesh(path, {}, &report);

      CHECK(loaded.name == std::filesystem::path(name).stem().string());
      REQUIRE(loaded.vertex_count() == 8);
      REQUIRE(loaded.triangle_count() == 10);
      CHECK(report.degenerate_dropped == 0);
      CHECK(report.warnings.empty());
      // Coordinates pass through single precision (in the file for STL/PLY, in assimp for OBJ):
      // they come back as the nearest float, to within one float ulp for assimp's OBJ parser.
      const std::vector<int> match = match_vertices(loaded.vertices_mm, stored_positions, 4e-7);
      std::vector<int> sorted_match = match;
      std::sort(sorted_match.begin(), sorted_match.end());
      CHECK(sorted_match == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
      CHECK(renumbered_triangles(loaded, match) == sorted_triangles(box));
      if (name == "box.ply") {
        // Binary floats: exactly the nearest float, no parsing involved.
        for (int v = 0; v < 8; ++v) CHECK(loaded.vertices_mm[v] == stored_positions[match[v]]);
      }
    }
  }
}

TEST_CASE("STL's per-facet vertex copies are welded and counted", "[geometry][mesh_io]") {
  const TempDir dir;
  const TriangleMesh box = open_box();
  const std::string path = dir.file("box.stl");
  cisim::save_mesh(path, {&box});
  MeshLoadReport report;
  cisim::load_mesh(path, {}, &report);
  // 30 facet corners. assimp joins the corners that share a position and a facet normal (the two
  // triangles of each flat side share two), leaving 4 per side x 5 sides = 20; our weld then
  // merges the 12 copies left at the box's 8 corners.
  CHECK(report.vertices == 8);
  CHECK(report.duplicate_vertices_merged == 12);
}

TEST_CASE("load_mesh reads an ascii STL", "[geometry][mesh_io]") {
  const TempDir dir;
  const std::string path = write_text(dir, "two.stl",
                                      "solid two\n"
                                      " facet normal 0 0 1\n  outer loop\n"
                                      "   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
                                      "  endloop\n endfacet\n"
                                      " facet normal 1 0 0\n  outer loop\n"
                                      "   vertex 1 0 0\n   vertex 0 0 0\n   vertex 0.5 0 -1\n"
                                      "  endloop\n endfacet\n"
                                      "endsolid two\n");
  MeshLoadReport report;
  const TriangleMesh mesh = cisim::load_mesh(path, {}, &report);
  CHECK(mesh.vertex_count() == 4);
  CHECK(mesh.triangle_count() == 2);
  const std::map<int, int> valence = edge_valence_histogram(mesh);
  CHECK(valence.at(2) == 1);  // the shared edge survived the weld
  CHECK(valence.at(1) == 4);
}

TEST_CASE("load_mesh merges an OBJ's objects and welds their seam", "[geometry][mesh_io]") {
  const TempDir dir;
  TriangleMesh first;
  first.name = "first";
  first.vertices_mm = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  first.triangles = {{0, 1, 2}};
  TriangleMesh second;
  second.name = "second";
  second.vertices_mm = {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  second.triangles = {{0, 1, 2}};
  const std::string path = dir.file("pair.obj");
  cisim::save_mesh(path, {&first, &second});

  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(text.find("o first\n") != std::string::npos);
  CHECK(text.find("o second\n") != std::string::npos);

  MeshLoadReport report;
  const TriangleMesh merged = cisim::load_mesh(path, {}, &report);
  CHECK(merged.vertex_count() == 4);
  CHECK(merged.triangle_count() == 2);
  CHECK(report.duplicate_vertices_merged == 2);  // (1,0,0) and (0,1,0) of the second object
  // Vertices in order of first appearance: the first object's three, then (1,1,0).
  CHECK(merged.vertices_mm[0] == Eigen::Vector3d(0, 0, 0));
  CHECK(merged.vertices_mm[1] == Eigen::Vector3d(1, 0, 0));
  CHECK(merged.vertices_mm[2] == Eigen::Vector3d(0, 1, 0));
  CHECK(merged.vertices_mm[3] == Eigen::Vector3d(1, 1, 0));
  CHECK(merged.triangles == std::vector<std::array<int, 3>>{{0, 1, 2}, {1, 3, 2}});
}

TEST_CASE("load_mesh welds only exactly equal positions", "[geometry][mesh_io]") {
  const TempDir dir;
  // Two triangles whose corners are 1e-6 mm apart (distinct floats): they must stay apart.
  const std::string path = write_text(dir, "near.obj",
                                      "v 1 0 0\nv 0 1 0\nv 0 0 0\n"
                                      "v 1.000001 0 0\nv 0 1.000001 0\nv 1 1 0\n"
                                      "f 1 2 3\nf 4 6 5\n");
  MeshLoadReport report;
  const TriangleMesh mesh = cisim::load_mesh(path, {}, &report);
  CHECK(mesh.vertex_count() == 6);
  CHECK(report.duplicate_vertices_merged == 0);
}

TEST_CASE("load_mesh applies scale, rotation, translation and winding flip", "[geometry][mesh_io]") {
  const TempDir dir;
  // A tetrahedron with one face missing, written in metres.
  TriangleMesh tet;
  tet.name = "tet";
  tet.vertices_mm = {{0, 0, 0}, {0.002, 0, 0}, {0, 0.001, 0}, {0.0005, 0.0005, 0.004}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}};
  const std::string path = dir.file("tet.obj");
  cisim::save_mesh(path, {&tet});

  MeshPlacement placement;
  placement.scale = 1000.0;
  placement.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 2).normalized()).toRotationMatrix();
  placement.translation_mm = {10.0, -20.0, 5.5};
  placement.flip_winding = true;
  MeshLoadReport report;
  const TriangleMesh placed = cisim::load_mesh(path, placement, &report);

  std::vector<Eigen::Vector3d> expected;
  for (const auto& p : tet.vertices_mm) {
    expected.push_back(placement.rotation * (1000.0 * p.unaryExpr(&as_float)) + placement.translation_mm);
  }
  REQUIRE(placed.vertex_count() == 4);
  REQUIRE(placed.triangle_count() == 3);
  // Tolerance: float rounding of the input (about 1e-7 relative of 4 mm), not the placement.
  const std::vector<int> match = match_vertices(placed.vertices_mm, expected, 1e-6);
  for (int v = 0; v < 4; ++v) CHECK((placed.vertices_mm[v] - expected[match[v]]).norm() < 1e-6);
  // Lengths are kept and scaled: the edge from vertex 0 to 3 is |(0.5, 0.5, 4)| mm.
  const auto loaded_index = [&](int original) {
    return static_cast<int>(std::find(match.begin(), match.end(), original) - match.begin());
  };
  CHECK((placed.vertices_mm[loaded_index(3)] - placed.vertices_mm[loaded_index(0)]).norm() ==
        Approx(std::sqrt(0.25 + 0.25 + 16.0)).epsilon(1e-6));
  // The first vertex (the origin) lands on the translation.
  CHECK((placed.vertices_mm[loaded_index(0)] - placement.translation_mm).norm() == 0.0);
  CHECK(renumbered_triangles(placed, match) == sorted_triangles(tet, /*reversed=*/true));
  CHECK(renumbered_triangles(placed, match) != sorted_triangles(tet));

  SECTION("without flip the winding is the file's") {
    placement.flip_winding = false;
    const TriangleMesh kept = cisim::load_mesh(path, placement);
    const std::vector<int> kept_match = match_vertices(kept.vertices_mm, expected, 1e-6);
    CHECK(renumbered_triangles(kept, kept_match) == sorted_triangles(tet));
  }
}

TEST_CASE("load_mesh refuses an invalid placement", "[geometry][mesh_io]") {
  const TempDir dir;
  const TriangleMesh box = open_box();
  const std::string path = dir.file("box.obj");
  cisim::save_mesh(path, {&box});

  MeshPlacement placement;
  SECTION("zero scale") { placement.scale = 0.0; }
  SECTION("negative scale") { placement.scale = -1.0; }
  SECTION("NaN scale") { placement.scale = std::nan(""); }
  SECTION("not orthonormal") { placement.rotation = 2.0 * Eigen::Matrix3d::Identity(); }
  SECTION("a reflection") { placement.rotation = Eigen::Vector3d(1, 1, -1).asDiagonal(); }
  SECTION("off by 1e-6") { placement.rotation(0, 1) = 1e-6; }
  SECTION("infinite translation") { placement.translation_mm.x() = std::numeric_limits<double>::infinity(); }
  try {
    cisim::load_mesh(path, placement);
    FAIL("no MeshError");
  } catch (const MeshError& error) {
    CHECK(std::string(error.what()).rfind(path + ": placement", 0) == 0);
    CHECK(error.path() == path);
  }
}

TEST_CASE("load_mesh reports bad files with their path", "[geometry][mesh_io]") {
  const TempDir dir;
  std::string path;
  std::string expected_text;
  SECTION("missing file") {
    path = dir.file("nowhere.obj");
    expected_text = "file not found";
  }
  SECTION("empty file") {
    path = write_text(dir, "empty.obj", "");
    expected_text = "empty";
  }
  SECTION("unknown format") {
    path = write_text(dir, "mesh.xyz", "v 0 0 0\n");
    expected_text = "unknown mesh format '.xyz'";
  }
  SECTION("a directory") {
    path = dir.file("folder.obj");
    std::filesystem::create_directory(path);
    expected_text = "directory";
  }
  SECTION("not a mesh") {
    path = write_text(dir, "garbage.stl", std::string(100, '\x01'));
    expected_text = "cannot read mesh: Failed to determine STL storage representation";  // assimp's words
  }
  SECTION("no faces at all") {
    path = write_text(dir, "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    expected_text = "no triangles";
  }
  SECTION("only degenerate triangles") {
    // A repeated vertex and three collinear points: nothing left after dropping them.
    path = write_text(dir, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n");
    expected_text = "no triangles left after dropping 2 degenerate ones";
  }
  SECTION("NaN coordinate") {
    // assimp 5.2's parser reads "nan" as a NaN (and "inf" as infinity); the loader refuses it.
    path = write_text(dir, "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    expected_text = "vertex 0 has a NaN or infinite coordinate";
  }
  SECTION("infinite coordinate") {
    path = write_text(dir, "inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n");
    expected_text = "vertex 1 has a NaN or infinite coordinate";
  }
  SECTION("face index out of range") {
    path = write_text(dir, "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    expected_text = "cannot read mesh: OBJ: vertex index out of range";  // assimp refuses it itself
  }
  // Inputs that crashed or hung assimp 5.2 (issue 18): refused with a message instead.
  const std::string ply_head =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n";
  SECTION("a negative PLY face index (assimp's post-processing segfaulted)") {
    path = write_text(dir, "negative.ply", ply_head + "3 0 1 -1\n");
    expected_text = "face 1 names vertex -1 of 4";
  }
  SECTION("a PLY face of no vertices (assimp aborted)") {
    path = write_text(dir, "empty_face.ply", ply_head + "0\n");
    expected_text = "face 1 names no vertex";
  }
  SECTION("an ASCII PLY whose vertex count exceeds its data (assimp loaded it anyway)") {
    path = write_text(dir, "short.ply",
                      "ply\nformat ascii 1.0\nelement vertex 400\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    expected_text = "the PLY header's element counts need at least 2402 bytes of data, and 26 follow the header";
  }
  SECTION("a binary PLY whose face count says a gigabyte (assimp allocated and zeroed it)") {
    std::string bytes =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 100000000\nproperty list uchar int vertex_indices\nend_header\n";
    bytes += std::string(36 + 13, '\0');  // 3 vertices, one face's worth
    path = write_text(dir, "huge.ply", bytes);
    expected_text = "need at least 100000036 bytes of data, and 49 follow the header";
  }
  SECTION("a PLY header without end_header (assimp read forever)") {
    path = write_text(dir, "endless.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n0 0 0\n");
    expected_text = "the PLY header has no end_header line";
  }
  // The mesh fuzzer's hangs of 2026-12-21 (tests/fuzz/regressions/mesh/ply_*), made readable.
  SECTION("a PLY header line that is no PLY keyword (assimp seeked to and fro over the file forever)") {
    path = write_text(dir, "keyword.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nend_headerader\nelement face 1\nproperty list uchar int vertex_indices\n"
                      "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    expected_text = "line 7 of the PLY header is none of format, comment, obj_info, element, property and end_header";
  }
  SECTION("an element without properties counted 3.3e18 times (assimp looped over it)") {
    path = write_text(dir, "bare.ply", ply_head.substr(0, ply_head.find("element face")) +
                                          "element pad 3333333366666666668\n" + ply_head.substr(ply_head.find("element face")));
    expected_text = "the PLY header's element counts need at least 33333333666666";  // 3.3e18 as a double
  }
  SECTION("an element count that is no whole number") {
    path = write_text(dir, "count.ply", "ply\nformat ascii 1.0\nelement vertex 3.5\nproperty float x\nend_header\n0\n");
    expected_text = "line 3 of the PLY header is not an element line with a name and a whole, non-negative count";
  }
  SECTION("a NUL inside a header keyword") {
    path = write_text(dir, "nul.ply", std::string("ply\nformat ascii 1.0\nelem") + '\0' + "ent vertex 3\nend_header\n");
    expected_text = "line 3 of the PLY header has a byte that is not printable ASCII outside a comment";
  }
  SECTION("a property of an unknown type") {
    path = write_text(dir, "type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty floa x\nend_header\n0\n");
    expected_text = "line 4 of the PLY header is not a property line";
  }
  INFO("path " << path);
  try {
    cisim::load_mesh(path);
    FAIL("no MeshError");
  } catch (const MeshError& error) {
    const std::string message = error.what();
    INFO("message: " << message);
    CHECK(message.rfind(path + ": ", 0) == 0);
    CHECK(message.find(expected_text) != std::string::npos);
  }
}

TEST_CASE("load_mesh drops and counts degenerate triangles, points and lines", "[geometry][mesh_io]") {
  const TempDir dir;
  const std::string path = write_text(dir, "mixed.obj",
                                      "mtllib nothere.mtl\n"
                                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nv 5 5 5\n"
                                      "f 1 2 3\nf 2 4 3\n"
                                      "f 1 4 5\n"  // collinear: zero area
                                      "f 2 2 3\n"  // repeated vertex
                                      "l 1 6\n"    // a line
                                      "p 6\n");    // a point
  MeshLoadReport report;
  const TriangleMesh mesh = cisim::load_mesh(path, {}, &report);
  CHECK(mesh.triangle_count() == 2);
  CHECK(report.triangles == 2);
  CHECK(report.degenerate_dropped == 2);
  CHECK(report.non_triangles_dropped == 2);
  // (2,2,0) was only used by a dropped triangle, (5,5,5) only by the line and the point.
  CHECK(mesh.vertex_count() == 4);
  for (const auto& p : mesh.vertices_mm) CHECK(p.maxCoeff() <= 1.0);
  const auto has_warning = [&](const std::string& text) {
    return std::any_of(report.warnings.begin(), report.warnings.end(),
                       [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  CHECK(has_warning("dropped 2 degenerate triangles"));
  CHECK(has_warning("dropped 2 points or lines"));
  CHECK(has_warning("'nothere.mtl' not found"));
  CHECK(report.warnings.size() == 3);
}

TEST_CASE("check_and_clean refuses unusable in-memory meshes", "[geometry][mesh_io]") {
  const std::string source = "in-memory test mesh";
  TriangleMesh mesh = open_box();
  std::string expected_text;
  SECTION("NaN coordinate") {
    mesh.vertices_mm[5].y() = std::nan("");
    expected_text = "vertex 5 has a NaN or infinite coordinate";
  }
  SECTION("infinite coordinate") {
    mesh.vertices_mm[0].z() = -std::numeric_limits<double>::infinity();
    expected_text = "vertex 0 has a NaN or infinite coordinate";
  }
  SECTION("index past the end") {
    mesh.triangles[3][1] = 8;
    expected_text = "triangle 3 has vertex index 8 out of range";
  }
  SECTION("negative index") {
    mesh.triangles[9][2] = -1;
    expected_text = "triangle 9 has vertex index -1 out of range";
  }
  SECTION("no triangles") {
    mesh.triangles.clear();
    expected_text = "no triangles";
  }
  SECTION("no vertices either") {
    mesh = TriangleMesh{};
    expected_text = "no triangles";
  }
  try {
    cisim::check_and_clean(mesh, source);
    FAIL("no MeshError");
  } catch (const MeshError& error) {
    const std::string message = error.what();
    INFO("message: " << message);
    CHECK(message.rfind(source + ": ", 0) == 0);
    CHECK(message.find(expected_text) != std::string::npos);
  }
}

TEST_CASE("check_and_clean drops degenerate triangles and keeps the rest in order", "[geometry][mesh_io]") {
  TriangleMesh mesh = open_box();
  const auto original = mesh.triangles;
  mesh.triangles.insert(mesh.triangles.begin() + 2, {4, 4, 5});  // repeated index
  mesh.triangles.push_back({0, 1, 1});                           // repeated index
  // Vertices 0 (-1.1, 0.7, -0.35) and 4 (-1.1, 0.7, 1.45) lie on a vertical line.
  mesh.vertices_mm.push_back({-1.1, 0.7, 5.0});         // 8: on that line
  mesh.vertices_mm.push_back({-1.1 + 1e-9, 0.7, 5.0});  // 9: a nanometre off it
  mesh.triangles.push_back({0, 4, 8});                  // zero area: dropped
  mesh.triangles.push_back({0, 4, 9});                  // a sliver, but a triangle: kept
  const int dropped = cisim::check_and_clean(mesh, "in-memory");
  CHECK(dropped == 3);
  REQUIRE(mesh.triangle_count() == 11);
  CHECK(std::equal(original.begin(), original.end(), mesh.triangles.begin()));
  CHECK(mesh.triangles.back() == std::array<int, 3>{0, 4, 9});
  CHECK(mesh.vertex_count() == 10);  // check_and_clean never removes vertices
}

TEST_CASE("save_mesh refuses what it cannot write and leaves no file behind", "[geometry][mesh_io]") {
  const TempDir dir;
  const TriangleMesh box = open_box();
  TriangleMesh broken = open_box();
  std::string path;
  std::vector<const TriangleMesh*> meshes{&box};
  std::string expected_text;
  SECTION("unknown extension") {
    path = dir.file("box.xyz");
    expected_text = "unknown mesh format '.xyz'";
  }
  SECTION("no extension") {
    path = dir.file("box");
    expected_text = "unknown mesh format";
  }
  SECTION("no meshes") {
    path = dir.file("box.obj");
    meshes.clear();
    expected_text = "no meshes";
  }
  SECTION("a null mesh") {
    path = dir.file("box.ply");
    meshes.push_back(nullptr);
    expected_text = "mesh 1 is null";
  }
  SECTION("directory missing") {
    path = dir.file("not/here/box.stl");
    expected_text = "does not exist";
  }
  SECTION("index out of range") {
    path = dir.file("box.stl");
    broken.triangles[0][0] = 42;
    meshes = {&broken};
    expected_text = "out of range";
  }
  try {
    cisim::save_mesh(path, meshes);
    FAIL("no MeshError");
  } catch (const MeshError& error) {
    const std::string message = error.what();
    INFO("message: " << message);
    CHECK(message.rfind(path + ": ", 0) == 0);
    CHECK(message.find(expected_text) != std::string::npos);
  }
  CHECK(std::filesystem::is_empty(dir.path));
}

TEST_CASE("save_mesh replaces an existing file and leaves no temp file", "[geometry][mesh_io]") {
  const TempDir dir;
  const std::string path = write_text(dir, "box.obj", "old content\n");
  const TriangleMesh box = open_box();
  cisim::save_mesh(path, {&box});
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path)) ++files;
  CHECK(files == 1);
  CHECK(cisim::load_mesh(path).triangle_count() == 10);
}

TEST_CASE("binary STL and PLY have the sizes their headers promise", "[geometry][mesh_io]") {
  const TempDir dir;
  const TriangleMesh box = open_box();
  const TriangleMesh second = open_box();
  cisim::save_mesh(dir.file("two.stl"), {&box, &second});
  // 80-byte header, a 4-byte count, 50 bytes per facet.
  CHECK(std::filesystem::file_size(dir.file("two.stl")) == 84u + 50u * 20u);
  MeshLoadReport report;
  const TriangleMesh loaded = cisim::load_mesh(dir.file("two.stl"), {}, &report);
  // The two identical boxes weld into one, with every facet twice.
  CHECK(loaded.vertex_count() == 8);
  CHECK(loaded.triangle_count() == 20);
  // The open box has 17 edges (V - E + F = 1 for a disc): 4 on the rim, 13 inside.
  const std::map<int, int> valence = edge_valence_histogram(loaded);
  CHECK(valence.at(2) == 4);
  CHECK(valence.at(4) == 13);
  CHECK(valence.size() == 2);
  cisim::save_mesh(dir.file("two.ply"), {&box, &second});
  const TriangleMesh ply = cisim::load_mesh(dir.file("two.ply"));
  CHECK(ply.vertex_count() == 8);
  CHECK(ply.triangle_count() == 20);
}

TEST_CASE("an OBJ naming a material file whose name the system refuses loads, with a warning", "[geometry][mesh_io]") {
  // mtllib with a 255-character name: std::filesystem::exists threw "File name too long".
  const TempDir dir;
  const std::string path = write_text(dir, "long_mtllib.obj", "mtllib " + std::string(255, 'a') +
                                                                  ".mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  cisim::MeshLoadReport report;
  const cisim::TriangleMesh mesh = cisim::load_mesh(path, {}, &report);
  CHECK(mesh.triangle_count() == 1);
  REQUIRE(report.warnings.size() == 1);
  CHECK(report.warnings[0].find("not found; materials ignored") != std::string::npos);
}
