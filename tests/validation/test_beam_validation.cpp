// Validation of the beam through the user's path: a scene file, `cisim run`, the HDF5 output.
// References: ../shared/reference/validation.md (Mattiasson 1981 elastica table, the closed-form
// elastica, the circular arc under a tip moment, Euler buckling of a clamped-free column).
#include "studies/io/h5_file.hpp"
#include "tests/support/cli_runner.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace {

using cisim::test::TempDir;

// A slender test beam: L / d = 500, so that stretching and shear (which the elastica ignores)
// change the tip by about 1e-7 of L, far below the discretisation error being measured.
constexpr double kLength_mm = 100.0;
constexpr double kDiameter_mm = 0.2;
constexpr double kYoung_MPa = 1000.0;
const double kBendingStiffness_N_mm2 = kYoung_MPa * std::numbers::pi * std::pow(kDiameter_mm, 4) / 64.0;

struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
};

std::string vec(const Eigen::Vector3d& v) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v.x(), v.y(), v.z()); }

/// A cantilever scene along x (or rotated by `pose`) with dead tip loads.
std::string cantilever_scene(int elements, const Eigen::Vector3d& force_N, const Eigen::Vector3d& moment_N_mm,
                             int steps, const Pose& pose = {}) {
  const Eigen::Matrix3d& r = pose.rotation;
  return fmt::format(R"(title = "validation cantilever"
[implant]
elements = {}
[[implant.sections]]
length_mm = {}
diameter_start_mm = {}
youngs_modulus_MPa = {}
poisson_ratio = 0.3
[base]
position_mm = {}
axis = {}
normal = {}
[load]
tip_force_N = {}
tip_moment_N_mm = {}
steps = {}
)",
                     elements, kLength_mm, kDiameter_mm, kYoung_MPa, vec(pose.shift), vec(r.col(0)), vec(r.col(1)),
                     vec(r * force_N), vec(r * moment_N_mm), steps);
}

/// What a run gives: the tip's position and tangent, the base reaction.
struct Tip {
  Eigen::Vector3d position, tangent, reaction_force, reaction_moment, base;
};

Tip run_and_read(const std::string& scene_text) {
  TempDir dir;
  const auto run = cisim::test::run_scene(dir, scene_text);
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  cisim::h5::Reader h5(run.output_path);
  const auto p = h5.read("/centreline/position");
  const auto q = h5.read("/centreline/orientation");
  const std::size_t last = p.size() / 3 - 1;
  Tip tip;
  tip.position = {p[3 * last], p[3 * last + 1], p[3 * last + 2]};
  tip.base = {p[0], p[1], p[2]};
  const Eigen::Quaterniond qt(q[4 * last], q[4 * last + 1], q[4 * last + 2], q[4 * last + 3]);
  tip.tangent = qt * Eigen::Vector3d::UnitX();
  const auto f = h5.read("/reaction/base_force");
  const auto m = h5.read("/reaction/base_moment");
  REQUIRE(h5.read_string_attribute("/reaction/base_force", "units") == "mN");
  tip.reaction_force = 1e-3 * Eigen::Vector3d(f[0], f[1], f[2]);  // N, as the scene's loads
  tip.reaction_moment = 1e-3 * Eigen::Vector3d(m[0], m[1], m[2]);  // N*mm
  return tip;
}

/// Mattiasson 1981, Table 1: P L^2/EI, u/L, w/L, theta (rad).
constexpr double kMattiasson[4][4] = {{1, 0.05643, 0.30172, 0.46135},
                                      {2, 0.16064, 0.49346, 0.78175},
                                      {5, 0.38763, 0.71379, 1.21537},
                                      {10, 0.55500, 0.81061, 1.43029}};

/// Closed-form elastica of a cantilever under a tip dead load (validation.md):
/// returns u/L, w/L, theta for alpha = P L^2 / EI.
Eigen::Vector3d elastica(double alpha) {
  auto load_for = [](double theta) {
    const double k = std::sin(std::numbers::pi / 4 + theta / 2);
    const double phi1 = std::asin(1.0 / (k * std::sqrt(2.0)));
    const double r = std::comp_ellint_1(k) - std::ellint_1(k, phi1);
    return r * r;
  };
  double lo = 1e-9, hi = std::numbers::pi / 2 - 1e-12;  // load_for grows with theta
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (load_for(mid) < alpha ? lo : hi) = mid;
  }
  const double theta = 0.5 * (lo + hi);
  const double k = std::sin(std::numbers::pi / 4 + theta / 2);
  const double phi1 = std::asin(1.0 / (k * std::sqrt(2.0)));
  const double s = std::sqrt(alpha);
  const double x = std::sqrt(2.0 * std::sin(theta)) / s;
  const double w = 1.0 - 2.0 / s * (std::comp_ellint_2(k) - std::ellint_2(k, phi1));
  return {1.0 - x, w, theta};
}

