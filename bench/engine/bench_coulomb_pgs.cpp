// Coulomb PGS: time per solve against the contact count, cold (zero) against warm (last step's
// forces) start, with friction (3 rows per contact) and without (1 row), on W = H K^-1 H^T of a
// beam-like chain.
#include "engine/contact/coulomb_pgs.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using cisim::contact::ContactStatus;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One contact per node of a chain of m 6-dof nodes clamped at the base, with the normal turning
/// about the chain axis from node to node: W = H K^-1 H^T densely, and this step's and the
/// previous step's b.
struct ChainContacts {
  int contacts = 0;
  int rows_per_contact = 3;
  RowMatrix w;
  std::vector<double> b, b_previous, mu;

  ChainContacts(int m, bool friction) : contacts(m), rows_per_contact(friction ? 3 : 1) {
    // Element stiffness of a slender beam segment (N/mm, N mm/rad): axial, shears, torsion,
    // bendings, with shear-bending coupling; a weak foundation stands for the surrounding support.
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
    a.diagonal() << 100.0, 10.0, 10.0, 1.0, 5.0, 5.0;
    a(1, 5) = a(5, 1) = 3.0;
    a(2, 4) = a(4, 2) = -3.0;
    const int dofs = 6 * m;
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(dofs, dofs);
    for (int i = 0; i < m; ++i) {
      // Node i joins the base (i = 0) or node i-1 through one element; node m-1 is the free tip.
      k.block<6, 6>(6 * i, 6 * i) += a + 0.01 * Eigen::Matrix<double, 6, 6>::Identity();
      if (i + 1 < m) {
        k.block<6, 6>(6 * i, 6 * i) += a;
        k.block<6, 6>(6 * i, 6 * (i + 1)) -= a;
        k.block<6, 6>(6 * (i + 1), 6 * i) -= a;
      }
    }
    const int k_rows = rows_per_contact;
    Eigen::MatrixXd ht = Eigen::MatrixXd::Zero(dofs, k_rows * m);
    for (int c = 0; c < m; ++c) {
      const double theta = 0.3 * c;
      const Eigen::Vector3d n(0.0, std::cos(theta), std::sin(theta));
      const Eigen::Vector3d t1 = Eigen::Vector3d::UnitX();
      const Eigen::Vector3d t2 = n.cross(t1);
      ht.block<3, 1>(6 * c, k_rows * c) = n;
      if (friction) {
        ht.block<3, 1>(6 * c, k_rows * c + 1) = t1;
        ht.block<3, 1>(6 * c, k_rows * c + 2) = t2;
      }
    }
    w = ht.transpose() * k.llt().solve(ht);
    // Symmetric to the bit, so that W serves as its own transpose for the column updates.
    w = (0.5 * (w + w.transpose())).eval();
    // About half the contacts pressed by up to 20 um; a push increment slides them along the axis.
    for (int c = 0; c < m; ++c) {
      const double gap_mm = -0.02 * std::sin(1.7 * c + 0.5);
      const double push_mm = 0.005;
      b.push_back(gap_mm);
      b_previous.push_back(gap_mm + 0.001 * std::cos(0.9 * c));
      if (friction) {
        b.insert(b.end(), {push_mm, 0.001 * std::sin(0.4 * c)});
        b_previous.insert(b_previous.end(), {push_mm, 0.001 * std::sin(0.4 * c + 0.1)});
      }
      mu.push_back(friction ? 0.3 : 0.0);
    }
  }
  /// The problem for these free displacements; with_columns: W passed as its own transpose.
  cisim::contact::ContactProblem problem(const std::vector<double>& free_mm, bool with_columns = true) const {
    const std::span<const double> w_span{w.data(), static_cast<std::size_t>(w.size())};
    return {contacts, rows_per_contact, w_span, free_mm, mu, with_columns ? w_span : std::span<const double>{}};
  }
};

template <bool Friction, bool Warm, bool Columns = true>
void BM_CoulombPgs(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const ChainContacts chain(m, Friction);
  const auto problem = chain.problem(chain.b, Columns);
  cisim::contact::PgsOptions options;
  options.tolerance = 1e-8;
  options.max_iterations = 10000;
  cisim::contact::PgsWorkspace workspace;
  workspace.reserve(m, chain.rows_per_contact);
  std::vector<double> force(problem.rows(), 0.0), warm(problem.rows(), 0.0);
  std::vector<ContactStatus> status(m);
  if (Warm) {
    // Last step's solution, as the caller would pass it.
    const auto previous = cisim::contact::solve_contact_pgs(chain.problem(chain.b_previous), options, warm, status,
                                                            workspace);
    if (!previous.converged) state.SkipWithError("previous step did not converge");
  }
  cisim::contact::PgsReport report;
  for (auto _ : state) {
    std::copy(warm.begin(), warm.end(), force.begin());
    report = cisim::contact::solve_contact_pgs(problem, options, force, status, workspace);
    benchmark::DoNotOptimize(force.data());
    benchmark::ClobberMemory();
  }
  if (!report.converged) state.SkipWithError("did not converge");
  state.SetItemsProcessed(state.iterations() * m);
  state.counters["iterations"] = report.iterations;
  state.counters["pressed"] = report.stick + report.slip;
  state.counters["slip"] = report.slip;
  state.counters["residual"] = report.residual;
}

}  // namespace

BENCHMARK(BM_CoulombPgs<true, false>)->Name("CoulombPgs/friction/cold")->Arg(1)->Arg(10)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK(BM_CoulombPgs<true, true>)->Name("CoulombPgs/friction/warm")->Arg(1)->Arg(10)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK(BM_CoulombPgs<true, false, false>)->Name("CoulombPgs/friction/cold_strided")->Arg(1)->Arg(10)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK(BM_CoulombPgs<false, false>)->Name("CoulombPgs/frictionless/cold")->Arg(1)->Arg(10)->Arg(50)->Arg(100)->Arg(200);
BENCHMARK(BM_CoulombPgs<false, true>)->Name("CoulombPgs/frictionless/warm")->Arg(1)->Arg(10)->Arg(50)->Arg(100)->Arg(200);
