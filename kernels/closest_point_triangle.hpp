#pragma once
/// @file closest_point_triangle.hpp
/// @brief Exact closest point from a point to a triangle in double precision, by Voronoi regions
/// (Ericson, Real-Time Collision Detection, section 5.1.5): a scalar reference, inline so that
/// an Embree callback can call it, and a batched SIMD version over structure-of-arrays input.
///
/// Both versions decide the region with the same comparisons on the same intermediate values,
/// evaluated in the same order (the build keeps -ffp-contract=off), so they agree bit for bit:
/// the SIMD version computes every region's candidate in every lane and selects, the scalar one
/// returns at the first region that holds, in the same priority order.
///
/// Numbering: edge 0 = (v0, v1), edge 1 = (v1, v2), edge 2 = (v2, v0); vertex k = v_k.
/// Needles, slivers and zero-area triangles are handled. The vertex tests are plain dot
/// products and always run. The edge and face tests use differences of products that cancel
/// when the triangle is thin, or small next to the point's distance; in such an ill-conditioned
/// case (detail::well_conditioned), or when no region claims the point, they are skipped and the
/// answer is the closest of the three edges (a zero-length segment is its first end point), or
/// the projection onto the plane if that lies on the triangle, is closer and can be trusted
/// (detail::plane_projection); the lowest region wins ties. The error is then what the
/// triangle's own conditioning allows: one ulp of input tilts a sliver's plane by about
/// eps * longest edge / smallest altitude, and the edges alone are within the inradius of the
/// truth. Each edge case also asks for a positive squared edge length.

#include <cstdint>
#include <limits>

