#include "kernels/closest_point_triangle.hpp"

#include "kernels/lane_math.hpp"

namespace cisim::kernels {
namespace {

using Mask = xsimd::batch_bool<double>;

/// Lane-wise selection and ordering for the shared detail:: helpers.
const auto simd_select = [](const Mask& m, const SimdBatch& a, const SimdBatch& b) { return lane_select(m, a, b); };
const auto simd_less = [](const SimdBatch& a, const SimdBatch& b) { return a < b; };

/// Closest point of segment (a, a + e) to p in every lane (the SIMD twin of closest_point_segment).
void segment_lanes(const SimdBatch p[3], const SimdBatch a[3], const SimdBatch b[3], SimdBatch out[3], SimdBatch& d2) {
  const SimdBatch ex = b[0] - a[0], ey = b[1] - a[1], ez = b[2] - a[2];
  const SimdBatch t =
      detail::segment_parameter(ex, ey, ez, p[0] - a[0], p[1] - a[1], p[2] - a[2], simd_select, simd_less);
  out[0] = a[0] + t * ex;
  out[1] = a[1] + t * ey;
  out[2] = a[2] + t * ez;
  d2 = detail::dist2(p[0], p[1], p[2], out[0], out[1], out[2]);
}

/// Sets `dst` to `src` (point and region code) where `m` holds.
void assign(const Mask& m, SimdBatch dst[3], SimdBatch& dst_region, const SimdBatch& x, const SimdBatch& y,
            const SimdBatch& z, double region) {
  dst[0] = lane_select(m, x, dst[0]);
  dst[1] = lane_select(m, y, dst[1]);
  dst[2] = lane_select(m, z, dst[2]);
  dst_region = lane_select(m, SimdBatch(region), dst_region);
}

/// The SIMD twin of closest_point_triangle: every region's candidate in every lane, then
/// selection in reverse priority order so that the scalar version's first matching region wins.
/// A candidate no lane selects is skipped (the result is the same; a far point is in vertex
/// regions of most triangles, and divisions are dear).
void triangle_lanes(const SimdBatch p[3], const SimdBatch a[3], const SimdBatch b[3], const SimdBatch c[3],
                    SimdBatch point[3], SimdBatch& squared_distance, SimdBatch& region) {
  using detail::dot3;
  const SimdBatch zero(0.0);
  const SimdBatch abx = b[0] - a[0], aby = b[1] - a[1], abz = b[2] - a[2];
  const SimdBatch acx = c[0] - a[0], acy = c[1] - a[1], acz = c[2] - a[2];
  const SimdBatch apx = p[0] - a[0], apy = p[1] - a[1], apz = p[2] - a[2];
  const SimdBatch d1 = dot3(abx, aby, abz, apx, apy, apz);
  const SimdBatch d2 = dot3(acx, acy, acz, apx, apy, apz);
  const SimdBatch bpx = p[0] - b[0], bpy = p[1] - b[1], bpz = p[2] - b[2];
  const SimdBatch d3 = dot3(abx, aby, abz, bpx, bpy, bpz);
  const SimdBatch d4 = dot3(acx, acy, acz, bpx, bpy, bpz);
  const SimdBatch cpx = p[0] - c[0], cpy = p[1] - c[1], cpz = p[2] - c[2];
  const SimdBatch d5 = dot3(abx, aby, abz, cpx, cpy, cpz);
  const SimdBatch d6 = dot3(acx, acy, acz, cpx, cpy, cpz);
  const Mask in_a = (d1 <= zero) & (d2 <= zero);
  const Mask in_b = (d3 >= zero) & (d4 <= d3);
  const Mask in_c = (d6 >= zero) & (d5 <= d6);

  point[0] = point[1] = point[2] = zero;
  region = zero;
  if (!xsimd::all(in_a | in_b | in_c)) {
    const SimdBatch vc = d1 * d4 - d3 * d2;
    const SimdBatch vb = d5 * d2 - d1 * d6;
    const SimdBatch va = d3 * d6 - d5 * d4;
    const SimdBatch sum = va + vb + vc;
    const SimdBatch e43 = d4 - d3, e56 = d5 - d6;
    const Mask shaped = detail::well_conditioned(abx, aby, abz, acx, acy, acz, dot3(apx, apy, apz, apx, apy, apz),
                                                 dot3(bpx, bpy, bpz, bpx, bpy, bpz));
    const Mask in_ab = shaped & (vc <= zero) & (d1 >= zero) & (d3 <= zero) & (d1 - d3 > zero);
    const Mask in_ac = shaped & (vb <= zero) & (d2 >= zero) & (d6 <= zero) & (d2 - d6 > zero);
    const Mask in_bc = shaped & (va <= zero) & (e43 >= zero) & (e56 >= zero) & (e43 + e56 > zero);
    const Mask in_face = shaped & (sum > zero);
    const bool fallback = !xsimd::all(in_a | in_b | in_c | in_ab | in_ac | in_bc | in_face);
    if (fallback) {
      // The closest edge, or the plane projection when it is on the triangle and closer.
      SimdBatch best_d2, q[3], dk;
      segment_lanes(p, a, b, point, best_d2);
      region = SimdBatch(static_cast<double>(TriangleRegion::edge0));
      segment_lanes(p, b, c, q, dk);
      Mask better = dk < best_d2;
      best_d2 = lane_select(better, dk, best_d2);
      assign(better, point, region, q[0], q[1], q[2], static_cast<double>(TriangleRegion::edge1));
      segment_lanes(p, c, a, q, dk);
      better = dk < best_d2;
      best_d2 = lane_select(better, dk, best_d2);
      assign(better, point, region, q[0], q[1], q[2], static_cast<double>(TriangleRegion::edge2));
      const Mask on_triangle = detail::plane_projection(p, a, b, c, simd_select, q);
      better = on_triangle & (detail::dist2(p[0], p[1], p[2], q[0], q[1], q[2]) < best_d2);
      assign(better, point, region, q[0], q[1], q[2], static_cast<double>(TriangleRegion::face));
    }
    // Reverse priority: the scalar version's first region that holds is written last.
    if (xsimd::any(in_face)) {
      const SimdBatch v = vb / sum, w = vc / sum;
      assign(in_face, point, region, a[0] + abx * v + acx * w, a[1] + aby * v + acy * w, a[2] + abz * v + acz * w,
             static_cast<double>(TriangleRegion::face));
    }
    if (xsimd::any(in_bc)) {
      const SimdBatch t = e43 / (e43 + e56);
      assign(in_bc, point, region, b[0] + t * (c[0] - b[0]), b[1] + t * (c[1] - b[1]), b[2] + t * (c[2] - b[2]),
             static_cast<double>(TriangleRegion::edge1));
    }
    if (xsimd::any(in_ac)) {
      const SimdBatch t = d2 / (d2 - d6);
      assign(in_ac, point, region, a[0] + t * acx, a[1] + t * acy, a[2] + t * acz,
             static_cast<double>(TriangleRegion::edge2));
    }
    if (xsimd::any(in_ab)) {
      const SimdBatch t = d1 / (d1 - d3);
      assign(in_ab, point, region, a[0] + t * abx, a[1] + t * aby, a[2] + t * abz,
             static_cast<double>(TriangleRegion::edge0));
    }
  }
  assign(in_c, point, region, c[0], c[1], c[2], static_cast<double>(TriangleRegion::vertex2));
  assign(in_b, point, region, b[0], b[1], b[2], static_cast<double>(TriangleRegion::vertex1));
  assign(in_a, point, region, a[0], a[1], a[2], static_cast<double>(TriangleRegion::vertex0));
  squared_distance = detail::dist2(p[0], p[1], p[2], point[0], point[1], point[2]);
}

/// Loads triangle lanes i .. i + width - 1.
void load_triangles(const TrianglesView& t, int i, SimdBatch a[3], SimdBatch b[3], SimdBatch c[3]) {
  for (int j = 0; j < 3; ++j) {
    a[j] = SimdBatch::load_unaligned(t.v[0][j] + i);
    b[j] = SimdBatch::load_unaligned(t.v[1][j] + i);
    c[j] = SimdBatch::load_unaligned(t.v[2][j] + i);
  }
}

/// Stores lanes i .. i + width - 1 of the results.
void store_results(const ClosestPointsOutput& out, int i, const SimdBatch point[3], const SimdBatch& d2,
                   const SimdBatch& region) {
  if (out.point_x != nullptr) {
    point[0].store_unaligned(out.point_x + i);
    point[1].store_unaligned(out.point_y + i);
    point[2].store_unaligned(out.point_z + i);
  }
  d2.store_unaligned(out.squared_distance + i);
  alignas(64) double codes[SimdBatch::size];
  region.store_aligned(codes);
  for (std::size_t k = 0; k < SimdBatch::size; ++k) out.region[i + k] = static_cast<std::uint8_t>(codes[k]);
}

/// Scalar reference for pair i, written to the same outputs.
void scalar_pair(const ClosestPointsOutput& out, int i, const double p[3], const TrianglesView& t) {
  const double a[3] = {t.v[0][0][i], t.v[0][1][i], t.v[0][2][i]};
  const double b[3] = {t.v[1][0][i], t.v[1][1][i], t.v[1][2][i]};
  const double c[3] = {t.v[2][0][i], t.v[2][1][i], t.v[2][2][i]};
  const ClosestPointResult r = closest_point_triangle(p, a, b, c);
  if (out.point_x != nullptr) {
    out.point_x[i] = r.point[0];
    out.point_y[i] = r.point[1];
    out.point_z[i] = r.point[2];
  }
  out.squared_distance[i] = r.squared_distance;
  out.region[i] = static_cast<std::uint8_t>(r.region);
}

}  // namespace

void closest_points_triangles_simd(int count, const PointsView& points, const TrianglesView& triangles,
                                   const ClosestPointsOutput& out) {
  constexpr int width = static_cast<int>(SimdBatch::size);
  int i = 0;
  for (; i + width <= count; i += width) {
    const SimdBatch p[3] = {SimdBatch::load_unaligned(points.x + i), SimdBatch::load_unaligned(points.y + i),
                            SimdBatch::load_unaligned(points.z + i)};
    SimdBatch a[3], b[3], c[3], point[3], d2, region;
    load_triangles(triangles, i, a, b, c);
    triangle_lanes(p, a, b, c, point, d2, region);
    store_results(out, i, point, d2, region);
  }
  for (; i < count; ++i) {
    const double p[3] = {points.x[i], points.y[i], points.z[i]};
    scalar_pair(out, i, p, triangles);
  }
}

void closest_points_to_point_simd(int count, const double p[3], const TrianglesView& triangles,
                                  const ClosestPointsOutput& out) {
  constexpr int width = static_cast<int>(SimdBatch::size);
  const SimdBatch pb[3] = {SimdBatch(p[0]), SimdBatch(p[1]), SimdBatch(p[2])};
  int i = 0;
  for (; i + width <= count; i += width) {
    SimdBatch a[3], b[3], c[3], point[3], d2, region;
    load_triangles(triangles, i, a, b, c);
    triangle_lanes(pb, a, b, c, point, d2, region);
    store_results(out, i, point, d2, region);
  }
  for (; i < count; ++i) scalar_pair(out, i, p, triangles);
}

}  // namespace cisim::kernels
