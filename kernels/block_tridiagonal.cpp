#include "kernels/block_tridiagonal.hpp"

#include <cmath>

namespace cisim::kernels {

void BlockTridiagonal::resize_and_zero(int n) {
  diagonal.assign(n, Block6::Zero());
  lower.assign(n > 0 ? n - 1 : 0, Block6::Zero());
  upper.assign(n > 0 ? n - 1 : 0, Block6::Zero());
}

void BlockTridiagonalFactor::reserve(int n) {
  pivot_lu.resize(n, Eigen::PartialPivLU<Block6>(Block6::Identity()));
  upper_solved.resize(n > 0 ? n - 1 : 0);
  lower.resize(n > 0 ? n - 1 : 0);
}

namespace {
/// A pivot block is unusable if its LU has a zero or non-finite pivot relative to its size.
bool pivot_is_regular(const Eigen::PartialPivLU<Block6>& lu, const Block6& block) {
  const double scale = block.cwiseAbs().maxCoeff();
  if (!std::isfinite(scale) || scale == 0.0) return false;
  const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
  return std::isfinite(pivots.sum()) && pivots.minCoeff() > 1e-14 * scale;
}
}  // namespace

bool factorize(const BlockTridiagonal& a, BlockTridiagonalFactor& f) {
  const int n = a.block_rows();
  if (static_cast<int>(f.pivot_lu.size()) < n) f.reserve(n);
  f.block_rows = n;
  f.ok = false;
  Block6 schur = n > 0 ? a.diagonal[0] : Block6::Zero();
  for (int i = 0; i < n; ++i) {
    if (i > 0) schur.noalias() = a.diagonal[i] - a.lower[i - 1] * f.upper_solved[i - 1];
    f.pivot_lu[i].compute(schur);
    if (!pivot_is_regular(f.pivot_lu[i], schur)) return false;
    if (i + 1 < n) {
      // Column by column: Eigen's matrix right-hand side takes a blocked path, slow at 6x6.
      for (int c = 0; c < 6; ++c) f.upper_solved[i].col(c) = f.pivot_lu[i].solve(a.upper[i].col(c));
      f.lower[i] = a.lower[i];
    }
  }
  f.ok = true;
  return true;
}

void solve_in_place(const BlockTridiagonalFactor& f, double* b) {
  const int n = f.block_rows;
  // Forward: y_i = S_i^{-1} (b_i - L_{i-1} y_{i-1}).
  for (int i = 0; i < n; ++i) {
    Eigen::Map<Vector6> bi(b + 6 * i);
    if (i > 0) bi.noalias() -= f.lower[i - 1] * Eigen::Map<const Vector6>(b + 6 * (i - 1));
    bi = f.pivot_lu[i].solve(Vector6(bi));
  }
  // Backward: x_i = y_i - (S_i^{-1} U_i) x_{i+1}.
  for (int i = n - 2; i >= 0; --i) {
    Eigen::Map<Vector6>(b + 6 * i).noalias() -= f.upper_solved[i] * Eigen::Map<const Vector6>(b + 6 * (i + 1));
  }
}

void multiply(const BlockTridiagonal& a, const double* x, double* y) {
  const int n = a.block_rows();
  for (int i = 0; i < n; ++i) {
    Eigen::Map<Vector6> yi(y + 6 * i);
    yi.noalias() = a.diagonal[i] * Eigen::Map<const Vector6>(x + 6 * i);
    if (i > 0) yi.noalias() += a.lower[i - 1] * Eigen::Map<const Vector6>(x + 6 * (i - 1));
    if (i + 1 < n) yi.noalias() += a.upper[i] * Eigen::Map<const Vector6>(x + 6 * (i + 1));
  }
}

}  // namespace cisim::kernels