namespace cisim::kernels {

/// Which part of the triangle the closest point lies on; the numbering is stable (stored as bytes).
enum class TriangleRegion : std::uint8_t {
  face = 0,  ///< the interior
  edge0 = 1,
  edge1 = 2,
  edge2 = 3,
  vertex0 = 4,
  vertex1 = 5,
  vertex2 = 6,
};

/// True for edge0..edge2.
constexpr bool is_edge(TriangleRegion r) { return r >= TriangleRegion::edge0 && r <= TriangleRegion::edge2; }
/// True for vertex0..vertex2.
constexpr bool is_vertex(TriangleRegion r) { return r >= TriangleRegion::vertex0; }
/// The local edge (0..2) of an edge region.
constexpr int edge_of(TriangleRegion r) { return static_cast<int>(r) - 1; }
/// The local vertex (0..2) of a vertex region.
constexpr int vertex_of(TriangleRegion r) { return static_cast<int>(r) - 4; }

/// Conditioning threshold of the edge and face tests (see detail::well_conditioned): a squared
/// sine of 1e-4 is an angle of about 0.6 degrees (or as close to 180).
inline constexpr double kWellShaped = 1e-4;

/// Result of one query: the closest point, its squared distance to the query, and its region.
struct ClosestPointResult {
  double point[3];
  double squared_distance;
  TriangleRegion region;
};

namespace detail {

// Shared arithmetic. Each expression is written once and used by the scalar and the SIMD code,
// so that both compute the same roundings. T is double or an xsimd batch of doubles.

/// Dot product of (ax, ay, az) and (bx, by, bz), summed left to right.
template <class T>
inline T dot3(const T& ax, const T& ay, const T& az, const T& bx, const T& by, const T& bz) {
  return ax * bx + ay * by + az * bz;
}

/// Squared distance between (px, py, pz) and (qx, qy, qz).
template <class T>
inline T dist2(const T& px, const T& py, const T& pz, const T& qx, const T& qy, const T& qz) {
  const T dx = px - qx, dy = py - qy, dz = pz - qz;
  return dx * dx + dy * dy + dz * dz;
}

/// Parameter t in [0, 1] of the closest point a + t (b - a) of a segment to p; 0 for a point-like
/// segment. Clamps, so it is also correct outside the segment's slab.
template <class T, class Select, class Less>
inline T segment_parameter(const T& ex, const T& ey, const T& ez, const T& apx, const T& apy, const T& apz,
                           Select select, Less less) {
  const T len2 = dot3(ex, ey, ez, ex, ey, ez);
  const T num = dot3(apx, apy, apz, ex, ey, ez);
  const T zero(0.0), one(1.0);
  // Divide only where the segment has a length; elsewhere 0 (the first end point).
  const T t = num / select(less(zero, len2), len2, one);
  return select(less(zero, len2), select(less(t, zero), zero, select(less(one, t), one, t)), zero);
}

/// The edge and face tests can be trusted for triangle (a, b, c) and point p: with
/// n2 = |ab x ac|^2 (twice the area, squared), the squared sine of the angle at a,
/// n2 / (|ab|^2 |ac|^2), exceeds kWellShaped, and so does n2 / (|ab| |ac| |ap| |bp|). The first
/// catches needles and slivers; the second a point far from a small or thin triangle, where the
/// products in the tests cancel in proportion to |ap| |bp| (a tiny edge among large coordinates).
template <class T>
inline auto well_conditioned(const T& abx, const T& aby, const T& abz, const T& acx, const T& acy, const T& acz,
                             const T& ap2, const T& bp2) {
  const T nx = aby * acz - abz * acy, ny = abz * acx - abx * acz, nz = abx * acy - aby * acx;
  const T n2 = dot3(nx, ny, nz, nx, ny, nz);
  const T ab2 = dot3(abx, aby, abz, abx, aby, abz), ac2 = dot3(acx, acy, acz, acx, acy, acz);
  const T k(kWellShaped);
  return (n2 > k * (ab2 * ac2)) & (n2 * n2 > (k * k) * ((ab2 * ac2) * (ap2 * bp2)));
}

/// Projects p onto the plane of triangle (a, b, c) and says whether the projection q lies on the
/// triangle (edges included) and is to be trusted. The normal is the cross product of the two
/// edges e1, e2 at the vertex o opposite the longest edge (length L), the pair with the smallest
/// product of lengths and so the smallest rounding (at a needle's blunt end, not its tip). Its
/// direction is known to about 4 eps / sin(angle at o), so the distance to about
/// 4 eps |p - o| / sin; the edges alone are within the inradius, at least sin |e1| |e2| / (3 L),
/// of the truth. The plane is trusted where its bound is the smaller one:
/// sin^2 > 16 eps |p - o| L / (|e1| |e2|), tested squared.
template <class T, class Select>
inline auto plane_projection(const T p[3], const T a[3], const T b[3], const T c[3], Select select, T q[3]) {
  const T zero(0.0), one(1.0);
  T ab[3], bc[3], ca[3];
  for (int j = 0; j < 3; ++j) ab[j] = b[j] - a[j], bc[j] = c[j] - b[j], ca[j] = a[j] - c[j];
  const T ab2 = dot3(ab[0], ab[1], ab[2], ab[0], ab[1], ab[2]);
  const T bc2 = dot3(bc[0], bc[1], bc[2], bc[0], bc[1], bc[2]);
  const T ca2 = dot3(ca[0], ca[1], ca[2], ca[0], ca[1], ca[2]);
  const auto at_a = (bc2 >= ab2) & (bc2 >= ca2);
  const auto at_b = ca2 >= ab2;  // when not at a
  // Pivot o with e1 to the next vertex and e2 to the previous: e1 x e2 has the winding's sign.
  T o[3], e1[3], e2[3];
  for (int j = 0; j < 3; ++j) {
    o[j] = select(at_a, a[j], select(at_b, b[j], c[j]));
    e1[j] = select(at_a, ab[j], select(at_b, bc[j], ca[j]));
    e2[j] = select(at_a, zero - ca[j], select(at_b, zero - ab[j], zero - bc[j]));
  }
  const T nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2], nz = e1[0] * e2[1] - e1[1] * e2[0];
  const T n2 = dot3(nx, ny, nz, nx, ny, nz);
  const T e12 = dot3(e1[0], e1[1], e1[2], e1[0], e1[1], e1[2]), e22 = dot3(e2[0], e2[1], e2[2], e2[0], e2[1], e2[2]);
  const T pox = p[0] - o[0], poy = p[1] - o[1], poz = p[2] - o[2];
  const T h = dot3(pox, poy, poz, nx, ny, nz);
  const T po2 = dot3(pox, poy, poz, pox, poy, poz);
  const T longest2 = select(at_a, bc2, select(at_b, ca2, ab2));
  const T bound(16.0 * 16.0 * std::numeric_limits<double>::epsilon() * std::numeric_limits<double>::epsilon());
  const auto trusted = n2 * n2 > bound * ((po2 * longest2) * (e12 * e22));
  const T t = h / select(n2 > zero, n2, one);
  q[0] = p[0] - t * nx;
  q[1] = p[1] - t * ny;
  q[2] = p[2] - t * nz;
  // Edge functions: q is on the triangle when it is on the inner side of all three edges.
  const auto side = [&](const T u[3], const T v[3]) {
    const T ux = u[0] - q[0], uy = u[1] - q[1], uz = u[2] - q[2];
    const T vx = v[0] - q[0], vy = v[1] - q[1], vz = v[2] - q[2];
    return dot3(uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx, nx, ny, nz) >= zero;
  };
  return (n2 > zero) & trusted & side(b, c) & side(c, a) & side(a, b);
}

}  // namespace detail