/// u/L, w/L and theta of a cantilever along x bent in the x-y plane.
Eigen::Vector3d tip_measures(const Tip& t) {
  return {1.0 - t.position.x() / kLength_mm, t.position.y() / kLength_mm, std::atan2(t.tangent.y(), t.tangent.x())};
}

}  // namespace

TEST_CASE("The closed-form elastica reproduces Mattiasson's table", "[validation][beam]") {
  // Guards the reference used below: the table has 5 digits.
  for (const auto& row : kMattiasson) {
    const Eigen::Vector3d e = elastica(row[0]);
    for (int k = 0; k < 3; ++k) CHECK(std::abs(e[k] - row[k + 1]) < 1e-5);
  }
}

TEST_CASE("Cantilever under a tip dead load matches the elastica table at 32 elements", "[validation][beam]") {
  for (const auto& row : kMattiasson) {
    const double alpha = row[0];
    const double force = alpha * kBendingStiffness_N_mm2 / (kLength_mm * kLength_mm);
    const Tip tip = run_and_read(cantilever_scene(32, {0, force, 0}, {0, 0, 0}, 10));
    const Eigen::Vector3d got = tip_measures(tip);
    for (int k = 0; k < 3; ++k) {
      const double rel = std::abs(got[k] - row[k + 1]) / row[k + 1];
      INFO("P L^2/EI = " << alpha << ", " << (k == 0 ? "u/L" : k == 1 ? "w/L" : "theta") << ": table " << row[k + 1]
                         << ", computed " << got[k] << ", relative error " << rel);
      CHECK(rel < 1e-3);
    }
    // Global equilibrium of the output: reaction + tip load = 0, in force and in moment.
    const Eigen::Vector3d f(0, force, 0);
    CHECK((tip.reaction_force + f).norm() < 1e-9 * force);
    CHECK((tip.reaction_moment + (tip.position - tip.base).cross(f)).norm() < 1e-9 * force * kLength_mm);
  }
}

TEST_CASE("Cantilever tip error falls as O(h^2) when the elements double", "[validation][beam][convergence]") {
  const double alpha = 1.0;
  const Eigen::Vector3d exact = elastica(alpha);
  const double force = alpha * kBendingStiffness_N_mm2 / (kLength_mm * kLength_mm);
  std::vector<double> error_w;
  const std::vector<int> meshes{4, 8, 16, 32, 64};
  for (int n : meshes) {
    const Eigen::Vector3d got = tip_measures(run_and_read(cantilever_scene(n, {0, force, 0}, {0, 0, 0}, 4)));
    error_w.push_back(std::abs(got[1] - exact[1]) / exact[1]);
  }
  for (std::size_t i = 0; i + 1 < meshes.size(); ++i) {
    const double order = std::log2(error_w[i] / error_w[i + 1]);
    INFO("n = " << meshes[i] << " -> " << meshes[i + 1] << ": relative w error " << error_w[i] << " -> "
                << error_w[i + 1] << ", observed order " << order);
    CHECK(order > 1.9);
    CHECK(order < 2.1);
  }
  // validation.md expects about 0.2 / n^2 relative for exact-rotation 2-node elements.
  const double constant = error_w.back() * 64.0 * 64.0;
  INFO("error * n^2 at n = 64: " << constant);
  CHECK(constant > 0.05);
  CHECK(constant < 0.5);
}

