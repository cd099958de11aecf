#pragma once
/// @file coulomb_detail.hpp
/// @brief What the contact solver's files share (internal to engine/contact): the residual's
/// scales and value, u = W lambda + b, the active-set polish and the semismooth Newton.
///
/// The solver (`solve_contact_pgs`, coulomb_pgs.cpp) runs Newton first (coulomb_newton.cpp),
/// then Gauss-Seidel sweeps with the exact disk solve (coulomb_pgs.cpp), every few sweeps an
/// exact solve on the current active set (coulomb_polish.cpp), all judged by one residual
/// (coulomb_residual.cpp). Dense systems go to kernels/dense_lu.

#include "engine/contact/coulomb_pgs.hpp"

#include <cmath>

namespace cisim::contact::detail {

/// |(x, y)| without std::hypot's overflow care, which costs tens of ns in the inner loops and is
/// not needed at contact magnitudes.
inline double norm2d(double x, double y) { return std::sqrt(x * x + y * y); }

/// Scales of the residual: rho_n = 1 / mean(W_nn), rho_t = 1 / mean tangential diagonal, and the
/// force that closes the deepest free penetration at compliance 1 / rho_n.
struct ResidualScales {
  double rho_n = 0.0;
  double rho_t = 0.0;
  double penetration_force_N = 0.0;
};

/// Computes the residual scales of a problem (W_nn > 0 assumed checked).
ResidualScales residual_scales(const ContactProblem& p);
/// Residual (see coulomb_pgs.hpp) for forces and their displacement; NaN if anything is not finite.
double residual_with_scales(const ContactProblem& p, const ResidualScales& s, const double* force, const double* u,
                            double force_floor_N, double* force_scale_out);
/// u = W lambda + b from raw pointers (each row a contiguous, vectorised dot product).
void displacement_into(const ContactProblem& p, const double* force, double* u);
/// W x alone (no b): the displacement a force change x adds, which is linear in it.
void delassus_times(const ContactProblem& p, const double* x, double* out);
/// The exact solution for a guessed active set and stick/slip states, refined by a few active-set
/// rounds; replaces force and u when it is feasible and lowers the residual.
bool polish_active_set(const ContactProblem& p, const PgsOptions& options, const ResidualScales& scales,
                       double current_residual, double* force, double* u, PgsWorkspace& ws);
/// Contact c's own scales of Newton's natural map: 1 / W_nn and 2 / (W_t1t1 + W_t2t2).
struct ContactScales {
  double rho_n, rho_t;
};
ContactScales contact_scales(const ContactProblem& p, int c);
/// Contact c's part of one element of the natural map's generalised Jacobian: its k rows are
/// A (e_c) + B W_c, with A and B k x k (row-major) and W_c the contact's k rows of W.
void jacobian_blocks(const ContactProblem& p, int c, const double* l, const double* u, double* A, double* B);

/// What banded_newton_step did.
enum class BandedStep { solved, declined, singular };
/// Newton's step J x = rhs (rhs in `step`, x out) through W's structure: the augmented system
/// [K, -C^T; B C, A + shift] in node order, banded (coulomb_newton_banded.cpp). Declined when
/// p has no structure, or, unless `forced`, when the dense LU of the coupled rows costs less.
/// `shift` is added to J's diagonal as the dense step adds it.
BandedStep banded_newton_step(const ContactProblem& p, const double* l, const double* u, double shift, bool forced,
                              double* step, PgsWorkspace& ws);

/// Semismooth Newton on phi(lambda) = 0 with an Armijo line search on |phi|^2. Replaces force and
/// u by its best iterate when that lowers the residual; returns the iterations.
int semismooth_newton(const ContactProblem& p, const PgsOptions& options, const ResidualScales& scales, double* force,
                      double* u, double& residual, PgsWorkspace& ws);

}  // namespace cisim::contact::detail