/// Closest point on segment (a, b) to p: t is clamped to [0, 1]; a zero-length segment gives a.
/// Used by the surface index for canonical edge points; `out_point` may be null.
inline double closest_point_segment(const double p[3], const double a[3], const double b[3], double out_point[3]) {
  const auto sel = [](bool m, double x, double y) { return m ? x : y; };
  const auto less = [](double x, double y) { return x < y; };
  const double ex = b[0] - a[0], ey = b[1] - a[1], ez = b[2] - a[2];
  const double t = detail::segment_parameter(ex, ey, ez, p[0] - a[0], p[1] - a[1], p[2] - a[2], sel, less);
  const double x = a[0] + t * ex, y = a[1] + t * ey, z = a[2] + t * ez;
  if (out_point != nullptr) {
    out_point[0] = x;
    out_point[1] = y;
    out_point[2] = z;
  }
  return detail::dist2(p[0], p[1], p[2], x, y, z);
}

/// Scalar reference: the closest point of triangle (a, b, c) to p, with its region.
inline ClosestPointResult closest_point_triangle(const double p[3], const double a[3], const double b[3],
                                                 const double c[3]) {
  using detail::dist2;
  using detail::dot3;
  using detail::well_conditioned;
  ClosestPointResult r{};
  const auto finish = [&](double x, double y, double z, TriangleRegion region) {
    r.point[0] = x;
    r.point[1] = y;
    r.point[2] = z;
    r.squared_distance = dist2(p[0], p[1], p[2], x, y, z);
    r.region = region;
    return r;
  };
  const double abx = b[0] - a[0], aby = b[1] - a[1], abz = b[2] - a[2];
  const double acx = c[0] - a[0], acy = c[1] - a[1], acz = c[2] - a[2];
  const double apx = p[0] - a[0], apy = p[1] - a[1], apz = p[2] - a[2];
  const double d1 = dot3(abx, aby, abz, apx, apy, apz);
  const double d2 = dot3(acx, acy, acz, apx, apy, apz);
  if (d1 <= 0.0 && d2 <= 0.0) return finish(a[0], a[1], a[2], TriangleRegion::vertex0);

  const double bpx = p[0] - b[0], bpy = p[1] - b[1], bpz = p[2] - b[2];
  const double d3 = dot3(abx, aby, abz, bpx, bpy, bpz);
  const double d4 = dot3(acx, acy, acz, bpx, bpy, bpz);
  if (d3 >= 0.0 && d4 <= d3) return finish(b[0], b[1], b[2], TriangleRegion::vertex1);

  const double cpx = p[0] - c[0], cpy = p[1] - c[1], cpz = p[2] - c[2];
  const double d5 = dot3(abx, aby, abz, cpx, cpy, cpz);
  const double d6 = dot3(acx, acy, acz, cpx, cpy, cpz);
  if (d6 >= 0.0 && d5 <= d6) return finish(c[0], c[1], c[2], TriangleRegion::vertex2);

  // The vertex tests are plain dot products; the edge and face tests below use differences of
  // products that cancel on needles and slivers, so an ill-shaped triangle skips them.
  const double vc = d1 * d4 - d3 * d2;
  const double vb = d5 * d2 - d1 * d6;
  const double va = d3 * d6 - d5 * d4;
  const double sum = va + vb + vc;
  if (well_conditioned(abx, aby, abz, acx, acy, acz, dot3(apx, apy, apz, apx, apy, apz),
                       dot3(bpx, bpy, bpz, bpx, bpy, bpz))) {
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0) {
      const double t = d1 / (d1 - d3);
      return finish(a[0] + t * abx, a[1] + t * aby, a[2] + t * abz, TriangleRegion::edge0);
    }
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0) {
      const double t = d2 / (d2 - d6);
      return finish(a[0] + t * acx, a[1] + t * acy, a[2] + t * acz, TriangleRegion::edge2);
    }
    const double e43 = d4 - d3, e56 = d5 - d6;
    if (va <= 0.0 && e43 >= 0.0 && e56 >= 0.0 && e43 + e56 > 0.0) {
      const double t = e43 / (e43 + e56);
      return finish(b[0] + t * (c[0] - b[0]), b[1] + t * (c[1] - b[1]), b[2] + t * (c[2] - b[2]),
                    TriangleRegion::edge1);
    }
    if (sum > 0.0) {
      const double v = vb / sum, w = vc / sum;
      return finish(a[0] + abx * v + acx * w, a[1] + aby * v + acy * w, a[2] + abz * v + acz * w,
                    TriangleRegion::face);
    }
  }

  // Ill-conditioned, or no region held: the closest of the three edges, or the projection onto
  // the plane when it is on the triangle and closer (the lowest region on ties).
  const double* ends[3][2] = {{a, b}, {b, c}, {c, a}};
  double best[3];
  double best_d2 = closest_point_segment(p, a, b, best);
  TriangleRegion region = TriangleRegion::edge0;
  for (int k = 1; k < 3; ++k) {
    double q[3];
    const double dk = closest_point_segment(p, ends[k][0], ends[k][1], q);
    if (dk < best_d2) {
      best_d2 = dk;
      best[0] = q[0];
      best[1] = q[1];
      best[2] = q[2];
      region = static_cast<TriangleRegion>(1 + k);
    }
  }
  const auto sel = [](bool m, double x, double y) { return m ? x : y; };
  double q[3];
  if (detail::plane_projection(p, a, b, c, sel, q) && dist2(p[0], p[1], p[2], q[0], q[1], q[2]) < best_d2)
    return finish(q[0], q[1], q[2], TriangleRegion::face);
  return finish(best[0], best[1], best[2], region);
}

/// Triangles in structure-of-arrays form: vertex k's coordinate j of triangle i is at
/// `v[k][j][i]` (nine arrays of `count` doubles).
struct TrianglesView {
  const double* v[3][3];
};

/// Query points in structure-of-arrays form, one per (point, triangle) pair.
struct PointsView {
  const double* x;
  const double* y;
  const double* z;
};

/// Results in structure-of-arrays form; `point_x/y/z` may all be null (distance and region only).
struct ClosestPointsOutput {
  double* point_x;
  double* point_y;
  double* point_z;
  double* squared_distance;
  std::uint8_t* region;  ///< a TriangleRegion per pair
};

/// Batched: pair i is (point i, triangle i), one pair per SIMD lane, a scalar tail.
void closest_points_triangles_simd(int count, const PointsView& points, const TrianglesView& triangles,
                                   const ClosestPointsOutput& out);
/// Batched, one point against `count` triangles (the brute-force scan).
void closest_points_to_point_simd(int count, const double p[3], const TrianglesView& triangles,
                                  const ClosestPointsOutput& out);

}  // namespace cisim::kernels