TEST_CASE("Cantilever under a tip moment bends into a circular arc", "[validation][beam]") {
  for (double phi : {std::numbers::pi / 2, std::numbers::pi}) {
    const double moment = phi * kBendingStiffness_N_mm2 / kLength_mm;
    std::vector<double> errors;
    for (int n : {16, 32}) {
      const Tip tip = run_and_read(cantilever_scene(n, {0, 0, 0}, {0, 0, moment}, 8));
      const Eigen::Vector3d arc(kLength_mm * std::sin(phi) / phi, kLength_mm * (1 - std::cos(phi)) / phi, 0);
      // The discrete solution is known exactly too: every element turns by phi / n and its chord
      // (of the rest length, no axial force) follows the midpoint frame.
      Eigen::Vector3d polygon = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i)
        polygon += kLength_mm / n * Eigen::Vector3d(std::cos((i + 0.5) * phi / n), std::sin((i + 0.5) * phi / n), 0);
      const double err = (tip.position - arc).norm() / kLength_mm;
      const double turn = std::atan2(tip.tangent.y(), tip.tangent.x());
      INFO("phi = " << phi << ", n = " << n << ": tip " << tip.position.transpose() << " vs arc " << arc.transpose()
                    << ", error/L " << err << ", tip angle " << turn);
      if (n == 32) CHECK(err < 1e-3);
      CHECK((tip.position - polygon).norm() < 1e-9 * kLength_mm);
      // The rotation is exact whatever the mesh: each element carries the same curvature.
      CHECK(std::abs(std::remainder(turn - phi, 2 * std::numbers::pi)) < 1e-8);
      errors.push_back(err);
    }
    CHECK(std::log2(errors[0] / errors[1]) == Approx(2.0).margin(0.1));
  }
}

TEST_CASE("A clamped-free column takes off laterally at the Euler load pi^2 EI / 4 L^2", "[validation][beam][buckling]") {
  const double critical_N = std::numbers::pi * std::numbers::pi * kBendingStiffness_N_mm2 / (4 * kLength_mm * kLength_mm);
  // Push to 1.04 P_cr in steps of 0.5 % with a lateral imperfection of 1e-5 of the axial load.
  const double max_factor = 1.04;
  const int steps = 208;
  const Eigen::Vector3d force(-max_factor * critical_N, 1e-5 * max_factor * critical_N, 0);
  TempDir dir;
  const auto run = cisim::test::run_scene(dir, cantilever_scene(32, force, {0, 0, 0}, steps));
  INFO(run.log);
  REQUIRE(run.exit_code == 0);
  cisim::h5::Reader h5(run.output_path);
  const auto factor = h5.read("/load_history/load_factor");
  const auto tip = h5.read("/load_history/tip_position");
  // The take-off load: where the lateral tip deflection first passes 1 % of L (interpolated).
  const double threshold = 0.01 * kLength_mm;
  double takeoff = -1.0, w_prev = 0.0, f_prev = 0.0;
  for (std::size_t i = 0; i < factor.size(); ++i) {
    const double w = tip[3 * i + 1];
    if (w >= threshold) {
      takeoff = f_prev + (factor[i] - f_prev) * (threshold - w_prev) / (w - w_prev);
      break;
    }
    w_prev = w;
    f_prev = factor[i];
  }
  const double takeoff_ratio = takeoff * max_factor;
  INFO("take-off at P / P_cr = " << takeoff_ratio);
  REQUIRE(takeoff > 0.0);
  // Half a load step (0.25 % of P_cr) of resolution, plus the O(h^2) error of 32 elements.
  CHECK(std::abs(takeoff_ratio - 1.0) < 5e-3);
  // Well below the critical load the column stays straight: at 0.9 P_cr the lateral deflection
  // is the imperfection amplified by about 1 / (1 - P / P_cr), far below the threshold.
  const std::size_t at_09 = static_cast<std::size_t>(std::round(0.9 / max_factor * steps)) - 1;
  CHECK(std::abs(tip[3 * at_09 + 1]) < 1e-3 * kLength_mm);
}

TEST_CASE("A rigid motion of the whole scene moves the result with it", "[validation][beam][invariants]") {
  const double force = 5.0 * kBendingStiffness_N_mm2 / (kLength_mm * kLength_mm);
  const Eigen::Vector3d f(0, force, 0.3 * force), m(0.1 * force * kLength_mm, 0, 0);
  const Tip plain = run_and_read(cantilever_scene(24, f, m, 10));
  Pose pose;
  pose.rotation = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 0.7, -0.4).normalized()).toRotationMatrix();
  pose.shift = {12.5, -3.0, 40.0};
  const Tip moved = run_and_read(cantilever_scene(24, f, m, 10, pose));
  const Eigen::Vector3d expected = pose.rotation * plain.position + pose.shift;
  INFO("tip " << moved.position.transpose() << " expected " << expected.transpose());
  CHECK((moved.position - expected).norm() < 1e-9 * kLength_mm);
  CHECK((moved.tangent - pose.rotation * plain.tangent).norm() < 1e-9);
  CHECK(moved.reaction_force.norm() == Approx(plain.reaction_force.norm()).epsilon(1e-9));
  CHECK(moved.reaction_moment.norm() == Approx(plain.reaction_moment.norm()).epsilon(1e-9));
}
