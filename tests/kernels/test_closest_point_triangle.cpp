// Closest point on a triangle: the scalar reference against an independent construction, and the
// SIMD kernel against the scalar reference (points to 1e-12 relative, regions exactly) on random,
// sliver and degenerate configurations. Seeded, reproducible.
#include "kernels/closest_point_triangle.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace {

using cisim::kernels::ClosestPointResult;
using cisim::kernels::TriangleRegion;
using Vec = Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// One (point, triangle) pair.
struct Pair {
  Vec p, a, b, c;
};

/// Scalar reference through the raw-pointer API.
ClosestPointResult scalar(const Pair& x) {
  return cisim::kernels::closest_point_triangle(x.p.data(), x.a.data(), x.b.data(), x.c.data());
}

/// Extended precision for the reference: quadruple where the compiler has it (slivers' planes
/// are ill-conditioned enough to defeat long double), else long double.
#ifdef __SIZEOF_FLOAT128__
using Wide = __float128;
#else
using Wide = long double;
#endif

/// Three wide numbers; only + - * / and comparisons (no library calls).
struct W3 {
  Wide x, y, z;
};
W3 wide(const Vec& v) { return {v.x(), v.y(), v.z()}; }
W3 operator-(const W3& a, const W3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
W3 operator+(const W3& a, const W3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
W3 operator*(Wide s, const W3& a) { return {s * a.x, s * a.y, s * a.z}; }
Wide dot(const W3& a, const W3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
W3 cross(const W3& a, const W3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

/// Independent reference, in extended precision: the projection onto the plane (through the
/// normal ab x ac) when its sub-triangle areas say it is inside, else the closest of the three
/// segments. Returns the squared distance.
double reference_squared_distance(const Pair& x) {
  const W3 p = wide(x.p), a = wide(x.a), b = wide(x.b), c = wide(x.c);
  const auto seg = [&](const W3& s, const W3& e) {
    const W3 d = e - s;
    const Wide len2 = dot(d, d);
    Wide t = len2 > 0 ? dot(p - s, d) / len2 : Wide(0);
    t = t < 0 ? Wide(0) : (t > 1 ? Wide(1) : t);
    const W3 r = p - (s + t * d);
    return dot(r, r);
  };
  Wide best = std::min({seg(a, b), seg(b, c), seg(c, a)});
  const W3 n = cross(b - a, c - a);
  const Wide n2 = dot(n, n);
  if (n2 > 0) {
    const Wide h = dot(p - a, n);
    const W3 q = p - (h / n2) * n;
    const bool inside = dot(cross(b - q, c - q), n) >= 0 && dot(cross(c - q, a - q), n) >= 0 &&
                        dot(cross(a - q, b - q), n) >= 0;
    if (inside) best = std::min(best, h * h / n2);
  }
  return static_cast<double>(best);
}

/// Random configurations covering every Voronoi region, slivers, exact on-edge/on-vertex points
/// and zero-area triangles.
std::vector<Pair> make_pairs(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto rvec = [&] { return Vec(u(rng), u(rng), u(rng)); };
  std::vector<Pair> out;
  out.reserve(n);
  for (int i = 0; i < n; ++i) {
    Pair x;
    x.a = rvec() * 3.0;
    x.b = rvec() * 3.0;
    x.c = rvec() * 3.0;
    const int kind = i % 10;
    if (kind == 1) {
      // Sliver: c very close to the line ab.
      const double t = u01(rng);
      x.c = x.a + t * (x.b - x.a) + rvec() * std::pow(10.0, -3.0 - 10.0 * u01(rng));
    } else if (kind == 2) {
      // Needle: two vertices almost equal.
      x.c = x.b + rvec() * std::pow(10.0, -4.0 - 8.0 * u01(rng));
    } else if (kind == 4) {
      // Needle the other way: the first two vertices almost equal, the tip at c.
      x.b = x.a + rvec() * std::pow(10.0, -4.0 - 8.0 * u01(rng));
    } else if (kind == 5) {
      // Sliver with its obtuse angle, near 180 degrees, at a: a almost on segment bc.
      const double t = u01(rng);
      x.a = x.b + t * (x.c - x.b) + rvec() * std::pow(10.0, -3.0 - 10.0 * u01(rng));
    } else if (kind == 3) {
      // Zero area, exactly: collinear (dyadic parameters keep it exact) or all equal.
      x.c = (i % 20 == 3) ? x.a : Vec(x.a + 0.5 * (x.b - x.a));
      if (i % 30 == 3) x.b = x.a;
    }
    const Vec n_raw = (x.b - x.a).cross(x.c - x.a);
    const Vec normal = n_raw.norm() > 0.0 ? Vec(n_raw.normalized()) : Vec::UnitZ();
    const int where = (i / 10) % 6;
    if (where == 0) {
      x.p = rvec() * 6.0;  // anywhere
    } else if (where == 1) {
      // Above the interior.
      double s = u01(rng), t = u01(rng);
      if (s + t > 1.0) s = 1.0 - s, t = 1.0 - t;
      x.p = x.a + s * (x.b - x.a) + t * (x.c - x.a) + u(rng) * 2.0 * normal;
    } else if (where == 2) {
      // Exactly on a vertex.
      x.p = (i % 3 == 0) ? x.a : (i % 3 == 1 ? x.b : x.c);
    } else if (where == 3) {
      // On an edge (up to rounding), possibly offset along the normal.
      const double t = u01(rng);
      const Vec& s = (i % 3 == 0) ? x.a : (i % 3 == 1 ? x.b : x.c);
      const Vec& e = (i % 3 == 0) ? x.b : (i % 3 == 1 ? x.c : x.a);
      x.p = s + t * (e - s) + ((i % 4 == 0) ? 0.0 : u(rng)) * normal;
    } else if (where == 4) {
      // Beyond a vertex or an edge, in the plane or off it.
      const Vec centroid = (x.a + x.b + x.c) / 3.0;
      const Vec& s = (i % 3 == 0) ? x.a : (i % 3 == 1 ? x.b : x.c);
      x.p = s + (s - centroid) * (0.5 + u01(rng)) + u(rng) * normal * ((i % 2) ? 1.0 : 0.0);
    } else {
      // Far away relative to the triangle.
      x.p = rvec() * 1e3;
    }
    out.push_back(x);
  }
  return out;
}

/// Structure-of-arrays copies of the pairs, and the batched kernels' outputs.
struct Soa {
  std::vector<double> px, py, pz, v[3][3];
  explicit Soa(const std::vector<Pair>& pairs) {
    for (const auto& x : pairs) {
      px.push_back(x.p.x());
      py.push_back(x.p.y());
      pz.push_back(x.p.z());
      const Vec* vs[3] = {&x.a, &x.b, &x.c};
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) v[k][j].push_back((*vs[k])[j]);
    }
  }
  cisim::kernels::TrianglesView triangles() const {
    cisim::kernels::TrianglesView t;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) t.v[k][j] = v[k][j].data();
    return t;
  }
};

struct Out {
  std::vector<double> x, y, z, d2;
  std::vector<std::uint8_t> region;
  explicit Out(std::size_t n) : x(n), y(n), z(n), d2(n), region(n) {}
  cisim::kernels::ClosestPointsOutput view() { return {x.data(), y.data(), z.data(), d2.data(), region.data()}; }
};

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("closest point on a triangle: regions of a right triangle", "[kernels][closest_point]") {
  const Vec a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  const auto at = [&](const Vec& p) { return scalar({p, a, b, c}); };
  CHECK(at({0.5, 0.5, 1.0}).region == TriangleRegion::face);
  CHECK(at({0.5, 0.5, 1.0}).squared_distance == 1.0);
  CHECK(at({1.0, -1.0, 0.0}).region == TriangleRegion::edge0);
  CHECK(at({1.5, 1.5, 0.0}).region == TriangleRegion::edge1);
  CHECK(at({-1.0, 1.0, 0.0}).region == TriangleRegion::edge2);
  CHECK(at({-1.0, -1.0, 3.0}).region == TriangleRegion::vertex0);
  CHECK(at({3.0, -0.5, 0.0}).region == TriangleRegion::vertex1);
  CHECK(at({-0.1, 3.0, 0.0}).region == TriangleRegion::vertex2);
  // Exactly on a vertex and on an edge: zero distance.
  CHECK(at(b).squared_distance == 0.0);
  CHECK(at(b).region == TriangleRegion::vertex1);
  CHECK(at({1.0, 0.0, 0.0}).squared_distance == 0.0);
  CHECK(cisim::kernels::is_edge(at({1.0, 0.0, 0.0}).region));
  const auto r = at({1.0, -1.0, 0.5});
  CHECK(r.point[0] == 1.0);
  CHECK(r.point[1] == 0.0);
  CHECK(r.point[2] == 0.0);
}

TEST_CASE("closest point on a triangle: zero-area triangles fall back to the edges", "[kernels][closest_point]") {
  const Vec a(0, 0, 0), b(2, 0, 0), m(1, 0, 0);
  const auto r = scalar({Vec(0.5, 1.0, 0.0), a, b, m});  // collinear
  CHECK(std::isfinite(r.point[0]));
  CHECK(r.squared_distance == 1.0);
  CHECK(cisim::kernels::is_edge(r.region));
  const auto s = scalar({Vec(1.0, 1.0, 1.0), a, a, a});  // a point
  CHECK(s.squared_distance == 3.0);
}

TEST_CASE("closest point on a triangle: scalar against an independent construction", "[kernels][closest_point]") {
  const auto pairs = make_pairs(20000, 11);
  double worst = 0.0;
  int bad = 0, worst_at = -1, ill_conditioned = 0;
  double worst_well_shaped = 0.0;
  for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
    const Pair& x = pairs[i];
    const auto r = scalar(x);
    const double ref = reference_squared_distance(x);
    // Tolerance: 1e-12 of the configuration's size on well-shaped triangles. A needle or a sliver
    // is ill-conditioned in itself (one ulp of input tilts its plane by eps * longest edge /
    // smallest altitude), and any of its points is within its inradius (<= half the smallest
    // altitude) of an edge.
    const double scale = std::max({x.p.norm(), x.a.norm(), x.b.norm(), x.c.norm(), 1.0});
    const double longest = std::max({(x.b - x.a).norm(), (x.c - x.b).norm(), (x.a - x.c).norm()});
    const double twice_area = (x.b - x.a).cross(x.c - x.a).norm();
    const double min_altitude = longest > 0.0 ? twice_area / longest : 0.0;
    const double conditioning = min_altitude > 0.0 ? longest / min_altitude : kInf;
    const double tol = 1e-12 * scale + std::min(16.0 * kEps * conditioning * scale, 0.5 * min_altitude);
    const double err = std::abs(std::sqrt(r.squared_distance) - std::sqrt(ref));
    if (!(err <= worst)) worst = err, worst_at = i;
    if (!(err <= tol)) ++bad;
    if (conditioning > 1e3) ++ill_conditioned;
    else worst_well_shaped = std::max(worst_well_shaped, err / scale);
    // The point lies on the triangle's plane within rounding, and its distance is the one reported.
    const Vec pt(r.point[0], r.point[1], r.point[2]);
    if (!(std::abs((x.p - pt).squaredNorm() - r.squared_distance) <= 1e-12 * scale * scale)) ++bad;
  }
  INFO("worst distance error " << worst << " at pair " << worst_at << " (shape " << worst_at % 10
                               << ", placement " << (worst_at / 10) % 6 << ")");
  CHECK(bad == 0);
  // Well-shaped (longest edge / smallest altitude <= 1000): 1e-12 of the size, no excuse.
  INFO("worst relative error on well-shaped triangles " << worst_well_shaped << "; " << ill_conditioned
                                                       << " ill-conditioned pairs");
  CHECK(worst_well_shaped <= 1e-12);
}

TEST_CASE("closest point on a triangle: SIMD agrees with scalar exactly", "[kernels][closest_point]") {
  for (int n : {1, 2, 3, 7, 8, 9, 20011}) {  // tails of every length
    const auto pairs = make_pairs(n, 100 + n);
    const Soa soa(pairs);
    Out out(pairs.size());
    cisim::kernels::closest_points_triangles_simd(n, {soa.px.data(), soa.py.data(), soa.pz.data()},
                                                  soa.triangles(), out.view());
    int region_mismatch = 0, point_mismatch = 0, not_bitwise = 0;
    int regions_seen[7] = {};
    for (int i = 0; i < n; ++i) {
      const auto r = scalar(pairs[i]);
      ++regions_seen[static_cast<int>(r.region)];
      region_mismatch += out.region[i] != static_cast<std::uint8_t>(r.region);
      const double pt[3] = {out.x[i], out.y[i], out.z[i]};
      for (int j = 0; j < 3; ++j) {
        const double tol = 1e-12 * std::max(std::abs(r.point[j]), 1.0);
        point_mismatch += !(std::abs(pt[j] - r.point[j]) <= tol);
        not_bitwise += !bit_equal(pt[j], r.point[j]);
      }
      not_bitwise += !bit_equal(out.d2[i], r.squared_distance);
    }
    INFO("n = " << n);
    CHECK(region_mismatch == 0);
    CHECK(point_mismatch == 0);
    CHECK(not_bitwise == 0);  // same operations in the same order: identical roundings
    if (n > 1000)
      for (int k = 0; k < 7; ++k) {
        INFO("region " << k);
        CHECK(regions_seen[k] > 100);  // every Voronoi region is exercised
      }
  }
}

TEST_CASE("closest point on a triangle: one point against many triangles", "[kernels][closest_point]") {
  const auto pairs = make_pairs(4099, 7);
  const Soa soa(pairs);
  Out out(pairs.size());
  const Vec p(0.3, -0.7, 0.2);
  cisim::kernels::closest_points_to_point_simd(static_cast<int>(pairs.size()), p.data(), soa.triangles(), out.view());
  int mismatch = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    Pair x = pairs[i];
    x.p = p;
    const auto r = scalar(x);
    mismatch += out.region[i] != static_cast<std::uint8_t>(r.region) || !bit_equal(out.d2[i], r.squared_distance) ||
                !bit_equal(out.x[i], r.point[0]) || !bit_equal(out.y[i], r.point[1]) || !bit_equal(out.z[i], r.point[2]);
  }
  CHECK(mismatch == 0);
  // Distance and region only.
  std::vector<double> d2(pairs.size());
  std::vector<std::uint8_t> region(pairs.size());
  cisim::kernels::closest_points_to_point_simd(static_cast<int>(pairs.size()), p.data(), soa.triangles(),
                                               {nullptr, nullptr, nullptr, d2.data(), region.data()});
  CHECK(d2 == out.d2);
  CHECK(region == out.region);
}
