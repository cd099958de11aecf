// Beam element kernels: SIMD against the scalar reference, force against the energy, tangent
// against the force, objectivity. Configurations are random but seeded (reproducible).
#include "kernels/beam_element.hpp"
#include "kernels/beam_element_core.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace {

using cisim::kernels::BeamElementOutput;
using cisim::kernels::BeamNodesView;
using cisim::kernels::BeamSectionsView;

/// A chain of n + 1 nodes and n elements in SoA form, with owned storage.
struct Chain {
  int elements = 0;
  std::vector<double> x, y, z, qw, qx, qy, qz;
  std::vector<double> length, ea, ga, gj, ei, g0[3], k0[3];
  BeamNodesView nodes() const { return {x.data(), y.data(), z.data(), qw.data(), qx.data(), qy.data(), qz.data()}; }
  BeamSectionsView sections() const {
    return {length.data(), ea.data(), ga.data(), gj.data(), ei.data(),
            {g0[0].data(), g0[1].data(), g0[2].data()}, {k0[0].data(), k0[1].data(), k0[2].data()}};
  }
  Eigen::Quaterniond q(int i) const { return Eigen::Quaterniond(qw[i], qx[i], qy[i], qz[i]); }
  void set_q(int i, const Eigen::Quaterniond& q) { qw[i] = q.w(); qx[i] = q.x(); qy[i] = q.y(); qz[i] = q.z(); }
  Eigen::Vector3d p(int i) const { return {x[i], y[i], z[i]}; }
  void set_p(int i, const Eigen::Vector3d& v) { x[i] = v.x(); y[i] = v.y(); z[i] = v.z(); }
};

/// Random chain: element lengths ~1 mm, relative rotations up to `max_angle` rad, some exactly zero.
Chain random_chain(int n, double max_angle, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Chain c;
  c.elements = n;
  for (auto* v : {&c.x, &c.y, &c.z, &c.qw, &c.qx, &c.qy, &c.qz}) v->resize(n + 1);
  for (auto* v : {&c.length, &c.ea, &c.ga, &c.gj, &c.ei, &c.g0[0], &c.g0[1], &c.g0[2], &c.k0[0], &c.k0[1], &c.k0[2]})
    v->resize(n);
  Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  Eigen::Vector3d p(u(rng), u(rng), u(rng));
  for (int i = 0; i <= n; ++i) {
    c.set_p(i, p);
    c.set_q(i, q);
    if (i == n) break;
    c.length[i] = 0.5 + 0.5 * (u(rng) + 1.0);
    c.ea[i] = 50.0 * (2.0 + u(rng));
    c.ga[i] = 20.0 * (2.0 + u(rng));
    c.gj[i] = 0.5 * (2.0 + u(rng));
    c.ei[i] = 0.4 * (2.0 + u(rng));
    for (int k = 0; k < 3; ++k) {
      c.g0[k][i] = 0.01 * u(rng);
      c.k0[k][i] = 0.2 * u(rng);
    }
    // Every 5th element has no relative rotation at all: the series branches at psi = 0.
    Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    const double angle = (i % 5 == 0) ? 0.0 : max_angle * 0.5 * (u(rng) + 1.0);
    const Eigen::Quaterniond step(Eigen::AngleAxisd(angle, axis.normalized()));
    const Eigen::Quaterniond mid = q * Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * angle, axis.normalized()));
    p += mid * Eigen::Vector3d(c.length[i] * (1.0 + 0.05 * u(rng)), 0.05 * u(rng), 0.05 * u(rng));
    q = q * step;
    // Random sign of the stored quaternion: q and -q are the same rotation.
    if (u(rng) < 0.0) q.coeffs() = -q.coeffs();
  }
  return c;
}

struct Results {
  std::vector<double> energy, force, tangent;
  explicit Results(int n) : energy(n), force(12 * n), tangent(144 * n) {}
  BeamElementOutput out(bool with_tangent) {
    return {energy.data(), force.data(), with_tangent ? tangent.data() : nullptr};
  }
};

/// Largest |a - b| over element e's entries of one component-major array, relative to the largest |a|.
double relative_difference(const std::vector<double>& a, const std::vector<double>& b, int components, int n, int e) {
  double diff = 0.0, scale = 0.0;
  for (int k = 0; k < components; ++k) {
    diff = std::max(diff, std::abs(a[k * n + e] - b[k * n + e]));
    scale = std::max(scale, std::abs(a[k * n + e]));
  }
  return scale > 0.0 ? diff / scale : diff;
}

