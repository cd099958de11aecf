/// @file contact_squeeze.cpp
/// @brief The least-norm wall forces at a shared collision point (Dykstra's projection, then a
/// line search that keeps every force in its cone).

#include "engine/contact/contact_squeeze.hpp"

#include "engine/contact/contact_step.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cisim {
namespace {

/// At most this many walls at one point (kPlanesPerPoint, with room).
constexpr int kMostWalls = 8;
/// Dykstra's iterations: it converges linearly; the line search makes any iterate safe.
constexpr int kDykstraIterations = 400;
/// A new set is kept only if its norm is this much (relatively) below the old one's: a point with
/// no squeeze (one answer only) keeps its forces bit for bit.
constexpr double kLeastGain = 1e-6;

/// The projection of v onto the cone {|v_t| <= mu v_n} around n (onto the ray of n when mu = 0).
Eigen::Vector3d project_to_cone(const Eigen::Vector3d& v, const Eigen::Vector3d& n, double mu) {
  const double s = v.dot(n);
  if (!(mu > 0.0)) return std::max(s, 0.0) * n;
  const Eigen::Vector3d t = v - s * n;
  const double tau = t.norm();
  if (tau <= mu * s) return v;
  if (mu * tau <= -s) return Eigen::Vector3d::Zero();
  const double a = (s + mu * tau) / (1.0 + mu * mu);
  return a * (n + (mu / tau) * t);
}

/// How far v is outside its cone, N (0 inside).
double cone_violation(const Eigen::Vector3d& v, const Eigen::Vector3d& n, double mu) {
  const double s = v.dot(n);
  const double tau = (v - s * n).norm();
  return std::max({0.0, -s, tau - std::max(mu, 0.0) * s});
}

}  // namespace

SqueezeRelease least_squeeze(std::span<PointWallForce> walls) {
  SqueezeRelease out;
  const int m = static_cast<int>(walls.size());
  for (const PointWallForce& w : walls) out.normal_before_N += w.force_N.dot(w.normal);
  out.normal_after_N = out.normal_before_N;
  if (m < 2 || m > kMostWalls) return out;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double size_N = 0.0, norm0 = 0.0;
  for (const PointWallForce& w : walls) {
    sum += w.force_N;
    size_N += w.force_N.norm();
    norm0 += w.force_N.squaredNorm();
  }
  if (!(size_N > 0.0) || !std::isfinite(size_N)) return out;
  // Dykstra: the projection of 0 onto {sum fixed} and the product of the cones, alternating.
  std::array<Eigen::Vector3d, kMostWalls> x, p, q, y;
  for (int i = 0; i < m; ++i) x[i] = p[i] = q[i] = Eigen::Vector3d::Zero();
  for (int it = 0; it < kDykstraIterations; ++it) {
    for (int i = 0; i < m; ++i) {
      y[i] = project_to_cone(x[i] + p[i], walls[i].normal, walls[i].friction);
      p[i] += x[i] - y[i];
    }
    Eigen::Vector3d shift = sum;
    for (int i = 0; i < m; ++i) shift -= y[i] + q[i];
    shift /= m;
    double moved = 0.0;
    for (int i = 0; i < m; ++i) {
      const Eigen::Vector3d next = y[i] + q[i] + shift;  // onto the sum's plane: the last projection
      q[i] += y[i] - next;
      moved = std::max(moved, (next - x[i]).norm());
      x[i] = next;
    }
    if (moved <= 1e-14 * size_N) break;
  }
  // The segment from the old set toward x keeps the sum; go as far as the cones allow (a force
  // already outside its cone by the solve's tolerance may stay as far outside, no farther).
  auto allowed = [&](double t) {
    for (int i = 0; i < m; ++i) {
      const PointWallForce& w = walls[i];
      const Eigen::Vector3d f = w.force_N + t * (x[i] - w.force_N);
      const double slack = std::max(cone_violation(w.force_N, w.normal, w.friction), 1e-12 * size_N);
      if (cone_violation(f, w.normal, w.friction) > slack) return false;
    }
    return true;
  };
  double t = 1.0;
  if (!allowed(1.0)) {
    double lo = 0.0, hi = 1.0;
    for (int k = 0; k < 50; ++k) ((allowed(0.5 * (lo + hi))) ? lo : hi) = 0.5 * (lo + hi);
    t = lo;
  }
  double norm1 = 0.0;
  for (int i = 0; i < m; ++i) norm1 += (walls[i].force_N + t * (x[i] - walls[i].force_N)).squaredNorm();
  if (!(norm1 < (1.0 - kLeastGain) * norm0)) return out;
  out.changed = true;
  out.normal_after_N = 0.0;
  for (int i = 0; i < m; ++i) {
    walls[i].force_N += t * (x[i] - walls[i].force_N);
    out.normal_after_N += walls[i].force_N.dot(walls[i].normal);
  }
  return out;
}

}  // namespace cisim

namespace cisim::contact_step {

void release_point_squeezes(const StepContext& ctx, ContactWorkspace& cw, NewtonOutcome& out) {
  const int k = ctx.rows_per_contact;
  const std::size_t count = cw.contacts.size();
  std::array<PointWallForce, kPlanesPerPoint> walls;
  std::array<std::size_t, kPlanesPerPoint> index{};
  for (std::size_t begin = 0; begin < count;) {
    std::size_t end = begin;
    while (end < count && cw.contacts[end].point == cw.contacts[begin].point) ++end;  // point order
    int m = 0;
    bool sticking = k == 1;  // frictionless: only a pinch is undetermined, and it has no slip
    for (std::size_t i = begin; i < end && m < kPlanesPerPoint; ++i) {
      const Contact& c = cw.contacts[i];
      const double* lambda = cw.force.data() + i * k;
      if (c.surface != ContactSurface::wall || !(lambda[0] > 0.0)) continue;  // the membrane is compliant
      // One sticking wall holds the point still, so the others' slip has no direction to keep:
      // all are free in their cones. With every wall slipping the point slides along them and the
      // forces are determined (each against the same motion).
      if (k == 3 && contact::classify_contact(lambda[0], std::hypot(lambda[1], lambda[2]), cw.friction[i]) ==
                        contact::ContactStatus::stick)
        sticking = true;
      walls[m] = PointWallForce{contact_force(c, lambda, k), c.normal, k == 3 ? cw.friction[i] : 0.0};
      index[m++] = i;
    }
    begin = end;
    if (m < 2 || !sticking) continue;
    const SqueezeRelease r = least_squeeze(std::span(walls.data(), m));
    if (!r.changed) continue;
    ++out.squeezes_released;
    out.largest_squeeze_N = std::max(out.largest_squeeze_N, r.normal_before_N - r.normal_after_N);
    for (int j = 0; j < m; ++j) {
      const Contact& c = cw.contacts[index[j]];
      double* lambda = cw.force.data() + index[j] * k;
      lambda[0] = walls[j].force_N.dot(c.normal);
      if (k == 3) {
        lambda[1] = walls[j].force_N.dot(c.tangent1);
        lambda[2] = walls[j].force_N.dot(c.tangent2);
      }
    }
  }
}

}  // namespace cisim::contact_step
