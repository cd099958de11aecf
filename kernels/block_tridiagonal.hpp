#pragma once
/// @file block_tridiagonal.hpp
/// @brief Block-tridiagonal linear systems with 6x6 blocks (the beam's tangent), factorised and
/// solved in O(n) by block LU without inter-block pivoting (block Thomas algorithm).
///
/// Block elimination without inter-block pivoting is stable for the beam's tangent: it is
/// symmetric positive definite for a stable equilibrium, up to the small skew part of the spin
/// linearisation. Each pivot block is factorised with partial pivoting.

#include <Eigen/Core>
#include <Eigen/LU>

#include <vector>

namespace cisim::kernels {

using Block6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// A block-tridiagonal matrix of n block rows: diagonal D_i, lower L_i = A(i+1, i), upper U_i = A(i, i+1).
struct BlockTridiagonal {
  std::vector<Block6> diagonal;  ///< n blocks
  std::vector<Block6> lower;     ///< n - 1 blocks
  std::vector<Block6> upper;     ///< n - 1 blocks

  /// Sizes the storage for n block rows and zeroes it.
  void resize_and_zero(int n);
  int block_rows() const { return static_cast<int>(diagonal.size()); }
};

/// Block LU factors; preallocated once, refactorised every Newton iteration without allocation.
struct BlockTridiagonalFactor {
  std::vector<Eigen::PartialPivLU<Block6>> pivot_lu;  ///< LU of the Schur complements S_i
  std::vector<Block6> upper_solved;                   ///< S_i^{-1} U_i
  std::vector<Block6> lower;                          ///< copy of L_i
  int block_rows = 0;
  bool ok = false;  ///< false when a pivot block was singular or not finite
  /// Reserves storage for n block rows.
  void reserve(int n);
};

/// Factorises A; returns false (and factor.ok = false) if a pivot block is singular.
bool factorize(const BlockTridiagonal& a, BlockTridiagonalFactor& factor);
/// Solves A x = b in place (b holds 6 n values, block row i at 6 i).
void solve_in_place(const BlockTridiagonalFactor& factor, double* b);
/// y = A x (for residual checks and tests).
void multiply(const BlockTridiagonal& a, const double* x, double* y);

}  // namespace cisim::kernels
