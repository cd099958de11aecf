// Surface index: the Embree BVH query against the brute-force scan (bit-identical hits) on a
// procedural tube with a hole and a non-manifold fin and on the real cochlea meshes; concurrency;
// the search radius; the tie rule; topology counts; which side the normal and the sign point to.
#include "engine/geometry/surface_index.hpp"

#include "engine/geometry/mesh_io.hpp"
#include "engine/geometry/parametric_cochlea.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using cisim::SurfaceFeature;
using cisim::SurfaceHit;
using cisim::SurfaceIndex;
using cisim::TriangleMesh;
using Vec = Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// An open wavy tube along z (radius about 1.5 mm, length 10 mm), wound with normals into the
/// lumen, with a hole (a block of quads removed) and a non-manifold fin: a strip of triangles
/// on a row of tube edges, pointing into the lumen, making those edges shared by 3 triangles.
TriangleMesh wavy_tube(int n_theta, int n_z, bool with_hole = true, bool with_fin = true) {
  TriangleMesh m;
  m.name = "wavy tube";
  const double length_mm = 10.0;
  const auto radius = [](double theta, double z) { return 1.5 + 0.2 * std::sin(3.0 * theta) * std::sin(z); };
  for (int j = 0; j <= n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      const double theta = 2.0 * std::numbers::pi * i / n_theta, z = length_mm * j / n_z;
      const double r = radius(theta, z);
      m.vertices_mm.emplace_back(r * std::cos(theta), r * std::sin(theta), z);
    }
  const auto id = [&](int i, int j) { return j * n_theta + (i % n_theta); };
  for (int j = 0; j < n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      // A hole: a block of quads on the far side, around z = 6.5 mm.
      if (with_hole && i >= n_theta / 2 && i < n_theta / 2 + 3 && j >= (n_z * 6) / 10 && j < (n_z * 6) / 10 + 3)
        continue;
      // Seen from the axis, (i, j) -> (i, j+1) -> (i+1, j) is counter-clockwise: normal inward.
      m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      m.triangles.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  if (with_fin) {
    // Fin on the vertical edges at theta = 0 for z in [2, 4] mm: new vertices 0.5 mm inward.
    const int j0 = n_z / 5, j1 = (2 * n_z) / 5;
    std::vector<int> inner;
    for (int j = j0; j <= j1; ++j) {
      const Vec& v = m.vertices_mm[id(0, j)];
      inner.push_back(m.vertex_count());
      m.vertices_mm.emplace_back(v.x() - 0.5, v.y(), v.z());
    }
    for (int j = j0; j < j1; ++j) {
      const int k = j - j0;
      m.triangles.push_back({id(0, j), inner[k], id(0, j + 1)});
      m.triangles.push_back({inner[k], inner[k + 1], id(0, j + 1)});
    }
  }
  return m;
}

/// The real mesh from ../shared, or nullopt (then the test WARNs, or FAILs when CI=true).
std::optional<TriangleMesh> real_mesh(const std::string& file) {
  const std::string path = std::string(CISIM_SHARED_DIR) + "/data/beamadapter-cochlea/" + file;
  if (!std::filesystem::exists(path)) {
    const char* ci = std::getenv("CI");
    if (ci != nullptr && std::string(ci) == "true") FAIL("missing test data " << path);
    WARN("missing test data " << path << ": skipped");
    return std::nullopt;
  }
  TriangleMesh m = cisim::load_mesh(path);
  m.name = file;
  return m;
}

/// Query points near a mesh: on triangles with random offsets, exactly on vertices and edges,
/// along face normals, and anywhere in the (padded) bounding box.
std::vector<Vec> query_points(const TriangleMesh& m, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> tri(0, m.triangle_count() - 1);
  Vec lo = m.vertices_mm[0], hi = m.vertices_mm[0];
  for (const auto& v : m.vertices_mm) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  lo.array() -= 1.0;
  hi.array() += 1.0;
  std::vector<Vec> out;
  for (int i = 0; i < n; ++i) {
    const auto& t = m.triangles[tri(rng)];
    const Vec &a = m.vertices_mm[t[0]], &b = m.vertices_mm[t[1]], &c = m.vertices_mm[t[2]];
    double s = u01(rng), r = u01(rng);
    if (s + r > 1.0) s = 1.0 - s, r = 1.0 - r;
    const Vec on = a + s * (b - a) + r * (c - a);
    const Vec normal = (b - a).cross(c - a).normalized();
    switch (i % 8) {
      case 0: case 1: case 2: out.push_back(on + 0.3 * Vec(g(rng), g(rng), g(rng))); break;
      case 3: out.push_back(on + (u01(rng) - 0.5) * normal); break;
      case 4: out.push_back(i % 16 == 4 ? a : on); break;          // exactly on a vertex / the face
      case 5: out.push_back(a + u01(rng) * (b - a)); break;          // on an edge, up to rounding
      case 6: out.push_back(a + 0.5 * (b - a) + 1e-9 * g(rng) * normal); break;
      default: out.push_back(lo + (hi - lo).cwiseProduct(Vec(u01(rng), u01(rng), u01(rng)))); break;
    }
  }
  return out;
}

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool bit_equal(const Vec& a, const Vec& b) { return bit_equal(a.x(), b.x()) && bit_equal(a.y(), b.y()) && bit_equal(a.z(), b.z()); }

/// Every field of two hits is identical, bit for bit.
bool same_hit(const SurfaceHit& x, const SurfaceHit& y) {
  return x.found == y.found && x.feature == y.feature && x.feature_index == y.feature_index &&
         x.triangle == y.triangle && bit_equal(x.distance_mm, y.distance_mm) &&
         bit_equal(x.signed_distance_mm, y.signed_distance_mm) && bit_equal(x.point_mm, y.point_mm) &&
         bit_equal(x.normal, y.normal) && bit_equal(x.contact_normal, y.contact_normal);
}

/// BVH against brute force on n query points, with a contact-like radius and an unbounded one.
void check_against_brute_force(const SurfaceIndex& index, int n, unsigned seed) {
  const auto queries = query_points(index.mesh(), n, seed);
  double max_distance_diff = 0.0;
  int feature_mismatch = 0, not_identical = 0, found = 0;
  int kinds[4] = {};
  for (double radius : {0.5, kInf}) {
    for (const auto& q : queries) {
      const SurfaceHit bvh = index.closest_point(q, radius);
      const SurfaceHit ref = index.closest_point_brute_force(q, radius);
      if (bvh.found != ref.found || bvh.feature != ref.feature || bvh.feature_index != ref.feature_index)
        ++feature_mismatch;
      if (bvh.found && ref.found) max_distance_diff = std::max(max_distance_diff, std::abs(bvh.distance_mm - ref.distance_mm));
      not_identical += !same_hit(bvh, ref);
      found += bvh.found;
      ++kinds[static_cast<int>(bvh.feature)];
    }
  }
  // The reporting line the issue asks for.
  WARN(index.mesh().name << ": " << 2 * n << " queries (radius 0.5 mm and unbounded), " << found
                         << " found (face " << kinds[1] << ", edge " << kinds[2] << ", vertex " << kinds[3]
                         << "); max |d_bvh - d_brute| = " << max_distance_diff << " mm; feature mismatches "
                         << feature_mismatch << "; hits not bit-identical " << not_identical);
  CHECK(max_distance_diff <= 1e-12);
  CHECK(feature_mismatch == 0);
  CHECK(not_identical == 0);
  CHECK(kinds[2] > 0);  // edges and vertices are exercised
  CHECK(kinds[3] > 0);
}

/// The unsigned distance is correct against a plain scan computed here (no kernel involved).
double naive_distance(const TriangleMesh& m, const Vec& p) {
  double best = kInf;
  for (const auto& t : m.triangles) {
    const Vec &a = m.vertices_mm[t[0]], &b = m.vertices_mm[t[1]], &c = m.vertices_mm[t[2]];
    const auto seg = [&](const Vec& s, const Vec& e) {
      const Vec d = e - s;
      const double tt = std::clamp((p - s).dot(d) / d.squaredNorm(), 0.0, 1.0);
      return (p - (s + tt * d)).norm();
    };
    best = std::min({best, seg(a, b), seg(b, c), seg(c, a)});
    const Vec n = (b - a).cross(c - a).normalized();
    const Vec pp = p - (p - a).dot(n) * n;
    const double w0 = (b - pp).cross(c - pp).dot(n), w1 = (c - pp).cross(a - pp).dot(n), w2 = (a - pp).cross(b - pp).dot(n);
    if (w0 >= 0 && w1 >= 0 && w2 >= 0) best = std::min(best, std::abs((p - a).dot(n)));
  }
  return best;
}

}  // namespace

