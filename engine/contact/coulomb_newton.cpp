/// @file coulomb_newton.cpp
/// @brief The contact solver's semismooth Newton on the natural map (Fischer-Burmeister normal,
/// disk projection tangential), with an Armijo line search and a Levenberg-Marquardt shift.
#include "engine/contact/coulomb_detail.hpp"

#include "kernels/dense_lu.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cisim::contact::detail {

/// Each contact's own scales: Newton's map has the same zeros for any positive scales, and with
/// each contact's own every row of the Jacobian is of order one, however far the compliances of
/// the clamp's and the tip's contacts lie apart (the global mean of the residual leaves the stiff
/// contacts' rows near zero and the soft ones' large).
ContactScales contact_scales(const ContactProblem& p, int c) {
  const int k = p.rows_per_contact;
  const long rows = p.rows();
  const long i = static_cast<long>(k) * c;
  const double* w = p.delassus_mm_per_N.data();
  ContactScales s{1.0 / w[i * rows + i], 0.0};
  if (k == 3) s.rho_t = 2.0 / (w[(i + 1) * rows + i + 1] + w[(i + 2) * rows + i + 2]);
  return s;
}

void jacobian_blocks(const ContactProblem& p, int c, const double* l, const double* u, double* A, double* B) {
  const int k = p.rows_per_contact;
  const long i = static_cast<long>(k) * c;
  const ContactScales s = contact_scales(p, c);
  std::fill(A, A + k * k, 0.0);
  std::fill(B, B + k * k, 0.0);
  {  // the normal row, as natural_map_jacobian's
    const double a = l[i], b = s.rho_n * u[i], r = std::sqrt(a * a + b * b);
    A[0] = r > 0.0 ? 1.0 - a / r : 1.0 - std::sqrt(0.5);
    B[0] = (r > 0.0 ? 1.0 - b / r : 1.0 - std::sqrt(0.5)) * s.rho_n;
  }
  if (k == 1) return;
  const double mu = p.friction[c];
  const double radius = std::max(0.0, mu * l[i]);
  const double z1 = l[i + 1] - s.rho_t * u[i + 1], z2 = l[i + 2] - s.rho_t * u[i + 2];
  const double z_norm = norm2d(z1, z2);
  if (z_norm <= radius && radius > 0.0) {  // stick
    B[4] = B[8] = s.rho_t;
    return;
  }
  if (!(radius > 0.0)) {  // no disk: unit rows
    A[4] = A[8] = 1.0;
    return;
  }
  const double h[2] = {z1 / z_norm, z2 / z_norm}, g = radius / z_norm;
  const double P[2][2] = {{1.0 - h[0] * h[0], -h[0] * h[1]}, {-h[0] * h[1], 1.0 - h[1] * h[1]}};
  for (int a = 0; a < 2; ++a) {  // slip
    double* Ar = A + 3 * (1 + a);
    double* Br = B + 3 * (1 + a);
    Ar[0] = -mu * h[a];
    for (int b = 0; b < 2; ++b) {
      Br[1 + b] = g * P[a][b] * s.rho_t;
      Ar[1 + b] = (a == b ? 1.0 : 0.0) - g * P[a][b];
    }
  }
}

