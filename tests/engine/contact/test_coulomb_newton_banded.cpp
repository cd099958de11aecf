// The contact Newton's banded step (coulomb_newton_banded.cpp): a problem that carries W's
// structure, W = C K^-1 C^T of a chain of 6-dof nodes, is solved to the same forces as with the
// dense LU, and one too large for the dense LU is solved by Newton alone.
#include "engine/contact/coulomb_pgs.hpp"

#include "kernels/block_tridiagonal.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <vector>

namespace {

using cisim::contact::ContactProblem;
using cisim::contact::ContactStatus;
using cisim::contact::PgsOptions;
using cisim::contact::PgsWorkspace;

/// A chain of n free nodes (a beam-like SPD block-tridiagonal K, N/mm), `per_element` contacts on
/// each element at random points, gaps of +-20 um, normals within about 30 deg of +y (a wall
/// along the chain): W = C K^-1 C^T and its structure.
struct ChainProblem {
  int contacts = 0, k = 3;
  cisim::kernels::BlockTridiagonal stiffness;
  std::vector<int> node_a, node_b;
  std::vector<double> weight_a, weight_b, frames, w, b, mu;
  cisim::contact::DelassusStructure structure;

  ContactProblem view(bool with_structure) const {
    ContactProblem p{contacts, k, w, b, mu};
    if (with_structure) p.structure = &structure;
    return p;
  }
};

ChainProblem chain_problem(int n, int per_element, int k, double mu, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  ChainProblem p;
  p.k = k;
  Eigen::Matrix<double, 6, 6> r;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) r(i, j) = u(rng);
  const cisim::kernels::Block6 spring = 50.0 * (r * r.transpose() + 6.0 * cisim::kernels::Block6::Identity());
  p.stiffness.resize_and_zero(n);
  for (int j = 0; j < n; ++j) {  // springs from the clamp to node 0 and between neighbours
    p.stiffness.diagonal[j] += spring;
    if (j + 1 < n) {
      p.stiffness.diagonal[j + 1] += spring;
      p.stiffness.upper[j] -= spring;
      p.stiffness.lower[j] -= spring;
    }
  }
  p.contacts = n * per_element;
  const int rows = p.contacts * k;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(rows, 6 * n);
  for (int e = 0; e < n; ++e)
    for (int q = 0; q < per_element; ++q) {
      const int c = e * per_element + q;
      const double xi = unit(rng);
      Eigen::Vector3d normal(0.5 * u(rng), 1.0, 0.5 * u(rng));
      normal.normalize();
      const Eigen::Vector3d t1 = normal.unitOrthogonal(), t2 = normal.cross(t1);
      p.node_a.push_back(e - 1);  // element e runs from free node e - 1 (the clamp for e = 0) to e
      p.node_b.push_back(e);
      p.weight_a.push_back(1.0 - xi);
      p.weight_b.push_back(xi);
      for (const Eigen::Vector3d* v : {static_cast<const Eigen::Vector3d*>(&normal), &t1, &t2})
        for (int d = 0; d < 3; ++d) p.frames.push_back((*v)[d]);
      for (int a = 0; a < k; ++a)
        for (int d = 0; d < 3; ++d) {
          const double f = p.frames[9 * c + 3 * a + d];
          if (e > 0) C(k * c + a, 6 * (e - 1) + d) += (1.0 - xi) * f;
          C(k * c + a, 6 * e + d) += xi * f;
        }
      for (int a = 0; a < k; ++a) p.b.push_back(a == 0 ? 0.02 * u(rng) : 0.01 * u(rng));
      p.mu.push_back(mu);
    }
  cisim::kernels::BlockTridiagonalFactor factor;
  REQUIRE(cisim::kernels::factorize(p.stiffness, factor));
  Eigen::MatrixXd X = C.transpose();  // K^-1 C^T, column by column
  for (int col = 0; col < rows; ++col) cisim::kernels::solve_in_place(factor, X.col(col).data());
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> W = C * X;
  p.w.assign(W.data(), W.data() + W.size());
  p.structure = {&p.stiffness, p.node_a, p.node_b, p.weight_a, p.weight_b, p.frames};
  return p;
}

struct Solved {
  std::vector<double> force;
  cisim::contact::PgsReport report;
};

Solved solve(const ContactProblem& problem, const PgsOptions& options) {
  Solved s{std::vector<double>(problem.rows(), 0.0), {}};
  std::vector<ContactStatus> status(problem.contacts);
  PgsWorkspace ws;
  s.report = cisim::contact::solve_contact_pgs(problem, options, s.force, status, ws);
  return s;
}

}  // namespace

TEST_CASE("Newton through W's structure finds the dense Newton's forces", "[contact][newton][banded]") {
  PgsOptions newton_only;
  newton_only.tolerance = 1e-10;
  newton_only.max_iterations = 0;  // Newton's answer or nothing
  for (auto [k, mu] : {std::pair{1, 0.0}, std::pair{3, 0.1}}) {
    // 120 rows at k = 3: the dense LU is taken without the structure, the banded step with it
    // wherever it costs less (everywhere here: 30 nodes, band about 20).
    const ChainProblem p = chain_problem(20, 2, k, mu, 5);
    const Solved dense = solve(p.view(false), newton_only);
    const Solved banded = solve(p.view(true), newton_only);
    INFO("k " << k << ", mu " << mu);
    REQUIRE(dense.report.converged);
    REQUIRE(banded.report.converged);
    // Frictionless and at low friction the solution is unique: the same forces to the tolerance.
    double largest = 0.0, diff = 0.0;
    for (std::size_t r = 0; r < dense.force.size(); ++r) {
      largest = std::max(largest, std::abs(dense.force[r]));
      diff = std::max(diff, std::abs(dense.force[r] - banded.force[r]));
    }
    CHECK(largest > 0.0);
    CHECK(diff <= 1e-8 * largest);
  }
}

TEST_CASE("Newton through W's structure solves 1200 rows, past the dense LU's reach", "[contact][newton][banded]") {
  // 200 nodes, 2 frictional contacts an element: 1200 rows. Without the structure Newton is not
  // run (over newton_late_max_rows = 600) and the sweeps alone must do it.
  const ChainProblem p = chain_problem(200, 2, 3, 0.3, 9);
  PgsOptions options;
  options.tolerance = 1e-8;
  const Solved banded = solve(p.view(true), options);
  CHECK(banded.report.converged);
  CHECK(banded.report.newton_iterations > 0);
  CHECK(banded.report.iterations == 0);  // no sweep was needed
  std::vector<double> u(p.view(true).rows());
  const auto inv = cisim::contact::evaluate_contact_invariants(p.view(true), banded.force, u);
  CHECK(inv.max_penetration_mm <= 1e-9);
  CHECK(inv.max_negative_force_N == 0.0);
  CHECK(inv.max_cone_violation_N <= 1e-12);
  CHECK(inv.stick + inv.slip > 0);
  INFO(inv.separated << " open, " << inv.stick << " stick, " << inv.slip << " slip; Newton "
                     << banded.report.newton_iterations << " iterations");
  const Solved sweeps = solve(p.view(false), options);
  CHECK(sweeps.report.newton_iterations == 0);
}