TEST_CASE("surface index: topology of the procedural tube", "[geometry][surface_index]") {
  const int nt = 32, nz = 20;
  const SurfaceIndex index(wavy_tube(nt, nz));
  const auto& topo = index.topology();
  // Boundary: the tube's 2 open ends (nt edges each), the hole's rim (a 3x3 block of quads: 12
  // edges) and the fin's free edges (its inner edge, one per quad, and its 2 ends).
  const int fin_quads = (2 * nz) / 5 - nz / 5;
  CHECK(topo.non_manifold_edges == fin_quads);  // the tube edges the fin hangs on
  CHECK(topo.max_triangles_per_edge == 3);
  CHECK(topo.boundary_edges == 2 * nt + 12 + (fin_quads + 2));
  CHECK(topo.inconsistently_wound_edges == fin_quads);  // odd count: cannot pair up
  CHECK(topo.degenerate_triangles == 0);
  // Euler-style check: every triangle has 3 edges, each edge counted by its triangles.
  int sum = 0;
  for (int e = 0; e < index.edge_count(); ++e) sum += index.edge_triangle_count(e);
  CHECK(sum == 3 * index.mesh().triangle_count());
  // Edge ids are sorted pairs, lower id first.
  for (int e = 1; e < index.edge_count(); ++e) {
    CHECK(index.edge(e)[0] < index.edge(e)[1]);
    CHECK(index.edge(e - 1) < index.edge(e));
  }
}

