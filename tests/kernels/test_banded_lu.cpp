// Tests of kernels/banded_lu against a dense solve of the same matrix (Eigen's PartialPivLU).
#include "kernels/banded_lu.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace {

/// A random banded n x n matrix with kl sub- and ku super-diagonals, weakly diagonal (pivoting
/// matters: some diagonals are smaller than their column's other entries), dense and banded.
struct Banded {
  Eigen::MatrixXd dense;
  std::vector<double> band;
};

Banded random_banded(int n, int kl, int ku, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Banded m{Eigen::MatrixXd::Zero(n, n),
           std::vector<double>(static_cast<std::size_t>(n) * cisim::kernels::banded_row_width(kl, ku), 0.0)};
  for (int r = 0; r < n; ++r)
    for (int c = std::max(0, r - kl); c <= std::min(n - 1, r + ku); ++c) {
      const double v = u(rng) + (r == c && r % 3 == 0 ? 2.0 : 0.0);
      m.dense(r, c) = v;
      m.band[cisim::kernels::banded_index(r, c, kl, ku)] = v;
    }
  return m;
}

}  // namespace

TEST_CASE("banded LU solves like a dense partial-pivoting LU of the same matrix", "[kernels][banded_lu]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int n : {1, 2, 7, 40, 300})
    for (auto [kl, ku] : {std::pair{0, 0}, std::pair{1, 1}, std::pair{3, 1}, std::pair{2, 9}, std::pair{20, 20}}) {
      Banded m = random_banded(n, kl, ku, rng);
      Eigen::VectorXd b(n);
      for (int i = 0; i < n; ++i) b[i] = u(rng);
      const Eigen::VectorXd expected = m.dense.partialPivLu().solve(b);
      std::vector<double> x(b.data(), b.data() + n);
      REQUIRE(cisim::kernels::solve_banded_in_place(m.band.data(), x.data(), n, kl, ku));
      const double error = (Eigen::Map<Eigen::VectorXd>(x.data(), n) - expected).norm() / expected.norm();
      INFO("n " << n << ", kl " << kl << ", ku " << ku);
      CHECK(error < 1e-11);
      worst = std::max(worst, error);
      // The backward error of the banded answer itself, against the untouched dense matrix: a
      // stable elimination leaves |A x - b| of the rounding of |A| |x| (random matrices of this
      // size can be ill-conditioned, so |A x - b| / |b| alone would judge the matrix, not the solve).
      const Eigen::Map<Eigen::VectorXd> xv(x.data(), n);
      const double backward = (m.dense * xv - b).norm() / (m.dense.norm() * xv.norm() + b.norm());
      CHECK(backward < 1e-13);
    }
  INFO("worst relative difference " << worst);
}

TEST_CASE("banded LU refuses a singular matrix and a NaN", "[kernels][banded_lu]") {
  const int n = 5, kl = 1, ku = 1;
  std::vector<double> band(static_cast<std::size_t>(n) * cisim::kernels::banded_row_width(kl, ku), 0.0);
  for (int r = 0; r < n; ++r) band[cisim::kernels::banded_index(r, r, kl, ku)] = 1.0;
  std::vector<double> b(n, 1.0);
  band[cisim::kernels::banded_index(2, 2, kl, ku)] = 0.0;  // a zero column: no pivot in reach
  CHECK_FALSE(cisim::kernels::solve_banded_in_place(band.data(), b.data(), n, kl, ku));
  for (int r = 0; r < n; ++r) band[cisim::kernels::banded_index(r, r, kl, ku)] = 1.0;
  band[cisim::kernels::banded_index(3, 3, kl, ku)] = std::nan("");
  CHECK_FALSE(cisim::kernels::solve_banded_in_place(band.data(), b.data(), n, kl, ku));
}

TEST_CASE("banded LU that stops at each row's last nonzero gives the full band's bits", "[kernels][banded_lu]") {
  // The contact Newton's matrices: a band as wide as the widest node, most rows ending well
  // inside it. Here each row keeps a random length of its band (the rest zero), and some rows
  // their whole band, so that pivoting swaps short rows with long ones and fill-in lengthens them.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared = 0;
  for (int n : {3, 40, 300})
    for (auto [kl, ku] : {std::pair{1, 1}, std::pair{4, 2}, std::pair{12, 12}, std::pair{30, 30}}) {
      Banded m = random_banded(n, kl, ku, rng);
      std::uniform_int_distribution<int> keep(0, kl + ku);
      for (int r = 0; r < n; ++r) {
        if (r % 5 == 0) continue;
        const int last = std::min(n - 1, r + keep(rng) - kl);
        for (int c = std::max({0, r - kl, last + 1}); c <= std::min(n - 1, r + ku); ++c)
          if (c != r) m.band[cisim::kernels::banded_index(r, c, kl, ku)] = 0.0;
      }
      std::vector<double> band = m.band, b(n), x(n), y(n);
      for (int i = 0; i < n; ++i) b[i] = u(rng);
      x = b;
      y = b;
      const bool solved = cisim::kernels::solve_banded_in_place(m.band.data(), x.data(), n, kl, ku);
      const bool reference = cisim::kernels::solve_banded_in_place_reference(band.data(), y.data(), n, kl, ku);
      INFO("n " << n << ", kl " << kl << ", ku " << ku);
      REQUIRE(solved == reference);
      if (!solved) continue;
      ++compared;
      for (int i = 0; i < n; ++i) CHECK(std::memcmp(&x[i], &y[i], sizeof(double)) == 0);
      CHECK(std::memcmp(m.band.data(), band.data(), band.size() * sizeof(double)) == 0);  // the factors too
    }
  CHECK(compared >= 10);
}
