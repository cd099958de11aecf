#pragma once
/// @file block_tridiagonal_fixtures.hpp
/// @brief Block-tridiagonal matrices for kernel tests and benchmarks: a random diagonally
/// dominant one, and the dense matrix a block-tridiagonal one stands for.

#include "kernels/block_tridiagonal.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <random>

namespace cisim::test {

/// A random, non-symmetric, block-diagonally dominant matrix of n block rows (entries in [-1, 1],
/// 20 added on the diagonal).
inline kernels::BlockTridiagonal diagonally_dominant(int n, std::uint64_t seed = 42) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  kernels::BlockTridiagonal a;
  a.resize_and_zero(n);
  auto fill = [&](kernels::Block6& b) {
    for (int i = 0; i < 36; ++i) b.data()[i] = u(rng);
  };
  for (auto& b : a.diagonal) {
    fill(b);
    b += 20.0 * kernels::Block6::Identity();
  }
  for (auto& b : a.lower) fill(b);
  for (auto& b : a.upper) fill(b);
  return a;
}

/// The assembled dense matrix.
inline Eigen::MatrixXd dense(const kernels::BlockTridiagonal& a) {
  const int n = a.block_rows();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(6 * n, 6 * n);
  for (int i = 0; i < n; ++i) {
    m.block<6, 6>(6 * i, 6 * i) = a.diagonal[i];
    if (i + 1 < n) {
      m.block<6, 6>(6 * (i + 1), 6 * i) = a.lower[i];
      m.block<6, 6>(6 * i, 6 * (i + 1)) = a.upper[i];
    }
  }
  return m;
}

}  // namespace cisim::test