TEST_CASE("surface index: an inconsistently wound edge is counted", "[geometry][surface_index]") {
  TriangleMesh m;
  m.vertices_mm = {Vec(0, 0, 0), Vec(1, 0, 0), Vec(0, 1, 0), Vec(1, 1, 0)};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  CHECK(SurfaceIndex(m).topology().inconsistently_wound_edges == 0);
  m.triangles[1] = {1, 2, 3};  // traverses (1, 2) the same way as the first
  const SurfaceIndex index(m);
  CHECK(index.topology().inconsistently_wound_edges == 1);
  CHECK(index.topology().boundary_edges == 4);
  CHECK(index.topology().edges == 5);
}

TEST_CASE("surface index: BVH equals brute force on a procedural tube", "[geometry][surface_index]") {
  const SurfaceIndex index(wavy_tube(48, 40));
  check_against_brute_force(index, 4000, 1);
  // The unsigned distance itself is right (independent scan, plain Eigen).
  const auto qs = query_points(index.mesh(), 300, 2);
  double worst = 0.0;
  for (const auto& q : qs) worst = std::max(worst, std::abs(index.closest_point(q, kInf).distance_mm - naive_distance(index.mesh(), q)));
  CHECK(worst <= 1e-12);
}

TEST_CASE("surface index: BVH equals brute force on the real wall and membrane", "[geometry][surface_index]") {
  for (const char* file : {"cochlea_wall.obj", "basilar_membrane.obj"}) {
    auto mesh = real_mesh(file);
    if (!mesh) continue;
    const SurfaceIndex index(std::move(*mesh));
    const auto& t = index.topology();
    WARN(file << ": " << index.mesh().vertex_count() << " vertices, " << index.mesh().triangle_count()
              << " triangles, " << t.edges << " edges, " << t.boundary_edges << " boundary, " << t.non_manifold_edges
              << " non-manifold (max " << t.max_triangles_per_edge << " triangles), " << t.inconsistently_wound_edges
              << " inconsistently wound, " << t.degenerate_triangles << " degenerate");
    if (std::string(file) == "cochlea_wall.obj") {
      // As documented in ../shared/data/beamadapter-cochlea/SOURCE.md.
      CHECK(t.boundary_edges == 60);
      CHECK(t.non_manifold_edges == 119 + 33 + 1);
      CHECK(t.max_triangles_per_edge == 6);
    } else {
      CHECK(t.boundary_edges == 218);
      CHECK(t.non_manifold_edges == 0);
    }
    check_against_brute_force(index, 3000, 3);
  }
}

TEST_CASE("surface index: BVH equals brute force on the generated cochlea", "[geometry][surface_index]") {
  cisim::CochleaModel model = cisim::generate_cochlea(cisim::CochleaSpec{});
  model.wall.name = "generated wall";
  model.membrane.name = "generated membrane";
  for (TriangleMesh* m : {&model.wall, &model.membrane}) {
    const SurfaceIndex index(std::move(*m));
    const auto& t = index.topology();
    WARN(index.mesh().name << ": " << index.mesh().triangle_count() << " triangles, " << t.boundary_edges
                           << " boundary, " << t.non_manifold_edges << " non-manifold, "
                           << t.inconsistently_wound_edges << " inconsistently wound edges");
    CHECK(t.inconsistently_wound_edges == 0);
    check_against_brute_force(index, 3000, 17);
  }
}

