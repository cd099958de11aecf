// Block-tridiagonal factor and solve against a dense LU of the same matrix.
#include "kernels/block_tridiagonal.hpp"

#include "tests/support/block_tridiagonal_fixtures.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <random>

using cisim::kernels::Block6;
using cisim::kernels::BlockTridiagonal;
using cisim::kernels::BlockTridiagonalFactor;

namespace {

using cisim::test::dense;
/// A random, non-symmetric, block-diagonally dominant matrix of n block rows.
BlockTridiagonal random_matrix(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_block = [&] {
    Block6 b;
    for (int i = 0; i < 36; ++i) b.data()[i] = u(rng);
    return b;
  };
  BlockTridiagonal a;
  a.resize_and_zero(n);
  for (int i = 0; i < n; ++i) a.diagonal[i] = random_block() + 20.0 * Block6::Identity();
  for (int i = 0; i + 1 < n; ++i) {
    a.lower[i] = random_block();
    a.upper[i] = random_block();
  }
  return a;
}

}  // namespace

TEST_CASE("Block-tridiagonal solve matches a dense LU solve", "[kernels][tridiagonal]") {
  for (int n : {1, 2, 3, 17, 64}) {
    const BlockTridiagonal a = random_matrix(n, 100 + n);
    std::mt19937_64 rng(n);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd b(6 * n);
    for (int i = 0; i < 6 * n; ++i) b[i] = u(rng);
    const Eigen::VectorXd x_dense = dense(a).partialPivLu().solve(b);
    BlockTridiagonalFactor f;
    REQUIRE(cisim::kernels::factorize(a, f));
    Eigen::VectorXd x = b;
    cisim::kernels::solve_in_place(f, x.data());
    INFO("n = " << n);
    CHECK((x - x_dense).norm() <= 1e-12 * x_dense.norm());
    Eigen::VectorXd ax(6 * n);
    cisim::kernels::multiply(a, x.data(), ax.data());
    CHECK((ax - b).norm() <= 1e-12 * b.norm());
  }
}

TEST_CASE("Block-tridiagonal factorisation reports a singular pivot", "[kernels][tridiagonal]") {
  BlockTridiagonal a = random_matrix(5, 3);
  a.diagonal[2].setZero();
  a.lower[1].setZero();
  a.upper[1].setZero();
  BlockTridiagonalFactor f;
  CHECK_FALSE(cisim::kernels::factorize(a, f));
  CHECK_FALSE(f.ok);
}

TEST_CASE("Block-tridiagonal factorisation refuses NaN", "[kernels][tridiagonal]") {
  BlockTridiagonal a = random_matrix(4, 5);
  a.diagonal[3](2, 2) = std::numeric_limits<double>::quiet_NaN();
  BlockTridiagonalFactor f;
  CHECK_FALSE(cisim::kernels::factorize(a, f));
}
