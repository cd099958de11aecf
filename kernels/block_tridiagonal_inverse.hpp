#pragma once
/// @file block_tridiagonal_inverse.hpp
/// @brief Selected blocks of the inverse of a block-tridiagonal matrix, from its block LU factor,
/// without forming the inverse and without one solve per column.
///
/// The inverse G = A^{-1} of a block-tridiagonal matrix is block-semiseparable. With the code's
/// conventions (A(i,i) = D_i, A(i+1,i) = L_i, A(i,i+1) = U_i, Schur complements S_i) and
///   X_i = S_i^{-1} U_i   (BlockTridiagonalFactor::upper_solved),   Y_i = L_i S_i^{-1},
/// the factorisation A = (I + sub Y) diag(S) (I + super X) gives
///   G(n-1,n-1) = S_{n-1}^{-1},            G(i,i) = S_i^{-1} + X_i G(i+1,i+1) Y_i,
///   G(i,j) = -X_i G(i+1,j)   for i < j,   G(i,j) = -G(i,j+1) Y_j   for i > j,
/// so G(i,j) = (-X_i)...(-X_{j-1}) G(j,j) above the diagonal and G(i,i) (-Y_{i-1})...(-Y_j) below.
/// For k selected block rows spanning [r_0, r_{k-1}] this costs O(n) 6x6 products (one backward
/// sweep from row n-1 down to r_0) plus O(k^2) 6x6-by-6x3 products, which is what the Delassus
/// operator W = H K^{-1} H^T of translational contacts needs.

#include "kernels/block_tridiagonal.hpp"

#include <span>
#include <vector>

namespace cisim::kernels {

/// Scratch storage for translational_inverse_blocks(); no allocation once reserved.
struct InverseBlocksWorkspace {
  std::vector<Block6> diagonal;     ///< G(r_a, r_a) for each selected row a
  std::vector<Block6> chain_upper;  ///< (-X_{r_a}) ... (-X_{r_{a+1}-1}) for a = 0..k-2
  std::vector<Block6> chain_lower_transposed;  ///< ((-Y_{r_{a+1}-1}) ... (-Y_{r_a}))^T for a = 0..k-2
  /// Sizes the storage for up to max_selected selected block rows.
  void reserve(int max_selected);
  /// The number of selected rows the storage holds without reallocating.
  int capacity() const { return static_cast<int>(diagonal.size()); }
};

/// The translational 3x3 blocks (rows/cols 0..2 of each 6x6 block) of A^{-1} between every pair of
/// the k selected block rows (sorted ascending, unique, in [0, n)): out[(a * k + b) * 9 + 3 * r + c]
/// = G(rows[a], rows[b])(r, c). out holds 9 k^2 values; f must be a successful factorisation.
void translational_inverse_blocks(const BlockTridiagonalFactor& f, std::span<const int> rows, InverseBlocksWorkspace& ws,
                                  double* out);

}  // namespace cisim::kernels