TEST_CASE("surface index: the generated cochlea's normals point into the lumen", "[geometry][surface_index]") {
  const cisim::CochleaModel model = cisim::generate_cochlea(cisim::CochleaSpec{});
  const SurfaceIndex wall(model.wall);
  // Ring centres are on the centreline, inside the lumen: positive signed distance, and the
  // contact normal points from the wall toward the centre. Outside the wall: negative.
  int wrong_inside = 0, wrong_outside = 0, n = 0;
  for (std::size_t r = 0; r + 1 < model.rings.size(); ++r) {  // the last centre is the apex cap's vertex
    const auto& ring = model.rings[r];
    // The window's centre lies in the plane of the bone round it, as near the bone (facing out)
    // as the tube (facing in) at the rim: its inside point is 0.05 mm into the duct.
    const Vec in_q = r == 0 ? Vec(ring.centre_mm + 0.05 * ring.tangent) : Vec(ring.centre_mm);
    const SurfaceHit in = wall.closest_point(in_q, kInf);
    const bool bad_in = !(in.signed_distance_mm > 0.0) || !(in.contact_normal.dot(in_q - in.point_mm) > 0.0);
    wrong_inside += bad_in;
    // (The window's ring lies in the plane of the bone round it: its outside point is on that bone.)
    const Vec out_q = ring.centre_mm + ring.lateral * (0.5 * ring.lumen_width_mm + 0.2);
    const SurfaceHit out = wall.closest_point(out_q, kInf);
    if (r > 0) wrong_outside += !(out.signed_distance_mm < 0.0);
    ++n;
  }
  INFO(n << " rings");
  CHECK(n > 100);
  CHECK(wrong_inside == 0);
  CHECK(wrong_outside == 0);
}

TEST_CASE("surface index: concurrent queries equal serial ones", "[geometry][surface_index]") {
  const SurfaceIndex index(wavy_tube(64, 60));
  const auto queries = query_points(index.mesh(), 20000, 5);
  std::vector<SurfaceHit> serial(queries.size()), parallel(queries.size());
  index.closest_points(queries, std::vector<double>{0.5}, serial);
  // Grain size 1: many small tasks, stolen across threads.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) parallel[i] = index.closest_point(queries[i], 0.5);
  });
  int differ = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) differ += !same_hit(serial[i], parallel[i]);
  CHECK(differ == 0);
  // Also: queries on many tasks while a second index is built on the same pool.
  std::vector<SurfaceHit> again(queries.size());
  tbb::parallel_for(std::size_t(0), queries.size(), [&](std::size_t i) {
    if (i == queries.size() / 2) { const SurfaceIndex other(wavy_tube(16, 8)); (void)other; }
    again[i] = index.closest_point(queries[i], 0.5);
  });
  differ = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) differ += !same_hit(serial[i], again[i]);
  CHECK(differ == 0);
}

TEST_CASE("surface index: the search radius", "[geometry][surface_index]") {
  TriangleMesh m;
  m.vertices_mm = {Vec(0, 0, 0), Vec(1, 0, 0), Vec(0, 1, 0), Vec(5, 5, 5), Vec(6, 5, 5), Vec(5, 6, 5)};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const SurfaceIndex index(m);
  const Vec q(0.25, 0.25, 0.5);
  for (bool brute : {false, true}) {
    const auto query = [&](const Vec& p, double r) { return brute ? index.closest_point_brute_force(p, r) : index.closest_point(p, r); };
    INFO("brute force " << brute);
    const SurfaceHit at = query(q, 0.5);  // exactly at the radius: found
    CHECK(at.found);
    CHECK(at.distance_mm == 0.5);
    CHECK(at.feature == SurfaceFeature::face);
    CHECK(at.feature_index == 0);
    CHECK(at.signed_distance_mm == 0.5);
    CHECK(at.normal.isApprox(Vec::UnitZ()));
    CHECK(!query(q, std::nextafter(0.5, 0.0)).found);  // just inside: nothing
    CHECK(!query(Vec(2.5, 2.5, 2.5), 1.0).found);      // nothing near
    const SurfaceHit on = query(Vec(0.5, 0.0, 0.0), 0.0);  // on the wall, radius 0
    CHECK(on.found);
    CHECK(on.distance_mm == 0.0);
    CHECK(on.feature == SurfaceFeature::edge);
    CHECK(on.contact_normal.isApprox(on.normal));
    const SurfaceHit vtx = query(Vec(-1.0, -1.0, 0.0), kInf);
    CHECK(vtx.feature == SurfaceFeature::vertex);
    CHECK(vtx.feature_index == 0);
    CHECK(vtx.distance_mm == std::sqrt(2.0));
    const SurfaceHit far = query(Vec(4.0, 4.0, 100.0), kInf);
    CHECK(far.found);
    CHECK(far.feature == SurfaceFeature::vertex);
    CHECK(far.feature_index == 3);
    CHECK(far.triangle == 1);
    CHECK(!query(q, -1.0).found);
  }
}