/// The chain with element e's dofs perturbed by `delta` (12 values; spin vectors for rotations).
Chain perturbed(Chain c, int e, const double delta[12]) {
  c.set_p(e, c.p(e) + Eigen::Vector3d(delta[0], delta[1], delta[2]));
  c.set_p(e + 1, c.p(e + 1) + Eigen::Vector3d(delta[6], delta[7], delta[8]));
  auto spin = [](const double* d) {
    const Eigen::Vector3d v(d[0], d[1], d[2]);
    return v.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(v.norm(), v.normalized())) : Eigen::Quaterniond::Identity();
  };
  c.set_q(e, spin(delta + 3) * c.q(e));
  c.set_q(e + 1, spin(delta + 9) * c.q(e + 1));
  return c;
}

/// Scalar-reference forces and energies of a chain.
Results evaluate(const Chain& c) {
  Results r(c.elements);
  cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), r.out(false));
  return r;
}

/// Energy of element e with perturbed dofs.
double perturbed_energy(const Chain& c, int e, const double delta[12]) { return evaluate(perturbed(c, e, delta)).energy[e]; }

/// Force of element e with perturbed dofs.
std::vector<double> perturbed_force(const Chain& c, int e, const double delta[12]) {
  const Results r = evaluate(perturbed(c, e, delta));
  std::vector<double> f(12);
  for (int k = 0; k < 12; ++k) f[k] = r.force[k * c.elements + e];
  return f;
}

}  // namespace

TEST_CASE("SIMD beam kernel agrees with the scalar reference to 1e-12 on random configurations", "[kernels][beam]") {
  INFO("SIMD architecture " << cisim::kernels::simd_arch_name() << ", " << cisim::kernels::simd_lane_count() << " lanes");
  for (unsigned seed : {1u, 2u, 3u}) {
    // 37 elements: several full batches and a scalar tail for any width up to 8.
    const Chain c = random_chain(37, 2.5, seed);
    Results ref(c.elements), simd(c.elements);
    cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), ref.out(true));
    cisim::kernels::beam_elements_simd(c.elements, c.nodes(), c.sections(), simd.out(true));
    double worst_force = 0.0, worst_tangent = 0.0, worst_energy = 0.0;
    for (int e = 0; e < c.elements; ++e) {
      worst_force = std::max(worst_force, relative_difference(ref.force, simd.force, 12, c.elements, e));
      worst_tangent = std::max(worst_tangent, relative_difference(ref.tangent, simd.tangent, 144, c.elements, e));
      worst_energy = std::max(worst_energy, relative_difference(ref.energy, simd.energy, 1, c.elements, e));
    }
    INFO("seed " << seed << ": force " << worst_force << ", tangent " << worst_tangent << ", energy " << worst_energy);
    CHECK(worst_force < 1e-12);
    CHECK(worst_tangent < 1e-12);
    CHECK(worst_energy < 1e-12);
    // Forces-only path gives the same forces as the path with tangents.
    Results ref_f(c.elements);
    cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), ref_f.out(false));
    for (int e = 0; e < c.elements; ++e) CHECK(relative_difference(ref.force, ref_f.force, 12, c.elements, e) < 1e-14);
  }
}

TEST_CASE("Beam element force is the gradient of its energy under spin variations", "[kernels][beam]") {
  const Chain c = random_chain(12, 2.0, 7);
  Results r(c.elements);
  cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), r.out(false));
  const double h = 1e-6;
  double worst = 0.0;
  for (int e = 0; e < c.elements; ++e) {
    double scale = 0.0, diff = 0.0;
    for (int j = 0; j < 12; ++j) {
      double d[12] = {};
      d[j] = h;
      const double ep = perturbed_energy(c, e, d);
      d[j] = -h;
      const double em = perturbed_energy(c, e, d);
      const double fd = (ep - em) / (2 * h);
      diff = std::max(diff, std::abs(fd - r.force[j * c.elements + e]));
      scale = std::max(scale, std::abs(r.force[j * c.elements + e]));
    }
    worst = std::max(worst, diff / scale);
  }
  INFO("worst relative difference to central differences: " << worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("Beam element tangent is the derivative of its force", "[kernels][beam]") {
  const Chain c = random_chain(12, 2.0, 11);
  Results r(c.elements);
  cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), r.out(true));
  const double h = 1e-6;
  double worst = 0.0;
  for (int e = 0; e < c.elements; ++e) {
    double scale = 0.0, diff = 0.0;
    for (int j = 0; j < 12; ++j) {
      double d[12] = {};
      d[j] = h;
      const auto fp = perturbed_force(c, e, d);
      d[j] = -h;
      const auto fm = perturbed_force(c, e, d);
      for (int i = 0; i < 12; ++i) {
        const double fd = (fp[i] - fm[i]) / (2 * h);
        const double k = r.tangent[(12 * i + j) * c.elements + e];
        diff = std::max(diff, std::abs(fd - k));
        scale = std::max(scale, std::abs(k));
      }
    }
    worst = std::max(worst, diff / scale);
  }
  INFO("worst relative difference to central differences: " << worst);
  CHECK(worst < 1e-6);
}

