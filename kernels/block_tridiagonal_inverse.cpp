#include "kernels/block_tridiagonal_inverse.hpp"

#include <cassert>

namespace cisim::kernels {

namespace {

using Slab63 = Eigen::Matrix<double, 6, 3>;
using Block3RowMajor = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// S_i^{-1} from its LU, column by column (Eigen's matrix right-hand side is slow at 6x6).
void pivot_inverse(const Eigen::PartialPivLU<Block6>& lu, Block6& inverse) {
  for (int c = 0; c < 6; ++c) inverse.col(c) = lu.solve(Vector6::Unit(c));
}

/// Whether rows is sorted strictly ascending within [0, n).
[[maybe_unused]] bool rows_are_valid(std::span<const int> rows, int n) {
  for (std::size_t a = 0; a < rows.size(); ++a) {
    if (rows[a] < 0 || rows[a] >= n || (a > 0 && rows[a] <= rows[a - 1])) return false;
  }
  return true;
}

/// Backward sweep from row n-1 to rows[0]: the diagonal blocks G(r_a, r_a) and the chain products
/// between consecutive selected rows, into ws.
void sweep_diagonal_and_chains(const BlockTridiagonalFactor& f, std::span<const int> rows, InverseBlocksWorkspace& ws) {
  const int n = f.block_rows;
  int a = static_cast<int>(rows.size()) - 1;  // the next selected row at or below the sweep
  Block6 g;         // G(i, i), carried down the sweep
  Block6 s_inv;     // S_i^{-1}
  Block6 y;         // Y_i = L_i S_i^{-1}
  Block6 g_y;       // G(i+1, i+1) Y_i
  bool segment_open = false;  // a chain between rows[a] and rows[a+1] is being accumulated
  for (int i = n - 1; i >= rows[0]; --i) {
    pivot_inverse(f.pivot_lu[i], s_inv);
    if (i == n - 1) {
      g = s_inv;
    } else {
      y.noalias() = f.lower[i] * s_inv;
      g_y.noalias() = g * y;
      g = s_inv;
      g.noalias() += f.upper_solved[i] * g_y;
      // Segment a spans [rows[a], rows[a+1]): prepend X_i, append Y_i; signs are applied on closing.
      if (segment_open) {
        ws.chain_upper[a] = f.upper_solved[i] * ws.chain_upper[a];
        ws.chain_lower_transposed[a] = y.transpose() * ws.chain_lower_transposed[a];
      } else if (a + 1 < static_cast<int>(rows.size())) {
        ws.chain_upper[a] = f.upper_solved[i];
        ws.chain_lower_transposed[a] = y.transpose();
        segment_open = true;
      }
    }
    if (i == rows[a]) {
      if (segment_open && ((rows[a + 1] - rows[a]) % 2 == 1)) {
        // A chain of odd length carries one net minus sign: G(i,j) = -X_i G(i+1,j).
        ws.chain_upper[a] = -ws.chain_upper[a];
        ws.chain_lower_transposed[a] = -ws.chain_lower_transposed[a];
      }
      ws.diagonal[a] = g;
      segment_open = false;
      --a;
      if (a < 0) break;
    }
  }
}

}  // namespace

void InverseBlocksWorkspace::reserve(int max_selected) {
  diagonal.resize(max_selected);
  chain_upper.resize(max_selected);
  chain_lower_transposed.resize(max_selected);
}

void translational_inverse_blocks(const BlockTridiagonalFactor& f, std::span<const int> rows, InverseBlocksWorkspace& ws,
                                  double* out) {
  const int k = static_cast<int>(rows.size());
  if (k == 0) return;
  assert(f.ok && rows_are_valid(rows, f.block_rows));
  if (ws.capacity() < k) ws.reserve(k);
  sweep_diagonal_and_chains(f, rows, ws);

  auto out_block = [&](int a, int b) { return Eigen::Map<Block3RowMajor>(out + 9 * (a * k + b)); };
  // On and above the diagonal: G(r_a, r_b)[:, 0:3] = chain_upper[a] G(r_{a+1}, r_b)[:, 0:3].
  Slab63 column;
  for (int b = 0; b < k; ++b) {
    column = ws.diagonal[b].leftCols<3>();
    out_block(b, b) = column.topRows<3>();
    for (int a = b - 1; a >= 0; --a) {
      column = ws.chain_upper[a] * column;
      out_block(a, b) = column.topRows<3>();
    }
  }
  // Below the diagonal: G(r_a, r_b)[0:3, :] = G(r_a, r_{b+1})[0:3, :] chain_lower[b], carried
  // transposed so that it is the same 6x6 by 6x3 product as above (a 3x6 left operand is slower).
  for (int a = 1; a < k; ++a) {
    column = ws.diagonal[a].topRows<3>().transpose();
    for (int b = a - 1; b >= 0; --b) {
      column = ws.chain_lower_transposed[b] * column;
      out_block(a, b) = column.topRows<3>().transpose();
    }
  }
}

}  // namespace cisim::kernels
