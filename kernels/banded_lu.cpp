#include "kernels/banded_lu.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cisim::kernels {

bool solve_banded_in_place(double* a, double* b, int n, int kl, int ku) {
  const int w = banded_row_width(kl, ku);
  auto at = [&](int r, int c) -> double& { return a[static_cast<long>(r) * w + (c - r + kl)]; };
  // A row's entries past its last nonzero are zeros that the elimination would subtract: the
  // contact Newton's band is as wide as its node with the most contact rows, most rows end well
  // inside it. Skipping them changes no bit (x - f * 0 is x).
  auto last_nonzero = [&](int r, int from) {
    int c = std::min(n - 1, r + kl + ku);
    while (c > from && at(r, c) == 0.0) --c;
    return c;
  };
  for (int col = 0; col < n; ++col) {
    const int last_row = std::min(n - 1, col + kl);
    const int last_col = std::min(n - 1, col + kl + ku);  // the pivot row's reach after swaps
    int pivot = col;
    for (int r = col + 1; r <= last_row; ++r)
      if (std::abs(at(r, col)) > std::abs(at(pivot, col))) pivot = r;
    const double p = at(pivot, col);
    if (!(std::abs(p) > 0.0) || !std::isfinite(p)) return false;
    if (pivot != col) {
      for (int c = col; c <= last_col; ++c) std::swap(at(pivot, c), at(col, c));
      std::swap(b[pivot], b[col]);
    }
    const int reach = last_nonzero(col, col);
    for (int r = col + 1; r <= last_row; ++r) {
      const double f = at(r, col) / p;
      if (f == 0.0) continue;
      for (int c = col; c <= reach; ++c) at(r, c) -= f * at(col, c);
      b[r] -= f * b[col];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double v = b[r];
    const int reach = last_nonzero(r, r);
    for (int c = r + 1; c <= reach; ++c) v -= at(r, c) * b[c];
    b[r] = v / at(r, r);
  }
  return true;
}

bool solve_banded_in_place_reference(double* a, double* b, int n, int kl, int ku) {
  const int w = banded_row_width(kl, ku);
  auto at = [&](int r, int c) -> double& { return a[static_cast<long>(r) * w + (c - r + kl)]; };
  for (int col = 0; col < n; ++col) {
    const int last_row = std::min(n - 1, col + kl);
    const int last_col = std::min(n - 1, col + kl + ku);  // the pivot row's reach after swaps
    int pivot = col;
    for (int r = col + 1; r <= last_row; ++r)
      if (std::abs(at(r, col)) > std::abs(at(pivot, col))) pivot = r;
    const double p = at(pivot, col);
    if (!(std::abs(p) > 0.0) || !std::isfinite(p)) return false;
    if (pivot != col) {
      for (int c = col; c <= last_col; ++c) std::swap(at(pivot, c), at(col, c));
      std::swap(b[pivot], b[col]);
    }
    for (int r = col + 1; r <= last_row; ++r) {
      const double f = at(r, col) / p;
      if (f == 0.0) continue;
      for (int c = col; c <= last_col; ++c) at(r, c) -= f * at(col, c);
      b[r] -= f * b[col];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double v = b[r];
    const int last_col = std::min(n - 1, r + kl + ku);
    for (int c = r + 1; c <= last_col; ++c) v -= at(r, c) * b[c];
    b[r] = v / at(r, r);
  }
  return true;
}

}  // namespace cisim::kernels
