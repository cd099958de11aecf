/// @file test_contact_squeeze.cpp
/// @brief Tests of engine/contact/contact_squeeze: a pinch and a frictional V-groove loaded with a
/// self-balanced squeeze keep their sum and lose the squeeze (checked against a brute-force
/// search of the least-norm set), every force stays in its cone, and a point whose forces are the
/// only ones possible keeps them bit for bit.

#include "engine/contact/contact_squeeze.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using cisim::PointWallForce;

namespace {

Eigen::Vector3d sum_of(const std::vector<PointWallForce>& w) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& f : w) s += f.force_N;
  return s;
}

/// How far f is outside the cone of mu around n (0 inside).
double outside_cone(const PointWallForce& w) {
  const double s = w.force_N.dot(w.normal);
  return std::max(-s, (w.force_N - s * w.normal).norm() - w.friction * s);
}

double norm_of(const std::vector<PointWallForce>& w) {
  double n = 0.0;
  for (const auto& f : w) n += f.force_N.squaredNorm();
  return std::sqrt(n);
}

/// The two walls of the groove that wedged the built-in array at mu = 1.006 (stress run 24): normals
/// 96 deg apart, so that each cone (45.2 deg) holds the other's reversed force.
std::vector<PointWallForce> groove(double mu) {
  const double half = 0.5 * 96.0 * M_PI / 180.0;
  const Eigen::Vector3d na(std::sin(half), 0.0, std::cos(half)), nb(-std::sin(half), 0.0, std::cos(half));
  return {PointWallForce{Eigen::Vector3d::Zero(), na, mu}, PointWallForce{Eigen::Vector3d::Zero(), nb, mu}};
}

}  // namespace

TEST_CASE("A frictionless pinch loses its squeeze and keeps its sum", "[contact][squeeze]") {
  std::vector<PointWallForce> w{{Eigen::Vector3d(0, 0, 5.0), Eigen::Vector3d::UnitZ(), 0.0},
                                {Eigen::Vector3d(0, 0, -4.99), -Eigen::Vector3d::UnitZ(), 0.0}};
  const Eigen::Vector3d before = sum_of(w);
  const cisim::SqueezeRelease r = cisim::least_squeeze(w);
  REQUIRE(r.changed);
  CHECK(r.normal_before_N == Approx(9.99));
  CHECK(r.normal_after_N == Approx(0.01).margin(1e-9));  // all on the wall the sum presses
  CHECK((sum_of(w) - before).norm() < 1e-12);
  CHECK(w[1].force_N.norm() < 1e-9);
}

TEST_CASE("A frictional V-groove's squeeze is removed down to the least-norm forces", "[contact][squeeze]") {
  const double mu = 1.006;
  std::vector<PointWallForce> w = groove(mu);
  // What a push into the groove explains (the frictionless split of 30 mN along its bisector),
  // plus a pair that balances itself: 40x as large, along the difference of the normals (42 deg
  // from each normal, inside both cones).
  const double push_N = 0.030;
  const Eigen::Vector3d into = w[0].normal + w[1].normal;
  const Eigen::Vector3d d = (w[0].normal - w[1].normal).normalized();
  const double s = 40.0 * push_N;
  w[0].force_N = 0.5 * push_N / into.norm() * into + s * d;
  w[1].force_N = 0.5 * push_N / into.norm() * into - s * d;
  REQUIRE(outside_cone(w[0]) <= 0.0);
  REQUIRE(outside_cone(w[1]) <= 0.0);
  const Eigen::Vector3d total = sum_of(w);
  const cisim::SqueezeRelease r = cisim::least_squeeze(w);
  REQUIRE(r.changed);
  CHECK((sum_of(w) - total).norm() < 1e-12);
  for (const auto& f : w) CHECK(outside_cone(f) <= 1e-12);
  CHECK(r.normal_before_N > 20.0 * r.normal_after_N);
  // The least norm by brute force: every split (f, total - f) on a fine grid in both cones.
  double best = std::numeric_limits<double>::infinity();
  const int n = 160;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const Eigen::Vector3d f = 0.04 * Eigen::Vector3d(i, j, k) / n - Eigen::Vector3d(0.02, 0.02, 0.0);
        PointWallForce a{f, w[0].normal, mu}, b{total - f, w[1].normal, mu};
        if (outside_cone(a) > 0.0 || outside_cone(b) > 0.0) continue;
        best = std::min(best, std::sqrt(f.squaredNorm() + (total - f).squaredNorm()));
      }
  REQUIRE(std::isfinite(best));
  INFO("least_squeeze " << norm_of(w) << " N, the grid's least " << best << " N");
  CHECK(norm_of(w) <= best * (1.0 + 1e-3));
  CHECK(norm_of(w) >= best * (1.0 - 1e-2));  // the grid is within 1 % of the true least
}

TEST_CASE("Forces that are the only ones possible are kept bit for bit", "[contact][squeeze]") {
  // Frictionless walls with independent normals: the sum decomposes one way only.
  std::vector<PointWallForce> w = groove(0.0);
  w[0].force_N = 0.02 * w[0].normal;
  w[1].force_N = 0.03 * w[1].normal;
  const std::vector<PointWallForce> before = w;
  CHECK_FALSE(cisim::least_squeeze(w).changed);
  CHECK(w[0].force_N == before[0].force_N);
  CHECK(w[1].force_N == before[1].force_N);
  // One wall: nothing to share.
  std::vector<PointWallForce> one{{Eigen::Vector3d(0.001, 0, 0.02), Eigen::Vector3d::UnitZ(), 0.3}};
  CHECK_FALSE(cisim::least_squeeze(one).changed);
}

TEST_CASE("Random squeezed sets keep their sum and their cones", "[contact][squeeze]") {
  std::mt19937_64 rng(20161017);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), mu_of(0.0, 1.5), size(0.0, 1.0);
  int changed = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const int m = 2 + trial % 3;
    std::vector<PointWallForce> w(m);
    for (auto& f : w) {
      f.normal = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
      f.friction = mu_of(rng);
      // A force inside the cone: normal part, and a tangential part within mu of it.
      Eigen::Vector3d t = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      t -= t.dot(f.normal) * f.normal;
      const double fn = size(rng);
      f.force_N = fn * f.normal;
      if (t.norm() > 0.0) f.force_N += f.friction * fn * size(rng) * t.normalized();
    }
    const Eigen::Vector3d total = sum_of(w);
    const double norm0 = norm_of(w);
    const cisim::SqueezeRelease r = cisim::least_squeeze(w);
    changed += r.changed;
    CHECK((sum_of(w) - total).norm() <= 1e-12 * (1.0 + norm0));
    for (const auto& f : w) CHECK(outside_cone(f) <= 1e-12 * (1.0 + norm0));
    CHECK(norm_of(w) <= norm0);
  }
  CHECK(changed > 100);  // random sets are mostly squeezed; the checks above are not vacuous
}