namespace {

using kernels::solve_dense_in_place;
using kernels::solve_dense_without_unit_rows;

/// The natural map phi(lambda) of every contact (see the header) into F, rows values.
void natural_map(const ContactProblem& p, const double* l, const double* u, double* F) {
  const int k = p.rows_per_contact;
  for (int c = 0; c < p.contacts; ++c) {
    const long i = static_cast<long>(k) * c;
    const ContactScales s = contact_scales(p, c);
    // Fischer-Burmeister, a + b - sqrt(a^2 + b^2): zero exactly when min(a, b) is, and smooth
    // except where a = b = 0, so Newton's line search does not stall at the kinks of min.
    const double a = l[i], b = s.rho_n * u[i];
    F[i] = a + b - std::sqrt(a * a + b * b);
    if (k == 1) continue;
    const double radius = std::max(0.0, p.friction[c] * l[i]);
    double z1 = l[i + 1] - s.rho_t * u[i + 1], z2 = l[i + 2] - s.rho_t * u[i + 2];
    const double z_norm = norm2d(z1, z2);
    if (z_norm > radius) {
      const double scale = radius > 0.0 ? radius / z_norm : 0.0;
      z1 *= scale;
      z2 *= scale;
    }
    F[i + 1] = l[i + 1] - z1;
    F[i + 2] = l[i + 2] - z2;
  }
}

/// One element of the generalised Jacobian dphi/dlambda (rows x rows, row-major) at lambda, u.
void natural_map_jacobian(const ContactProblem& p, const double* l, const double* u, double* J) {
  const int k = p.rows_per_contact;
  const int rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  auto row = [&](long r) { return J + r * rows; };
  auto copy_scaled_w = [&](long r, double scale) {
    const double* wr = w + r * rows;
    double* jr = row(r);
    for (int q = 0; q < rows; ++q) jr[q] = scale * wr[q];
  };
  auto unit_row = [&](long r) {
    double* jr = row(r);
    std::fill(jr, jr + rows, 0.0);
    jr[r] = 1.0;
  };
  for (int c = 0; c < p.contacts; ++c) {
    const long i = static_cast<long>(k) * c;
    const ContactScales s = contact_scales(p, c);
    // d(a + b - |(a, b)|) = (1 - a / r) da + (1 - b / r) db, db = rho_n W_n dlambda.
    {
      const double a = l[i], b = s.rho_n * u[i], r = std::sqrt(a * a + b * b);
      const double da = r > 0.0 ? 1.0 - a / r : 1.0 - std::sqrt(0.5);
      const double db = r > 0.0 ? 1.0 - b / r : 1.0 - std::sqrt(0.5);
      copy_scaled_w(i, db * s.rho_n);
      row(i)[i] += da;
    }
    if (k == 1) continue;
    const double mu = p.friction[c];
    const double radius = std::max(0.0, mu * l[i]);
    const double z1 = l[i + 1] - s.rho_t * u[i + 1], z2 = l[i + 2] - s.rho_t * u[i + 2];
    const double z_norm = norm2d(z1, z2);
    if (z_norm <= radius && radius > 0.0) {  // stick: phi_t = rho_t u_t
      copy_scaled_w(i + 1, s.rho_t);
      copy_scaled_w(i + 2, s.rho_t);
      continue;
    }
    if (!(radius > 0.0)) {  // no disk: phi_t = lambda_t
      unit_row(i + 1);
      unit_row(i + 2);
      continue;
    }
    // Slip: phi_t = lambda_t - R z / |z| with R = mu lambda_n, z = lambda_t - rho_t u_t, so
    // dphi_t = dlambda_t - zhat mu dlambda_n - (R / |z|) (I - zhat zhat^T) (dlambda_t - rho_t W_t dlambda).
    const double h1 = z1 / z_norm, h2 = z2 / z_norm, g = radius / z_norm;
    const double P[2][2] = {{1.0 - h1 * h1, -h1 * h2}, {-h1 * h2, 1.0 - h2 * h2}};
    const double h[2] = {h1, h2};
    const double* w1 = w + (i + 1) * rows;
    const double* w2 = w + (i + 2) * rows;
    for (int a = 0; a < 2; ++a) {
      double* jr = row(i + 1 + a);
      const double pa1 = g * P[a][0] * s.rho_t, pa2 = g * P[a][1] * s.rho_t;
      for (int q = 0; q < rows; ++q) jr[q] = pa1 * w1[q] + pa2 * w2[q];
      jr[i] -= mu * h[a];
      jr[i + 1] += (a == 0 ? 1.0 : 0.0) - g * P[a][0];
      jr[i + 2] += (a == 1 ? 1.0 : 0.0) - g * P[a][1];
    }
  }
}

/// Squared norm of a vector.
double squared_norm(const double* v, int n) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += v[i] * v[i];
  return sum;
}

}  // namespace