TEST_CASE("surface index: zero-area triangles and an empty mesh", "[geometry][surface_index]") {
  TriangleMesh m = wavy_tube(16, 8, false, false);
  const int n = m.vertex_count();
  m.vertices_mm.push_back(0.5 * (m.vertices_mm[0] + m.vertices_mm[1]));
  m.triangles.push_back({0, 1, n});  // collinear
  m.triangles.push_back({2, 2, 3});  // repeated index
  m.triangles.push_back({5, 5, 5});  // a point
  const SurfaceIndex index(m);
  CHECK(index.topology().degenerate_triangles == 3);
  check_against_brute_force(index, 1000, 21);
  for (int t = m.triangle_count() - 3; t < m.triangle_count(); ++t) {
    const SurfaceHit h = index.closest_point(m.vertices_mm[m.triangles[t][0]] + Vec(0.0, 0.0, 0.01), 1.0);
    CHECK(h.found);
    CHECK(h.normal.allFinite());
    CHECK(std::abs(h.normal.norm() - 1.0) <= 1e-12);
  }
  const SurfaceIndex empty(TriangleMesh{});
  CHECK(!empty.closest_point(Vec::Zero(), kInf).found);
  CHECK(!empty.closest_point_brute_force(Vec::Zero(), kInf).found);
  CHECK(empty.topology().edges == 0);
}

TEST_CASE("surface index: ties go to the lowest feature", "[geometry][surface_index]") {
  // Two parallel triangles 2 mm apart, the query exactly between: both faces at distance 1.
  TriangleMesh m;
  m.vertices_mm = {Vec(0, 0, 1), Vec(1, 0, 1), Vec(0, 1, 1), Vec(0, 0, -1), Vec(1, 0, -1), Vec(0, 1, -1)};
  m.triangles = {{3, 4, 5}, {0, 2, 1}};
  const SurfaceIndex index(m);
  const Vec q(0.25, 0.25, 0.0);
  for (const SurfaceHit& h : {index.closest_point(q, kInf), index.closest_point_brute_force(q, kInf)}) {
    CHECK(h.feature == SurfaceFeature::face);
    CHECK(h.feature_index == 0);
    CHECK(h.distance_mm == 1.0);
  }
  // A vertex shared by many triangles is reported once, with its lowest triangle.
  const SurfaceIndex tube(wavy_tube(16, 8, false, false));
  const int v = 16 * 4 + 3;
  const Vec p = tube.mesh().vertices_mm[v];
  const Vec outward = -tube.feature_normal(SurfaceFeature::vertex, v);
  const SurfaceHit h = tube.closest_point(p + 0.01 * outward, 1.0);
  CHECK(h.feature == SurfaceFeature::vertex);
  CHECK(h.feature_index == v);
  int lowest = -1;
  for (int t = tube.mesh().triangle_count() - 1; t >= 0; --t)
    for (int k : tube.mesh().triangles[t]) if (k == v) lowest = t;
  CHECK(h.triangle == lowest);
}

