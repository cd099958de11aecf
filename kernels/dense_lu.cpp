#include "kernels/dense_lu.hpp"

#include <cmath>
#include <utility>

// The row updates are 97 % of the work and vectorise; at the contact set's sizes (60-180 rows)
// the SSE2 loop runs at that unit's peak, so wider units are the only way to go faster. The
// loader picks the widest clone the CPU has.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CISIM_WIDEST_CLONES [[gnu::target_clones("avx512f", "avx2", "default")]]
#else
#define CISIM_WIDEST_CLONES
#endif

namespace cisim::kernels {

namespace {

/// Gaussian elimination with partial pivoting, then back substitution. Inlined into each ISA's
/// clone below: every entry gets the same multiplications and subtractions in the same order
/// whatever the vector width, and no contraction into FMA (-ffp-contract=off), so every clone
/// gives the same bits.
[[gnu::always_inline]] inline bool eliminate_and_solve(double* a, double* b, int n) {
  for (int col = 0; col < n; ++col) {
    int pivot = col;
    for (int r = col + 1; r < n; ++r)
      if (std::abs(a[static_cast<long>(r) * n + col]) > std::abs(a[static_cast<long>(pivot) * n + col])) pivot = r;
    const double p = a[static_cast<long>(pivot) * n + col];
    if (!(std::abs(p) > 0.0) || !std::isfinite(p)) return false;
    if (pivot != col) {
      for (int j = 0; j < n; ++j) std::swap(a[static_cast<long>(pivot) * n + j], a[static_cast<long>(col) * n + j]);
      std::swap(b[pivot], b[col]);
    }
    for (int r = col + 1; r < n; ++r) {
      const double f = a[static_cast<long>(r) * n + col] / p;
      if (f == 0.0) continue;
      for (int j = col; j < n; ++j) a[static_cast<long>(r) * n + j] -= f * a[static_cast<long>(col) * n + j];
      b[r] -= f * b[col];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double v = b[r];
    for (int j = r + 1; j < n; ++j) v -= a[static_cast<long>(r) * n + j] * b[j];
    b[r] = v / a[static_cast<long>(r) * n + r];
  }
  return true;
}

}  // namespace

CISIM_WIDEST_CLONES
bool solve_dense_in_place(double* a, double* b, int n) { return eliminate_and_solve(a, b, n); }

bool solve_dense_in_place_reference(double* a, double* b, int n) { return eliminate_and_solve(a, b, n); }

namespace {

/// Is row r a unit row but for its diagonal (every other entry exactly zero)? Checked in chunks
/// that vectorise, leaving at the first chunk with a non-zero: a coupled row ends in its first
/// chunk, and a unit row is read once at the vector unit's width, not entry by entry.
[[gnu::always_inline]] inline bool is_unit_row(const double* row, int r, int n) {
  constexpr int kChunk = 32;
  for (int begin = 0; begin < n; begin += kChunk) {
    const int end = begin + kChunk < n ? begin + kChunk : n;
    int nonzero = 0;
    for (int j = begin; j < end; ++j) nonzero += row[j] != 0.0;
    if (r >= begin && r < end) nonzero -= row[r] != 0.0;
    if (nonzero > 0) return false;
  }
  return true;
}

/// solve_dense_without_unit_rows' work, inlined into each clone like eliminate_and_solve.
[[gnu::always_inline]] inline bool solve_without_unit_rows(double* a, double* b, int n, int* coupled) {
  int k = 0;
  for (int r = 0; r < n; ++r) {
    const bool unit = is_unit_row(a + static_cast<long>(r) * n, r, n);
    const double* row = a + static_cast<long>(r) * n;
    if (unit) {
      if (!(std::abs(row[r]) > 0.0)) return false;
      b[r] /= row[r];
    } else {
      coupled[k++] = r;
    }
  }
  if (k == n) return eliminate_and_solve(a, b, n);
  // The decoupled unknowns move to the right-hand side: b_e -= a_er x_r (a unit row's x is known).
  // Column by column in ascending order, over the runs of decoupled columns between coupled ones.
  for (int e = 0; e < k; ++e) {
    const double* row = a + static_cast<long>(coupled[e]) * n;
    double v = b[coupled[e]];
    for (int q = 0, begin = 0; q <= k; ++q) {
      const int end = q < k ? coupled[q] : n;
      for (int j = begin; j < end; ++j) v -= row[j] * b[j];
      begin = end + 1;
    }
    b[coupled[e]] = v;
  }
  // Compact the coupled block into a's first k x k entries (row-major, stride k). Each entry moves
  // to an index no larger than its own, and rows are visited in order: nothing is overwritten
  // before it is read.
  for (int e = 0; e < k; ++e)
    for (int q = 0; q < k; ++q) a[static_cast<long>(e) * k + q] = a[static_cast<long>(coupled[e]) * n + coupled[q]];
  // The reduced right-hand side, in a's unused tail (k < n, so k^2 + k <= n^2).
  double* rhs = a + static_cast<long>(k) * k;
  for (int e = 0; e < k; ++e) rhs[e] = b[coupled[e]];
  if (!eliminate_and_solve(a, rhs, k)) return false;
  for (int e = 0; e < k; ++e) b[coupled[e]] = rhs[e];
  return true;
}

}  // namespace

CISIM_WIDEST_CLONES
bool solve_dense_without_unit_rows(double* a, double* b, int n, int* coupled) {
  return solve_without_unit_rows(a, b, n, coupled);
}

bool solve_dense_without_unit_rows_reference(double* a, double* b, int n, int* coupled) {
  return solve_without_unit_rows(a, b, n, coupled);
}

}  // namespace cisim::kernels
