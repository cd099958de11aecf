// Tests for the insertion's axis (engine/insertion/insertion.hpp): insertion_pose, and the tool
// tilt of a study's repetitions, which works in the same entry frame.

#include "engine/insertion/insertion.hpp"

#include "engine/geometry/parametric_cochlea.hpp"
#include "engine/scene/scene.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

using namespace cisim;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A cochlea frame that is not the coordinate axes: entry tangent and modiolar axis oblique.
CochleaModel oblique_frame() {
  CochleaModel c;
  c.entry_point_mm = Eigen::Vector3d(1.0, -2.0, 0.5);
  c.entry_tangent = Eigen::Vector3d(0.8, 0.6, 0.0);
  c.modiolar_axis = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  return c;
}

/// The insertion axis insertion_pose gives for (angle, azimuth).
Eigen::Vector3d pose_axis(const CochleaModel& c, double angle_deg, double azimuth_deg) {
  InsertionSpec spec;
  spec.angle_deg = angle_deg;
  spec.azimuth_deg = azimuth_deg;
  return insertion_pose(c, spec, 20.0).axis;
}

double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / kDeg;
}

}  // namespace

TEST_CASE("The insertion axis leans from the entry tangent by the insertion angle", "[insertion][pose]") {
  const CochleaModel c = oblique_frame();
  for (const double angle : {0.0, 10.0, 45.0, 85.0})
    for (const double azimuth : {-90.0, 0.0, 60.0}) {
      const Eigen::Vector3d a = pose_axis(c, angle, azimuth);
      CHECK(a.norm() == Approx(1.0).epsilon(1e-14));
      CHECK(angle_between_deg(a, c.entry_tangent) == Approx(angle).margin(1e-9));
      // The tool starts on the axis, L + gap behind the entry point.
      InsertionSpec spec;
      spec.angle_deg = angle;
      spec.azimuth_deg = azimuth;
      const InsertionPose pose = insertion_pose(c, spec, 20.0);
      CHECK((c.entry_point_mm - pose.base_position_mm - (20.0 + spec.start_gap_mm) * a).norm() < 1e-12);
      CHECK(std::abs(pose.base_normal.dot(a)) < 1e-12);
    }
}

TEST_CASE("The tool's tilt turns the insertion axis by the tilt angle, in its direction", "[insertion][pose]") {
  double angle = 0.0, azimuth = 0.0;
  // No tilt: the same axis.
  tilt_insertion_axis(30.0, -90.0, 0.0, 123.0, angle, azimuth);
  CHECK(angle == Approx(30.0).margin(1e-12));
  CHECK(azimuth == Approx(-90.0).margin(1e-12));
  // Toward direction 0 the angle grows by the tilt, the azimuth stays.
  tilt_insertion_axis(30.0, -90.0, 2.0, 0.0, angle, azimuth);
  CHECK(angle == Approx(32.0).margin(1e-9));
  CHECK(azimuth == Approx(-90.0).margin(1e-9));
  // Through the entry tangent: a positive angle on the opposite azimuth.
  tilt_insertion_axis(1.0, 0.0, 3.0, 180.0, angle, azimuth);
  CHECK(angle == Approx(2.0).margin(1e-9));
  CHECK(std::abs(azimuth) == Approx(180.0).margin(1e-9));
  // Capped at 89 deg.
  tilt_insertion_axis(88.0, 0.0, 5.0, 0.0, angle, azimuth);
  CHECK(angle == 89.0);
  // Anywhere else: the axes insertion_pose places for the two differ by the tilt, in a frame that
  // is not the coordinate axes, so the tilt and the pose agree on the entry frame.
  const CochleaModel c = oblique_frame();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> th(0.0, 80.0), ph(-180.0, 180.0), tilt(0.0, 5.0), dir(0.0, 360.0);
  for (int i = 0; i < 200; ++i) {
    const double a0 = th(rng), z0 = ph(rng), t = tilt(rng), d = dir(rng);
    tilt_insertion_axis(a0, z0, t, d, angle, azimuth);
    INFO("angle " << a0 << ", azimuth " << z0 << ", tilt " << t << " toward " << d);
    CHECK(angle >= 0.0);
    CHECK(angle_between_deg(pose_axis(c, a0, z0), pose_axis(c, angle, azimuth)) == Approx(t).margin(1e-7));
  }
}