/// Two 4 x 4 mm squares in the planes z = 0 (wound to face +z) and z = top_mm (wound to face
/// -z, or +z with `same_winding`): a doubled sheet, as segmented meshes have.
TriangleMesh doubled_sheet(double top_mm, bool same_winding = false) {
  TriangleMesh m;
  m.vertices_mm = {Vec(-2, -2, 0), Vec(2, -2, 0), Vec(2, 2, 0), Vec(-2, 2, 0),
                   Vec(-2, -2, top_mm), Vec(2, -2, top_mm), Vec(2, 2, top_mm), Vec(-2, 2, top_mm)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  if (same_winding) {
    m.triangles.push_back({4, 5, 6});
    m.triangles.push_back({4, 6, 7});
  } else {
    m.triangles.push_back({4, 6, 5});
    m.triangles.push_back({4, 7, 6});
  }
  return m;
}

TEST_CASE("surface index: a doubled sheet of opposite winding is one two-sided wall", "[geometry][surface_index]") {
  // 1 um apart (BeamAdapter's cochlea has a quarter of its triangles doubled so, the median 1.3
  // um apart): a query 0.5 mm above is behind the closer sheet and in front of the other, so it
  // is in front, 0.5 mm from the lower sheet, whatever side it is on.
  const SurfaceIndex doubled(doubled_sheet(0.001));
  for (const SurfaceHit& h : {doubled.closest_point(Vec(0.3, 0.2, 0.5), 1.0), doubled.closest_point_brute_force(Vec(0.3, 0.2, 0.5), 1.0)}) {
    CHECK(h.signed_distance_mm == Approx(0.5).epsilon(1e-12));
    CHECK(h.contact_normal.z() == Approx(1.0));
  }
  for (const SurfaceHit& h : {doubled.closest_point(Vec(0.3, 0.2, -0.5), 1.0), doubled.closest_point_brute_force(Vec(0.3, 0.2, -0.5), 1.0)}) {
    // Below: behind the lower sheet (it faces +z), in front of the upper one 0.501 mm away.
    CHECK(h.signed_distance_mm == Approx(0.501).epsilon(1e-12));
    CHECK(h.contact_normal.z() == Approx(-1.0));
  }
  // 0.1 mm apart is two walls (a thin bony plate, say): above the plate is behind its top sheet.
  const SurfaceIndex plate(doubled_sheet(0.1));
  const SurfaceHit behind = plate.closest_point(Vec(0.3, 0.2, 0.5), 1.0);
  CHECK(behind.signed_distance_mm == Approx(-0.4).epsilon(1e-12));
  CHECK(plate.closest_point_brute_force(Vec(0.3, 0.2, 0.5), 1.0).signed_distance_mm == behind.signed_distance_mm);
  // Sheets of the same winding are not a second side: the query stays in front of the closest.
  const SurfaceIndex same(doubled_sheet(0.001, true));
  CHECK(same.closest_point(Vec(0.3, 0.2, 0.5), 1.0).signed_distance_mm == Approx(0.499).epsilon(1e-12));
  CHECK(same.closest_point(Vec(0.3, 0.2, -0.5), 1.0).signed_distance_mm == Approx(-0.5).epsilon(1e-12));
}

TEST_CASE("surface index: the normal points into the lumen of the tube", "[geometry][surface_index]") {
  const SurfaceIndex index(wavy_tube(48, 40));
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int wrong_inside = 0, wrong_outside = 0;
  for (int i = 0; i < 2000; ++i) {
    // Away from the fin (z in [2, 4] at theta = 0): points near the axis, and points outside.
    const double z = 5.0 + 4.0 * u01(rng), theta = 2.0 * std::numbers::pi * u01(rng);
    const Vec inside(0.5 * u01(rng) * std::cos(theta), 0.5 * u01(rng) * std::sin(theta), z);
    const Vec outside(2.3 * std::cos(theta), 2.3 * std::sin(theta), z);
    const SurfaceHit hi = index.closest_point(inside, kInf), ho = index.closest_point(outside, kInf);
    wrong_inside += !(hi.signed_distance_mm > 0.0);
    wrong_outside += !(ho.signed_distance_mm < 0.0);
    // The contact normal points toward the lumen in both cases: from the wall toward the axis.
    wrong_inside += !(hi.contact_normal.dot(-Vec(hi.point_mm.x(), hi.point_mm.y(), 0.0)) > 0.0);
    wrong_outside += !(ho.contact_normal.dot(-Vec(ho.point_mm.x(), ho.point_mm.y(), 0.0)) > 0.0);
  }
  CHECK(wrong_inside == 0);
  CHECK(wrong_outside == 0);
}

namespace {

/// Counts of one class of which-side probes: a point at a small offset h along the pseudo-normal
/// n of a feature (the face's centroid, the edge's midpoint, the vertex).
///
/// What must hold: if every face of the feature's star (its incident triangles) has n_f . n > 0,
/// the probe is in front of all their planes, so whichever of the star's faces, or the feature
/// itself, is closest, dot(q - p, its pseudo-normal) > 0. Where a star face folds back
/// (n_f . n <= 0) the probe can legitimately pass behind it; and where another sheet of the mesh
/// is closer than h the hit is elsewhere. Both are counted, not asserted.
struct SideCount {
  int probes = 0;
  int elsewhere = 0;   ///< the closest feature is neither the probed one nor a face of its star
  int folded = 0;      ///< local, but a star face has n_f . n <= 0
  int fold_wrong = 0;  ///< ... of which the sign is not positive
  int wrong = 0;       ///< local, no fold, and the sign is wrong (faces: not exactly +-h)
};

/// Which-side probes near every face, edge and vertex of a mesh.
struct SideReport {
  SideCount faces, edges[3], rims, vertices[2];  // edges: [regular, boundary, non-manifold]; vertices: [regular, on a non-manifold edge]
  int bad_normals = 0;
};

/// The hit's feature is (kind, index) itself or a face of `star`.
bool is_local(const SurfaceHit& hit, SurfaceFeature kind, int index, const std::vector<int>& star) {
  if (hit.feature == kind && hit.feature_index == index) return true;
  return hit.feature == SurfaceFeature::face && std::find(star.begin(), star.end(), hit.feature_index) != star.end();
}

SideReport check_sides(const SurfaceIndex& index, double h_mm) {
  const TriangleMesh& m = index.mesh();
  SideReport rep;
  std::vector<std::vector<int>> edge_triangles(index.edge_count()), vertex_triangles(m.vertex_count());
  for (int t = 0; t < m.triangle_count(); ++t) {
    for (int e : index.triangle_edges(t)) edge_triangles[e].push_back(t);
    for (int v : m.triangles[t]) vertex_triangles[v].push_back(t);
  }
  // A vertex is regular when none of its edges has more than two triangles.
  std::vector<char> regular(m.vertex_count(), 1);
  for (int e = 0; e < index.edge_count(); ++e)
    if (index.edge_triangle_count(e) > 2) regular[index.edge(e)[0]] = regular[index.edge(e)[1]] = 0;
  const auto unit = [](const Vec& n) { return n.allFinite() && std::abs(n.norm() - 1.0) <= 1e-12; };
  // Classifies the probe of feature (kind, index) with normal n, whose hits are right when `ok`.
  const auto probe = [&](SideCount& count, std::initializer_list<SurfaceHit> hits, SurfaceFeature kind, int index_,
                         const std::vector<int>& star, const Vec& n, bool ok) {
    ++count.probes;
    bool local = true;
    for (const SurfaceHit& hit : hits) {
      rep.bad_normals += !hit.found || !unit(hit.normal) || !unit(hit.contact_normal);
      local = local && is_local(hit, kind, index_, star);
    }
    bool folded = false;
    for (int t : star) folded = folded || !(index.feature_normal(SurfaceFeature::face, t).dot(n) > 0.0);
    if (!local) {
      ++count.elsewhere;
    } else if (folded) {
      ++count.folded;
      count.fold_wrong += !ok;
    } else {
      count.wrong += !ok;
    }
  };
  // Faces: at the centroid, offset along the face normal: signed distance +h (and -h behind).
  for (int t = 0; t < m.triangle_count(); ++t) {
    const auto& tri = m.triangles[t];
    const Vec c = (m.vertices_mm[tri[0]] + m.vertices_mm[tri[1]] + m.vertices_mm[tri[2]]) / 3.0;
    const Vec n = index.feature_normal(SurfaceFeature::face, t);
    const SurfaceHit front = index.closest_point(c + h_mm * n, 2.0 * h_mm);
    const SurfaceHit back = index.closest_point(c - h_mm * n, 2.0 * h_mm);
    probe(rep.faces, {front, back}, SurfaceFeature::face, t, {t}, n,
          std::abs(front.signed_distance_mm - h_mm) <= 1e-12 && std::abs(back.signed_distance_mm + h_mm) <= 1e-12);
  }
  // Edges: at the midpoint, along the edge pseudo-normal; holes: across the rim, in the plane.
  for (int e = 0; e < index.edge_count(); ++e) {
    const auto [a, b] = index.edge(e);
    const Vec mid = 0.5 * (m.vertices_mm[a] + m.vertices_mm[b]);
    const Vec n = index.feature_normal(SurfaceFeature::edge, e);
    const int count = index.edge_triangle_count(e);
    const SurfaceHit hit = index.closest_point(mid + h_mm * n, 2.0 * h_mm);
    probe(rep.edges[count == 1 ? 1 : (count == 2 ? 0 : 2)], {hit}, SurfaceFeature::edge, e, edge_triangles[e], n,
          hit.signed_distance_mm > 0.0 && hit.distance_mm <= h_mm * (1.0 + 1e-9));
    if (count == 1) {
      // Beyond the hole's rim, in the face's plane, slightly in front / behind: the closest
      // point is on the rim edge, whose pseudo-normal is its face's normal.
      const Vec along = (m.vertices_mm[b] - m.vertices_mm[a]).normalized();
      Vec across = n.cross(along);
      const auto& tri = m.triangles[edge_triangles[e][0]];
      const Vec centroid = (m.vertices_mm[tri[0]] + m.vertices_mm[tri[1]] + m.vertices_mm[tri[2]]) / 3.0;
      if (across.dot(mid - centroid) < 0.0) across = -across;
      const SurfaceHit f = index.closest_point(mid + h_mm * across + 0.1 * h_mm * n, 2.0 * h_mm);
      const SurfaceHit k = index.closest_point(mid + h_mm * across - 0.1 * h_mm * n, 2.0 * h_mm);
      probe(rep.rims, {f, k}, SurfaceFeature::edge, e, {}, n, f.signed_distance_mm > 0.0 && k.signed_distance_mm < 0.0);
    }
  }
  // Vertices: along the vertex pseudo-normal.
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (vertex_triangles[v].empty()) continue;
    const Vec n = index.feature_normal(SurfaceFeature::vertex, v);
    const SurfaceHit hit = index.closest_point(m.vertices_mm[v] + h_mm * n, 2.0 * h_mm);
    // Edges through v are local too: their pseudo-normals come from faces of v's star.
    SurfaceHit as_local = hit;
    if (hit.feature == SurfaceFeature::edge) {
      const auto ends = index.edge(hit.feature_index);
      if (ends[0] == v || ends[1] == v) as_local.feature = SurfaceFeature::vertex, as_local.feature_index = v;
    }
    probe(rep.vertices[regular[v] ? 0 : 1], {as_local}, SurfaceFeature::vertex, v, vertex_triangles[v], n,
          hit.signed_distance_mm > 0.0 && hit.distance_mm <= h_mm * (1.0 + 1e-9));
  }
  return rep;
}

/// Runs check_sides and asserts what must hold (see SideCount); with `expect_clear` (a
/// procedural mesh with no folds and no touching sheets) nothing may be elsewhere.
void check_sides_and_report(const SurfaceIndex& index, double h_mm, bool expect_clear) {
  const SideReport r = check_sides(index, h_mm);
  const auto text = [](const SideCount& c) {
    std::ostringstream s;
    s << c.probes << " (elsewhere " << c.elsewhere << ", folded " << c.folded << " of which not positive "
      << c.fold_wrong << ", wrong " << c.wrong << ")";
    return s.str();
  };
  WARN(index.mesh().name << " which-side, offset " << h_mm << " mm: faces " << text(r.faces) << "; edges regular "
       << text(r.edges[0]) << ", boundary " << text(r.edges[1]) << ", across the rim " << text(r.rims)
       << ", non-manifold " << text(r.edges[2]) << "; vertices regular " << text(r.vertices[0])
       << ", on non-manifold edges " << text(r.vertices[1]) << "; bad normals " << r.bad_normals);
  CHECK(r.bad_normals == 0);
  for (const SideCount* c : {&r.faces, &r.edges[0], &r.edges[1], &r.edges[2], &r.rims, &r.vertices[0], &r.vertices[1]}) {
    CHECK(c->wrong == 0);
    if (expect_clear) CHECK(c->elsewhere == 0);
  }
  CHECK(r.faces.elsewhere <= r.faces.probes / 10);  // a few sheets touch, not most
}

/// Signed volume enclosed by the triangles with the origin (sum of signed tetrahedra): for a
/// nearly closed surface, negative when the normals point inward.
double signed_volume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) v += m.vertices_mm[t[0]].dot(m.vertices_mm[t[1]].cross(m.vertices_mm[t[2]])) / 6.0;
  return v;
}

}  // namespace

TEST_CASE("surface index: which side, near faces, edges, vertices, holes and the fin", "[geometry][surface_index]") {
  const SurfaceIndex index(wavy_tube(48, 40));
  check_sides_and_report(index, 1e-3, true);
}

TEST_CASE("surface index: which side on the real meshes", "[geometry][surface_index]") {
  for (const char* file : {"cochlea_wall.obj", "basilar_membrane.obj"}) {
    auto mesh = real_mesh(file);
    if (!mesh) continue;
    // For the nearly closed wall: negative means the normals point inward, into the lumen.
    if (std::string(file) == "cochlea_wall.obj") {
      WARN(file << ": signed volume " << signed_volume(*mesh) << " mm^3");
      CHECK(signed_volume(*mesh) < 0.0);
    }
    const SurfaceIndex index(std::move(*mesh));
    check_sides_and_report(index, 1e-3, false);
  }
}
