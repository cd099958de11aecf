/// @file coulomb_newton_banded.cpp
/// @brief Newton's step of the contact solver through W's structure: W = C K^-1 C^T with K the
/// beam's block-tridiagonal tangent, so J x = (A + B W) x = rhs is, with y = K^-1 C^T x,
///
///     K y - C^T x = 0,    B C y + A x = rhs,
///
/// a sparse system whose unknowns, taken node by node (a node's 6 dofs, then the rows of the
/// contacts on the element ending at it), lie in a band of about 12 plus twice a node's contact
/// rows. Its banded LU costs O(n) where the dense LU of the coupled rows costs O(rows^3).
/// Unit rows (open contacts: x_r = rhs_r / J_rr) are known first and move to the right-hand side.
#include "engine/contact/coulomb_detail.hpp"

#include "kernels/banded_lu.hpp"

#include <algorithm>
#include <cmath>

namespace cisim::contact::detail {
namespace {

/// Is row a of a contact's blocks a unit row (B's row zero, A's row zero off its diagonal)?
bool is_unit_row(const double* A, const double* B, int a, int k) {
  for (int q = 0; q < k; ++q)
    if (B[a * k + q] != 0.0 || (q != a && A[a * k + q] != 0.0)) return false;
  return true;
}

}  // namespace

BandedStep banded_newton_step(const ContactProblem& p, const double* l, const double* u, double shift, bool forced,
                              double* step, PgsWorkspace& ws) {
  const DelassusStructure* st = p.structure;
  if (!st || !st->stiffness) return BandedStep::declined;
  const kernels::BlockTridiagonal& K = *st->stiffness;
  const int n = K.block_rows(), m = p.contacts, k = p.rows_per_contact, rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  // Each contact's Jacobian blocks A, B (2 k^2 doubles), and J's diagonal for the shift's floor.
  ws.newton_blocks.resize(2 * static_cast<std::size_t>(k) * k * m);
  double largest = 0.0;
  for (int c = 0; c < m; ++c) {
    double* A = ws.newton_blocks.data() + 2L * k * k * c;
    double* B = A + k * k;
    jacobian_blocks(p, c, l, u, A, B);
    for (int a = 0; a < k; ++a) {
      double jaa = A[a * k + a];
      for (int q = 0; q < k; ++q) jaa += B[a * k + q] * w[static_cast<long>(k * c + q) * rows + k * c + a];
      largest = std::max(largest, std::abs(jaa));
    }
  }
  const double diagonal_shift = std::max(1e-13 * largest, shift);
  // Unknowns in node order: node j's 6 dofs at start[j], then the coupled rows of the contacts
  // anchored at j (those whose second node is j). A contact's anchor is node_b.
  ws.banded_anchor_start.resize(2 * static_cast<std::size_t>(n) + 1);
  int* start = ws.banded_anchor_start.data();
  int* cursor = start + n + 1;
  std::fill(start, start + n + 1, 0);
  ws.banded_position.resize(rows);
  int coupled = 0;
  for (int c = 0; c < m; ++c) {
    const double* A = ws.newton_blocks.data() + 2L * k * k * c;
    for (int a = 0; a < k; ++a) {
      const bool unit = is_unit_row(A, A + k * k, a, k);
      ws.banded_position[k * c + a] = unit ? -1 : 0;
      if (!unit) {
        ++start[st->node_b[c] + 1];
        ++coupled;
      }
    }
  }
  if (coupled == 0) return BandedStep::declined;  // the dense path's unit-row solve is exact and cheap
  // Prefix sums: start[j + 1] = start[j] + 6 + (node j's rows); the band's half-width from them.
  int half_width = 11;
  for (int j = 0; j < n; ++j) {
    const int own = start[j + 1];
    start[j + 1] = start[j] + 6 + own;
    cursor[j] = start[j] + 6;
  }
  for (int j = 0; j < n; ++j) {
    half_width = std::max(half_width, start[j + 1] - start[j] + 5);       // K's blocks j, j + 1
    if (j > 0) half_width = std::max(half_width, start[j + 1] - 1 - start[j - 1]);  // rows at j on node j - 1
  }
  const int N = start[n], kl = half_width, ku = half_width;
  if (!forced) {  // the cheaper: banded N 2 kl^2 against dense (2/3) coupled^3 multiply-adds
    const double banded_cost = 2.0 * N * static_cast<double>(kl) * kl;
    const double dense_cost = (2.0 / 3.0) * static_cast<double>(coupled) * coupled * coupled;
    if (banded_cost >= dense_cost) return BandedStep::declined;
  }
  for (int c = 0; c < m; ++c)
    for (int a = 0; a < k; ++a)
      if (ws.banded_position[k * c + a] == 0) ws.banded_position[k * c + a] = cursor[st->node_b[c]]++;
  const int width = kernels::banded_row_width(kl, ku);
  ws.banded_matrix.assign(static_cast<std::size_t>(N) * width, 0.0);
  ws.banded_rhs.assign(N, 0.0);
  double* M = ws.banded_matrix.data();
  double* rhs = ws.banded_rhs.data();
  auto at = [&](int r, int c) -> double& { return M[kernels::banded_index(r, c, kl, ku)]; };
  // K, block by block.
  for (int j = 0; j < n; ++j)
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) {
        at(start[j] + a, start[j] + b) = K.diagonal[j](a, b);
        if (j + 1 < n) {
          at(start[j] + a, start[j + 1] + b) = K.upper[j](a, b);
          at(start[j + 1] + a, start[j] + b) = K.lower[j](a, b);
        }
      }
  // The unit rows first: known, they go to the right-hand sides.
  for (int r = 0; r < rows; ++r)
    if (ws.banded_position[r] < 0) {
      const int c = r / k, a = r % k;
      step[r] /= ws.newton_blocks[2L * k * k * c + a * k + a] + diagonal_shift;
    }
  for (int c = 0; c < m; ++c) {
    const double* A = ws.newton_blocks.data() + 2L * k * k * c;
    const double* B = A + k * k;
    const double* frame = st->frames.data() + 9L * c;  // rows n, t1, t2 (k == 1: n only)
    const int nodes[2] = {st->node_a[c], st->node_b[c]};
    const double weights[2] = {st->weight_a[c], st->weight_b[c]};
    for (int q = 0; q < k; ++q) {  // -C^T x in K's rows (or C^T x on the right, x known)
      const int pq = ws.banded_position[k * c + q];
      for (int e = 0; e < 2; ++e) {
        if (nodes[e] < 0 || weights[e] == 0.0) continue;
        for (int d = 0; d < 3; ++d) {
          const double g = weights[e] * frame[3 * q + d];
          if (pq >= 0) at(start[nodes[e]] + d, pq) -= g;
          else rhs[start[nodes[e]] + d] += g * step[k * c + q];
        }
      }
    }
    for (int a = 0; a < k; ++a) {  // B C y + A x = rhs in the coupled rows
      const int pa = ws.banded_position[k * c + a];
      if (pa < 0) continue;
      double value = step[k * c + a];
      for (int e = 0; e < 2; ++e) {
        if (nodes[e] < 0 || weights[e] == 0.0) continue;
        for (int d = 0; d < 3; ++d) {
          double bc = 0.0;
          for (int q = 0; q < k; ++q) bc += B[a * k + q] * frame[3 * q + d];
          at(pa, start[nodes[e]] + d) += weights[e] * bc;
        }
      }
      for (int q = 0; q < k; ++q) {
        const int pq = ws.banded_position[k * c + q];
        const double aq = A[a * k + q] + (q == a ? diagonal_shift : 0.0);
        if (pq >= 0) at(pa, pq) += aq;
        else value -= A[a * k + q] * step[k * c + q];
      }
      rhs[pa] = value;
    }
  }
  if (!kernels::solve_banded_in_place(M, rhs, N, kl, ku)) return BandedStep::singular;
  for (int r = 0; r < rows; ++r)
    if (ws.banded_position[r] >= 0) step[r] = rhs[ws.banded_position[r]];
  return BandedStep::solved;
}

}  // namespace cisim::contact::detail