/// Semismooth Newton on phi(lambda) = 0 with an Armijo line search on |phi|^2 (see the header).
/// Replaces force and u by its best iterate when that lowers the residual; returns the iterations.
int semismooth_newton(const ContactProblem& p, const PgsOptions& options, const ResidualScales& scales, double* force,
                      double* u, double& residual, PgsWorkspace& ws) {
  const int rows = p.rows();
  double* J = ws.newton_matrix.data();
  double* F = ws.newton_residual.data();
  double* step = ws.newton_step.data();
  double* trial = ws.newton_trial_force.data();
  double* trial_u = ws.newton_trial_displacement.data();
  double* best = ws.newton_best_force.data();
  double* step_u = ws.newton_step_displacement.data();
  std::copy(force, force + rows, best);
  double best_residual = residual;
  // The iterate, from the warm start.
  double* l = ws.newton_force.data();
  double* lu = ws.newton_displacement.data();
  std::copy(force, force + rows, l);
  std::copy(u, u + rows, lu);
  natural_map(p, l, lu, F);
  double merit = squared_norm(F, rows);
  // Newton converges quadratically once it is close: go on past the tolerance, to the
  // round-off, so that the forces are as exact as the sweeps' exact polish makes them.
  const double target = 1e-4 * options.tolerance;
  int it = 0;
  double current_residual = residual;
  // Non-monotone line search (Grippo, Lampariello and Lucidi 1986): a trial is judged against the
  // largest merit of the last kMeritMemory iterates, not the last one. At a kink of the natural
  // map (a contact between stick and slip, or opening) the full step overshoots it and raises the
  // merit; a monotone search then crawls along the kink in steps of 1e-4. The best iterate is
  // kept apart, so nothing worse is ever returned.
  constexpr int kMeritMemory = 4;
  double merits[kMeritMemory];
  std::fill(merits, merits + kMeritMemory, merit);
  for (; it < options.newton_max_iterations && best_residual > target; ++it) {
    // Redundant contacts (points a radius apart on one facet, or the planes of a crease) share
    // their load in no unique way and make J singular. A diagonal shift proportional to the
    // residual (Levenberg-Marquardt) keeps the step defined and still vanishes at the solution;
    // when the line search fails the shift grows, towards a short, safe step.
    double shift = std::min(options.newton_max_shift, options.newton_shift_per_residual * current_residual);
    bool accepted = false;
    double trial_merit = 0.0;
    for (int attempt = 0; attempt <= options.newton_shift_retries && !accepted; ++attempt) {
      if (attempt > 0) {
        shift = std::max(100.0 * shift, 1e-6);
        natural_map(p, l, lu, F);  // the failed line search left a trial's phi in F
      }
      // The step through W's structure where it is cheaper (or the only one: no room for J),
      // else the dense LU of the coupled rows.
      for (int r = 0; r < rows; ++r) step[r] = -F[r];
      const bool no_dense = ws.newton_matrix.size() < static_cast<std::size_t>(rows) * rows;
      const BandedStep banded = banded_newton_step(p, l, lu, shift, no_dense, step, ws);
      if (banded == BandedStep::singular || (banded == BandedStep::declined && no_dense)) break;
      if (banded == BandedStep::declined) {
        natural_map_jacobian(p, l, lu, J);
        double largest = 0.0;
        for (int r = 0; r < rows; ++r) largest = std::max(largest, std::abs(J[static_cast<long>(r) * rows + r]));
        for (int r = 0; r < rows; ++r) J[static_cast<long>(r) * rows + r] += std::max(1e-13 * largest, shift);
        if (!solve_dense_without_unit_rows(J, step, rows, ws.newton_coupled_row.data())) break;
      }
      // u is linear in lambda: W step once, and each trial of the line search is O(rows), not a
      // product with W (4.4 trials an iteration in the ridge capstan, 41 % of its time so).
      delassus_times(p, step, step_u);
      double t = 1.0;
      for (int back = 0; back < 30; ++back, t *= 0.5) {
        for (int r = 0; r < rows; ++r) {
          trial[r] = l[r] + t * step[r];
          trial_u[r] = lu[r] + t * step_u[r];
        }
        natural_map(p, trial, trial_u, F);
        trial_merit = squared_norm(F, rows);
        const double reference = *std::max_element(merits, merits + kMeritMemory);
        if (std::isfinite(trial_merit) && trial_merit <= (1.0 - 1e-4 * t) * reference) {
          accepted = true;
          break;
        }
      }
    }
    if (!accepted) break;  // a kink or a near-singular Jacobian: the sweeps take over
    std::copy(trial, trial + rows, l);
    std::copy(trial_u, trial_u + rows, lu);
    merit = trial_merit;
    merits[(it + 1) % kMeritMemory] = merit;
    const double r = residual_with_scales(p, scales, l, lu, options.force_floor_N, nullptr);
    current_residual = r;
    if (r < best_residual) {
      best_residual = r;
      std::copy(l, l + rows, best);
    }
  }
  if (best_residual < residual) {
    // Newton's forces sit within its convergence of the cone, on either side: put the pressed
    // contacts whose disk problem is at slip (|z| > R) exactly on the disk's boundary, and any
    // force outside the cone on it, as the sweeps' exact disk solve would.
    const int k = p.rows_per_contact;
    displacement_into(p, best, trial_u);
    for (int c = 0; c < p.contacts; ++c) {
      double* b = best + static_cast<long>(k) * c;
      // Open (min(lambda_n, rho_n u_n) = lambda_n): Fischer-Burmeister leaves a round-off force
      // there, lambda_n = 1e-17, which would count the contact as touching.
      if (!(b[0] > 0.0) || b[0] < scales.rho_n * trial_u[static_cast<long>(k) * c]) {
        for (int j = 0; j < k; ++j) b[j] = 0.0;
        continue;
      }
      if (k == 3) {
        const double* bu = trial_u + 3L * c;
        const double radius = p.friction[c] * b[0], t = norm2d(b[1], b[2]);
        const double z1 = b[1] - scales.rho_t * bu[1], z2 = b[2] - scales.rho_t * bu[2], z = norm2d(z1, z2);
        if (z > radius) {  // slip: lambda_t = proj(z), on the boundary along z
          b[1] = radius > 0.0 ? z1 * radius / z : 0.0;
          b[2] = radius > 0.0 ? z2 * radius / z : 0.0;
        } else if (t > radius) {
          const double scale = radius > 0.0 ? radius / t : 0.0;
          b[1] *= scale;
          b[2] *= scale;
        }
      }
    }
    displacement_into(p, best, trial_u);
    const double r = residual_with_scales(p, scales, best, trial_u, options.force_floor_N, nullptr);
    if (r < residual) {
      std::copy(best, best + rows, force);
      std::copy(trial_u, trial_u + rows, u);
      residual = r;
    }
  }
  return it;
}

}  // namespace cisim::contact::detail