TEST_CASE("Beam element force balances: zero net force and moment on each element", "[kernels][beam]") {
  const Chain c = random_chain(20, 2.5, 5);
  Results r(c.elements);
  cisim::kernels::beam_elements_simd(c.elements, c.nodes(), c.sections(), r.out(false));
  const int n = c.elements;
  for (int e = 0; e < n; ++e) {
    Eigen::Vector3d fa, ma, fb, mb;
    for (int k = 0; k < 3; ++k) {
      fa[k] = r.force[k * n + e];
      ma[k] = r.force[(3 + k) * n + e];
      fb[k] = r.force[(6 + k) * n + e];
      mb[k] = r.force[(9 + k) * n + e];
    }
    const double scale = fa.norm() + (ma.norm() + mb.norm()) / c.length[e];
    CHECK((fa + fb).norm() <= 1e-13 * scale);
    CHECK((c.p(e).cross(fa) + c.p(e + 1).cross(fb) + ma + mb).norm() <= 1e-12 * scale * (1.0 + c.p(e).norm()));
  }
}

TEST_CASE("Beam element energy is objective: a rigid motion changes no energy and rotates the forces", "[kernels][beam]") {
  Chain c = random_chain(15, 2.5, 9);
  Results r0(c.elements);
  cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), r0.out(true));
  const Eigen::Quaterniond rot(Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  const Eigen::Vector3d shift(3.0, -7.0, 11.0);
  for (int i = 0; i <= c.elements; ++i) {
    c.set_p(i, rot * c.p(i) + shift);
    c.set_q(i, rot * c.q(i));
  }
  Results r1(c.elements);
  cisim::kernels::beam_elements_scalar(c.elements, c.nodes(), c.sections(), r1.out(true));
  const int n = c.elements;
  const Eigen::Matrix3d R = rot.toRotationMatrix();
  for (int e = 0; e < n; ++e) {
    CHECK(r1.energy[e] == Approx(r0.energy[e]).epsilon(1e-11));
    for (int block = 0; block < 4; ++block) {
      Eigen::Vector3d f0, f1;
      for (int k = 0; k < 3; ++k) {
        f0[k] = r0.force[(3 * block + k) * n + e];
        f1[k] = r1.force[(3 * block + k) * n + e];
      }
      CHECK((R * f0 - f1).norm() <= 1e-11 * (1.0 + f0.norm()));
    }
  }
}

TEST_CASE("A chain built at its rest strains carries no force", "[kernels][beam]") {
  Chain c = random_chain(10, 1.5, 13);
  // Measure the strains of this configuration with the kernel's own strain function, store them
  // as the rest strains, and the force must vanish.
  using namespace cisim::kernels;
  for (int e = 0; e < c.elements; ++e) {
    const auto s = element_strains<double>({c.x[e], c.y[e], c.z[e]}, {c.x[e + 1], c.y[e + 1], c.z[e + 1]},
                                           {c.qw[e], c.qx[e], c.qy[e], c.qz[e]},
                                           {c.qw[e + 1], c.qx[e + 1], c.qy[e + 1], c.qz[e + 1]}, c.length[e]);
    c.g0[0][e] = s.force_strain.x - 1.0;
    c.g0[1][e] = s.force_strain.y;
    c.g0[2][e] = s.force_strain.z;
    c.k0[0][e] = s.curvature.x;
    c.k0[1][e] = s.curvature.y;
    c.k0[2][e] = s.curvature.z;
  }
  Results r(c.elements);
  cisim::kernels::beam_elements_simd(c.elements, c.nodes(), c.sections(), r.out(false));
  for (double f : r.force) CHECK(std::abs(f) < 1e-12);
}
