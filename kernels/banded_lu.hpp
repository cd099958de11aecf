#pragma once
/// @file banded_lu.hpp
/// @brief Banded linear systems in place: Gaussian elimination with partial pivoting inside the
/// band (the contact Newton's augmented system in node order). O(n kl (kl + ku)); no allocation.
/// Its reference is a dense solve of the same matrix (tests/kernels/test_banded_lu.cpp).

namespace cisim::kernels {

/// Doubles per row of a banded matrix with kl sub- and ku super-diagonals: the row's kl + ku + 1
/// entries and the kl that row swaps can fill in above the band.
inline int banded_row_width(int kl, int ku) { return 2 * kl + ku + 1; }

/// Index of entry (r, c) in the row-major band storage (|c - r| within the band).
inline long banded_index(int r, int c, int kl, int ku) {
  return static_cast<long>(r) * banded_row_width(kl, ku) + (c - r + kl);
}

/// Solves a x = b in place: a is n rows of banded_row_width(kl, ku) doubles (entry (r, c) at
/// banded_index, columns r - kl .. r + ku set, the kl beyond them zero; overwritten), b becomes
/// x. False if a pivot vanishes or is not finite.
/// Each row's elimination stops at the pivot row's last nonzero entry (the same bits as the full
/// band's, which solve_banded_in_place_reference keeps for the tests).
bool solve_banded_in_place(double* a, double* b, int n, int kl, int ku);

/// The same elimination over the whole band, zeros included: the reference of the tests.
bool solve_banded_in_place_reference(double* a, double* b, int n, int kl, int ku);

}  // namespace cisim::kernels
