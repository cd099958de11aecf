/// @file coulomb_pgs.cpp
/// @brief The contact solve (`solve_contact_pgs`): Newton first, then projected block Gauss-Seidel
/// with the exact disk solve, polished on the active set (coulomb_detail.hpp has the map).
#include "engine/contact/coulomb_pgs.hpp"

#include "engine/contact/coulomb_detail.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cisim::contact {

namespace {

using detail::displacement_into;
using detail::norm2d;
using detail::polish_active_set;
using detail::ResidualScales;
using detail::residual_scales;
using detail::residual_with_scales;
using detail::semismooth_newton;

/// Doubles of per-contact block data in the workspace (3-row layout):
/// 1 / W_nn, then sym(W_tt) = Q diag(a1, a2) Q^T as a1, a2, cos, sin (Q = [(-sin, cos) (cos, sin)]).
constexpr int kBlockStride3 = 5;

/// Relative margin below the disk radius under which a contact counts as stick.
constexpr double kStickMargin = 1e-10;

/// Eigen-decomposition of a symmetric 2x2 matrix [[p, q], [q, r]], a1 <= a2.
struct SymmetricEigen2 {
  double a1 = 0.0;   ///< smaller eigenvalue, eigenvector (-sin, cos)
  double a2 = 0.0;   ///< larger eigenvalue, eigenvector (cos, sin)
  double cos = 1.0;
  double sin = 0.0;
};

/// Closed-form eigen-decomposition of [[p, q], [q, r]] (p, r > 0).
SymmetricEigen2 eigen_symmetric2(double p, double q, double r) {
  SymmetricEigen2 e;
  const double half_diff = 0.5 * (p - r);
  const double radius = std::hypot(half_diff, q);
  e.a2 = 0.5 * (p + r) + radius;
  // The small eigenvalue from the determinant: no cancellation when A is nearly singular.
  e.a1 = e.a2 > 0.0 ? (p * r - q * q) / e.a2 : 0.0;
  // A positive semidefinite block still has a well-posed disk problem; keep the algebra finite.
  e.a1 = std::max(e.a1, 1e-12 * e.a2);
  const double theta = radius > 0.0 ? 0.5 * std::atan2(q, half_diff) : 0.0;
  e.cos = std::cos(theta);
  e.sin = std::sin(theta);
  return e;
}

/// Minimises 1/2 x^T A x + x^T c over |x| <= radius exactly; returns true on the boundary (slip).
/// Outside the disk the KKT point solves (A + gamma I) x = -c, |x| = radius, gamma >= 0: Newton
/// on the secular equation 1/|x(gamma)| = 1/radius, which is concave and increasing in gamma, so
/// Newton from the left never overshoots; the bracket [gamma_lo, gamma_hi] is a safeguard.
bool minimise_on_disk(const SymmetricEigen2& e, double c1, double c2, double radius, double& x1, double& x2) {
  if (!(radius > 0.0)) {
    x1 = x2 = 0.0;
    return true;
  }
  // Coordinates of c in the eigenbasis.
  const double g1 = -e.sin * c1 + e.cos * c2;
  const double g2 = e.cos * c1 + e.sin * c2;
  double y1 = -g1 / e.a1;
  double y2 = -g2 / e.a2;
  const double free_norm2 = y1 * y1 + y2 * y2;
  bool on_boundary = false;
  if (free_norm2 > radius * radius) {
    on_boundary = true;
    const double g_norm = norm2d(g1, g2);
    // |x(gamma)| lies between |g| / (a2 + gamma) and |g| / (a1 + gamma).
    const double gamma_lo = std::max(0.0, g_norm / radius - e.a2);
    const double gamma_hi = std::max(gamma_lo, g_norm / radius - e.a1);
    double gamma = gamma_lo;
    for (int it = 0; it < 60; ++it) {
      const double d1 = e.a1 + gamma;
      const double d2 = e.a2 + gamma;
      y1 = -g1 / d1;
      y2 = -g2 / d2;
      const double norm2 = y1 * y1 + y2 * y2;
      const double norm = std::sqrt(norm2);
      if (std::abs(norm - radius) <= 4.0 * std::numeric_limits<double>::epsilon() * radius) break;
      // d|x|/dgamma = -q / |x|,  q = sum g_i^2 / d_i^3;  Newton on 1/|x| = 1/radius.
      const double q = g1 * g1 / (d1 * d1 * d1) + g2 * g2 / (d2 * d2 * d2);
      if (!(q > 0.0)) break;
      const double next = std::clamp(gamma + (norm - radius) / radius * norm2 / q, gamma_lo, gamma_hi);
      if (next == gamma) break;
      gamma = next;
    }
    // Land exactly on the circle: the remaining error is in the multiplier, not in feasibility.
    const double norm = norm2d(y1, y2);
    if (norm > 0.0) {
      y1 *= radius / norm;
      y2 *= radius / norm;
    }
  }
  x1 = -e.sin * y1 + e.cos * y2;
  x2 = e.cos * y1 + e.sin * y2;
  return on_boundary;
}

/// Throws std::invalid_argument with the solver's prefix.
[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("contact PGS: " + what); }

/// Throws std::invalid_argument when the solver cannot take the problem (problem_error).
void validate_problem(const ContactProblem& p) {
  if (const std::string why = problem_error(p); !why.empty()) fail(why);
}

/// Fills the per-contact block data (1 / W_nn and the tangential eigen-decomposition).
void prepare_blocks(const ContactProblem& p, double* block) {
  const int rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  for (int c = 0; c < p.contacts; ++c) {
    if (p.rows_per_contact == 1) {
      block[c] = 1.0 / w[static_cast<long>(c) * rows + c];
      continue;
    }
    const long i = 3L * c;
    const double t11 = w[(i + 1) * rows + i + 1];
    const double t22 = w[(i + 2) * rows + i + 2];
    if (!(t11 > 0.0) || !(t22 > 0.0)) fail("tangential diagonal of W must be > 0 (contact " + std::to_string(c) + ")");
    const double t12 = 0.5 * (w[(i + 1) * rows + i + 2] + w[(i + 2) * rows + i + 1]);
    const SymmetricEigen2 e = eigen_symmetric2(t11, t12, t22);
    double* b = block + kBlockStride3 * c;
    b[0] = 1.0 / w[i * rows + i];
    b[1] = e.a1;
    b[2] = e.a2;
    b[3] = e.cos;
    b[4] = e.sin;
  }
}

/// One Gauss-Seidel visit of a 1-row contact: exact normal solve, u updated by W's column.
void visit_normal_contact(const ContactProblem& p, double relaxation, const double* block, int c, double* force,
                          double* u) {
  const int rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  const double old = force[c];
  const double wnn = w[static_cast<long>(c) * rows + c];
  double next = std::max(0.0, -(u[c] - wnn * old) * block[c]);
  if (relaxation != 1.0) next = std::max(0.0, old + relaxation * (next - old));
  const double delta = next - old;
  if (delta == 0.0) return;
  force[c] = next;
  if (!p.delassus_columns_mm_per_N.empty()) {
    const double* col = p.delassus_columns_mm_per_N.data() + static_cast<long>(c) * rows;
    for (int i = 0; i < rows; ++i) u[i] += col[i] * delta;
  } else {
    for (int i = 0; i < rows; ++i) u[i] += w[static_cast<long>(i) * rows + c] * delta;
  }
}

/// The local 3x3 problem of one contact: u_c = W_cc lambda_c + r with the other contacts fixed.
struct LocalBlock {
  const double* wn;  ///< row n of W_cc (3 values)
  const double* w1;  ///< row t1
  const double* w2;  ///< row t2
  SymmetricEigen2 tangent;  ///< sym(W_tt)
  double inv_wnn = 0.0;
  double mu = 0.0;
  double r_n = 0.0, r_1 = 0.0, r_2 = 0.0;
  double skew_1 = 0.0, skew_2 = 0.0;  ///< S lambda_t of the previous iterate (the lagged skew part)
};

/// For a trial normal force n: the exact disk solution t(n) and g(n) = n - max(0, h(n)), with
/// h(n) the normal force that makes u_n = 0 given t(n). A root of g solves the local problem.
double local_gap_function(const LocalBlock& k, double n, double& t1, double& t2) {
  const double c1 = k.r_1 + k.w1[0] * n + k.skew_1;
  const double c2 = k.r_2 + k.w2[0] * n + k.skew_2;
  minimise_on_disk(k.tangent, c1, c2, k.mu * n, t1, t2);
  return n - std::max(0.0, -(k.r_n + k.wn[1] * t1 + k.wn[2] * t2) * k.inv_wnn);
}

/// Relative size of g(n) / n below which a local root is accepted.
constexpr double kLocalTolerance = 64.0 * std::numeric_limits<double>::epsilon();

/// Secant iteration on g from the previous normal force, staying at n > 0: finds the pressed
/// local solution the contact continues from, including a wedged one (friction holding the
/// contact closed although r_n >= 0). Returns false when it leaves n > 0 or does not settle.
bool continue_pressed(const LocalBlock& k, double start, double& n, double& t1, double& t2) {
  double x0 = start;
  double g0 = local_gap_function(k, x0, t1, t2);
  if (std::abs(g0) <= kLocalTolerance * x0) {
    n = x0;
    return true;
  }
  double x1 = x0 - g0;  // one alternation step: h(x0)
  for (int it = 0; it < 30 && x1 > 0.0 && std::isfinite(x1); ++it) {
    const double g1 = local_gap_function(k, x1, t1, t2);
    if (std::abs(g1) <= kLocalTolerance * x1) {
      n = x1;
      return true;
    }
    if (g1 == g0) return false;
    const double x2 = x1 - g1 * (x1 - x0) / (g1 - g0);
    x0 = x1;
    g0 = g1;
    x1 = x2;
  }
  return false;
}

/// Bracketed Illinois (modified regula falsi) search for a root of g on n > 0, for r_n < 0:
/// g(0) < 0, and g grows like (1 - W_nt A^-1 W_tn / W_nn) n > 0 for large n because W_cc is
/// positive definite, so a root exists.
void bracketed_pressed(const LocalBlock& k, double& n, double& t1, double& t2) {
  const double n_free = -k.r_n * k.inv_wnn;  // the frictionless answer
  double lo = 0.0, g_lo = -n_free;
  double hi = n_free, g_hi = local_gap_function(k, hi, t1, t2);
  n = hi;
  if (g_hi == 0.0) return;
  for (int expand = 0; g_hi < 0.0 && expand < 64; ++expand) {
    lo = hi;
    g_lo = g_hi;
    hi *= 2.0;
    g_hi = local_gap_function(k, hi, t1, t2);
    n = hi;
  }
  const double tolerance = 4.0 * std::numeric_limits<double>::epsilon();
  int side = 0;  // which end moved last, for the Illinois halving
  for (int it = 0; it < 100 && g_hi > 0.0; ++it) {
    double x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    const double g = local_gap_function(k, x, t1, t2);
    n = x;  // t1, t2 are t(x): taking n = x (not h(x)) keeps |t| <= mu n exact
    if (std::abs(g) <= tolerance * x || hi - lo <= tolerance * hi) return;
    if (g < 0.0) {
      lo = x;
      g_lo = g;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = x;
      g_hi = g;
      if (side == 1) g_lo *= 0.5;
      side = 1;
    }
  }
}

/// Solves the local problem (to round-off). The local problem can have several solutions when
/// mu |W_nt| is comparable with W_nn (separated and wedged); the one reached by continuation
/// from the contact's previous force is taken, as a quasi-static path would. Plain alternation
/// of normal and tangential updates is not used: it cycles between pressed and zero there.
void solve_local_block(const LocalBlock& k, double previous_n, double& n, double& t1, double& t2) {
  if (previous_n > 0.0 && continue_pressed(k, previous_n, n, t1, t2)) return;
  n = t1 = t2 = 0.0;
  if (k.r_n < 0.0) bracketed_pressed(k, n, t1, t2);  // else open: no force is a solution
}

/// One Gauss-Seidel visit of a 3-row contact: the exact local 3x3 solve, then u updated by W's
/// three columns.
void visit_friction_contact(const ContactProblem& p, double relaxation, const double* block, int c, double* force,
                            double* u) {
  const int rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  const long k0 = 3L * c;
  const double* b = block + kBlockStride3 * c;
  LocalBlock k;
  k.wn = w + k0 * rows + k0;
  k.w1 = k.wn + rows;
  k.w2 = k.w1 + rows;
  k.tangent = SymmetricEigen2{b[1], b[2], b[3], b[4]};
  k.inv_wnn = b[0];
  k.mu = p.friction[c];
  double* l = force + k0;
  const double old_n = l[0], old_1 = l[1], old_2 = l[2];
  // The part of u_c due to the other contacts and b.
  k.r_n = u[k0] - (k.wn[0] * old_n + k.wn[1] * old_1 + k.wn[2] * old_2);
  k.r_1 = u[k0 + 1] - (k.w1[0] * old_n + k.w1[1] * old_1 + k.w1[2] * old_2);
  k.r_2 = u[k0 + 2] - (k.w2[0] * old_n + k.w2[1] * old_1 + k.w2[2] * old_2);
  const double skew = 0.5 * (k.w1[2] - k.w2[1]);  // S = [[0, skew], [-skew, 0]]
  k.skew_1 = skew * old_2;
  k.skew_2 = -skew * old_1;
  double n = 0.0, x1 = 0.0, x2 = 0.0;
  solve_local_block(k, old_n, n, x1, x2);
  if (relaxation != 1.0) {
    n = std::max(0.0, old_n + relaxation * (n - old_n));
    x1 = old_1 + relaxation * (x1 - old_1);
    x2 = old_2 + relaxation * (x2 - old_2);
    const double radius = k.mu * n;
    const double t = norm2d(x1, x2);
    if (t > radius) {
      const double scale = radius > 0.0 ? radius / t : 0.0;
      x1 *= scale;
      x2 *= scale;
    }
  }
  const double d0 = n - old_n, d1 = x1 - old_1, d2 = x2 - old_2;
  if (d0 == 0.0 && d1 == 0.0 && d2 == 0.0) return;  // separated contacts that stay so cost nothing
  l[0] = n;
  l[1] = x1;
  l[2] = x2;
  if (!p.delassus_columns_mm_per_N.empty()) {
    // Contiguous columns: W^T's rows (the same bits as W's columns, so the same result).
    const double* c0 = p.delassus_columns_mm_per_N.data() + k0 * rows;
    const double* c1 = c0 + rows;
    const double* c2 = c1 + rows;
    for (int i = 0; i < rows; ++i) u[i] += c0[i] * d0 + c1[i] * d1 + c2[i] * d2;
  } else {
    const double* col = w + k0;
    for (int i = 0; i < rows; ++i, col += rows) u[i] += col[0] * d0 + col[1] * d1 + col[2] * d2;
  }
}

/// Writes every contact's status and returns the counts in a report.
void classify_all(const ContactProblem& p, const double* force, std::span<ContactStatus> status, PgsReport& r) {
  r.separated = r.stick = r.slip = 0;
  const int k = p.rows_per_contact;
  for (int c = 0; c < p.contacts; ++c) {
    const double* l = force + static_cast<long>(k) * c;
    const double t = k == 3 ? norm2d(l[1], l[2]) : 0.0;
    status[c] = classify_contact(l[0], t, p.friction[c]);
    (status[c] == ContactStatus::separated ? r.separated : status[c] == ContactStatus::stick ? r.stick : r.slip)++;
  }
}

}  // namespace

int rows_per_contact_for(std::span<const double> friction) {
  return std::all_of(friction.begin(), friction.end(), [](double mu) { return mu == 0.0; }) ? 1 : 3;
}

void PgsWorkspace::reserve(int contacts, int rows_per_contact) {
  displacement_mm.reserve(static_cast<std::size_t>(contacts) * rows_per_contact);
  block.reserve(static_cast<std::size_t>(contacts) * kBlockStride3);
  const std::size_t rows = static_cast<std::size_t>(contacts) * rows_per_contact;
  polish_matrix.reserve(rows * rows);
  polish_rhs.reserve(rows);
  polish_unknown_row.reserve(rows);
  polish_state.reserve(contacts);
  polish_direction.reserve(2 * static_cast<std::size_t>(contacts));
  polish_force.reserve(rows);
  polish_displacement.reserve(rows);
  for (auto* v : {&newton_force, &newton_displacement, &newton_residual, &newton_step, &newton_trial_force,
                  &newton_trial_displacement, &newton_best_force, &newton_step_displacement})
    v->reserve(rows);
  newton_matrix.reserve(rows * rows);
  newton_coupled_row.reserve(rows);
}

std::string problem_error(const ContactProblem& p) {
  if (p.contacts < 0) return "negative contact count";
  if (p.rows_per_contact != 1 && p.rows_per_contact != 3) return "rows_per_contact must be 1 or 3";
  const auto rows = static_cast<std::size_t>(p.rows());
  if (p.delassus_mm_per_N.size() != rows * rows) return "W must be rows x rows";
  if (!p.delassus_columns_mm_per_N.empty() && p.delassus_columns_mm_per_N.size() != rows * rows)
    return "W's columns, when given, must be rows x rows";
  if (p.free_displacement_mm.size() != rows) return "b must have one value per row";
  if (p.friction.size() != static_cast<std::size_t>(p.contacts)) return "mu must have one value per contact";
  for (int c = 0; c < p.contacts; ++c) {
    const double mu = p.friction[c];
    if (!(mu >= 0.0) || !std::isfinite(mu)) return "mu must be finite and >= 0 (contact " + std::to_string(c) + ")";
    // The 1-row layout has no tangential unknowns: friction there would be silently dropped.
    if (p.rows_per_contact == 1 && mu != 0.0) return "the 1-row layout requires mu = 0 at every contact";
    const long i = static_cast<long>(p.rows_per_contact) * c;
    if (!(p.delassus_mm_per_N[i * p.rows() + i] > 0.0)) return "W_nn must be > 0 (contact " + std::to_string(c) + ")";
  }
  if (p.rows_per_contact == 3) {  // the tangential block's eigen-decomposition needs a positive diagonal
    const int r = p.rows();
    const double* w = p.delassus_mm_per_N.data();
    for (int c = 0; c < p.contacts; ++c) {
      const long i = 3L * c;
      if (!(w[(i + 1) * r + i + 1] > 0.0) || !(w[(i + 2) * r + i + 2] > 0.0))
        return "tangential diagonal of W must be > 0 (contact " + std::to_string(c) + ")";
    }
  }
  return {};
}

ContactStatus classify_contact(double normal_force_N, double tangential_force_N, double mu) {
  if (!(normal_force_N > 0.0)) return ContactStatus::separated;
  const double radius = mu * normal_force_N;
  return radius > 0.0 && tangential_force_N < (1.0 - kStickMargin) * radius ? ContactStatus::stick
                                                                             : ContactStatus::slip;
}

void relative_displacement(const ContactProblem& problem, std::span<const double> force_N,
                           std::span<double> displacement_mm) {
  validate_problem(problem);
  const auto rows = static_cast<std::size_t>(problem.rows());
  if (force_N.size() != rows || displacement_mm.size() != rows) fail("force and displacement need one value per row");
  displacement_into(problem, force_N.data(), displacement_mm.data());
}

double complementarity_residual(const ContactProblem& problem, std::span<const double> force_N,
                                std::span<const double> displacement_mm, double force_floor_N) {
  validate_problem(problem);
  const auto rows = static_cast<std::size_t>(problem.rows());
  if (force_N.size() != rows || displacement_mm.size() != rows) fail("force and displacement need one value per row");
  return residual_with_scales(problem, residual_scales(problem), force_N.data(), displacement_mm.data(),
                              force_floor_N, nullptr);
}

PgsReport solve_contact_pgs(const ContactProblem& problem, const PgsOptions& options, std::span<double> force_N,
                            std::span<ContactStatus> status, PgsWorkspace& workspace) {
  validate_problem(problem);
  const int rows = problem.rows();
  if (force_N.size() != static_cast<std::size_t>(rows)) fail("force needs one value per row");
  if (status.size() != static_cast<std::size_t>(problem.contacts)) fail("status needs one value per contact");
  if (!(options.tolerance >= 0.0)) fail("tolerance must be >= 0");
  if (options.max_iterations < 0) fail("max_iterations must be >= 0");
  if (!(options.relaxation > 0.0 && options.relaxation < 2.0)) fail("relaxation must be in (0, 2)");
  if (options.stall_window < 0) fail("stall_window must be >= 0");
  if (!(options.stall_damping > 0.0 && options.stall_damping < 1.0)) fail("stall_damping must be in (0, 1)");
  if (!(options.min_relaxation > 0.0)) fail("min_relaxation must be > 0");
  if (!(options.newton_shift_per_residual >= 0.0) || !(options.newton_max_shift >= 0.0))
    fail("the Newton shift must be >= 0");
  if (options.newton_shift_retries < 0) fail("newton_shift_retries must be >= 0");

  // resize() within the reserved capacity does not allocate.
  workspace.displacement_mm.resize(rows);
  workspace.block.resize(static_cast<std::size_t>(problem.contacts) *
                         (problem.rows_per_contact == 3 ? kBlockStride3 : 1));
  double* u = workspace.displacement_mm.data();
  double* block = workspace.block.data();
  double* force = force_N.data();
  prepare_blocks(problem, block);
  if (options.polish_interval > 0) {  // within the reserved capacity: no allocation
    const std::size_t r = static_cast<std::size_t>(rows);
    workspace.polish_matrix.resize(std::min<std::size_t>(r * r, static_cast<std::size_t>(options.polish_max_rows) *
                                                                     options.polish_max_rows));
    workspace.polish_rhs.resize(r);
    workspace.polish_unknown_row.resize(r);
    workspace.polish_force.resize(r);
    workspace.polish_displacement.resize(r);
    workspace.polish_state.resize(problem.contacts);
    workspace.polish_direction.resize(2 * static_cast<std::size_t>(problem.contacts));
  }
  const ResidualScales scales = residual_scales(problem);

  PgsReport report;
  displacement_into(problem, force, u);
  auto residual = [&] {
    return residual_with_scales(problem, scales, force, u, options.force_floor_N, &report.force_scale_N);
  };
  report.initial_residual = report.residual = residual();
  report.non_finite = std::isnan(report.residual);
  report.converged = !report.non_finite && report.residual <= options.tolerance;
  bool u_exact = true;
  // With W's structure Newton's step is O(n) (banded_newton_step): Newton first at any size.
  const bool newton =
      options.newton_max_iterations > 0 && (rows <= options.newton_max_rows || problem.structure != nullptr);
  // Newton from the current forces (u exact), within the reserved capacity: no allocation.
  auto run_newton = [&] {
    const std::size_t r = static_cast<std::size_t>(rows);
    // Room for the dense Jacobian only where its LU may be taken (banded_newton_step otherwise).
    workspace.newton_matrix.resize(rows <= options.newton_late_max_rows ? r * r : 0);
    workspace.newton_coupled_row.resize(r);
    for (auto* v : {&workspace.newton_residual, &workspace.newton_step, &workspace.newton_trial_force,
                    &workspace.newton_trial_displacement, &workspace.newton_best_force, &workspace.newton_step_displacement, &workspace.newton_force,
                    &workspace.newton_displacement})
      v->resize(r);
    report.newton_iterations += semismooth_newton(problem, options, scales, force, u, report.residual, workspace);
    report.residual = residual();  // u is exact (made by displacement_into)
    report.converged = report.residual <= options.tolerance;
  };
  if (newton && (!report.converged || options.refine_converged) && !report.non_finite) run_newton();
  report.final_relaxation = options.relaxation;
  double best_residual = report.residual;
  int since_best = 0;
  while (!report.converged && !report.non_finite && report.iterations < options.max_iterations) {
    for (int c = 0; c < problem.contacts; ++c) {
      if (problem.rows_per_contact == 3)
        visit_friction_contact(problem, report.final_relaxation, block, c, force, u);
      else
        visit_normal_contact(problem, report.final_relaxation, block, c, force, u);
    }
    ++report.iterations;
    u_exact = false;
    report.residual = residual();
    if (options.polish_interval > 0 && report.iterations % options.polish_interval == 0 &&
        !std::isnan(report.residual) && report.residual > options.tolerance) {
      displacement_into(problem, force, u);  // the polish compares against the exact residual
      u_exact = true;
      report.residual = residual();
      if (polish_active_set(problem, options, scales, report.residual, force, u, workspace)) {
        ++report.polishes_accepted;
        report.residual = residual();
      }
    }
    report.non_finite = std::isnan(report.residual);
    // Frictional Gauss-Seidel can cycle (the law is not associated): when the best residual has
    // not dropped by 1% within stall_window sweeps, damp the updates.
    if (report.residual < 0.99 * best_residual) {
      best_residual = report.residual;
      since_best = 0;
    } else if (options.stall_window > 0 && ++since_best >= options.stall_window &&
               report.final_relaxation > options.min_relaxation) {
      report.final_relaxation = std::max(options.min_relaxation, options.stall_damping * report.final_relaxation);
      ++report.relaxation_cuts;
      best_residual = report.residual;
      since_best = 0;
    }
    if (!report.non_finite && report.residual <= options.tolerance) {
      // Confirm on the exact u: the incremental one carries round-off from every update.
      displacement_into(problem, force, u);
      u_exact = true;
      report.residual = residual();
      report.converged = report.residual <= options.tolerance;
    }
  }
  if (!u_exact) {
    displacement_into(problem, force, u);
    report.residual = residual();
    report.non_finite = report.non_finite || std::isnan(report.residual);
  }
  // Larger problems get Newton only when the sweeps have failed: from their forces, late.
  const bool late_newton = options.newton_max_iterations > 0 && !newton && rows <= options.newton_late_max_rows;
  if (late_newton && !report.converged && !report.non_finite) run_newton();
  report.hit_iteration_cap = !report.converged && !report.non_finite && report.iterations >= options.max_iterations;
  classify_all(problem, force, status, report);
  return report;
}

ContactInvariants evaluate_contact_invariants(const ContactProblem& problem, std::span<const double> force_N,
                                              std::span<double> displacement_mm) {
  relative_displacement(problem, force_N, displacement_mm);
  ContactInvariants inv;
  const int k = problem.rows_per_contact;
  for (int c = 0; c < problem.contacts; ++c) {
    const double* l = force_N.data() + static_cast<long>(k) * c;
    const double* u = displacement_mm.data() + static_cast<long>(k) * c;
    const double mu = problem.friction[c];
    inv.max_penetration_mm = std::max(inv.max_penetration_mm, -u[0]);
    inv.max_negative_force_N = std::max(inv.max_negative_force_N, -l[0]);
    inv.max_complementarity_N_mm = std::max(inv.max_complementarity_N_mm, std::abs(l[0] * u[0]));
    const double t = k == 3 ? norm2d(l[1], l[2]) : 0.0;
    inv.max_cone_violation_N = std::max(inv.max_cone_violation_N, t - mu * std::max(l[0], 0.0));
    const ContactStatus s = classify_contact(l[0], t, mu);
    if (s == ContactStatus::separated) {
      ++inv.separated;
      continue;
    }
    if (s == ContactStatus::stick) {
      ++inv.stick;
      if (k == 3) inv.max_stick_slip_mm = std::max(inv.max_stick_slip_mm, std::hypot(u[1], u[2]));
      continue;
    }
    ++inv.slip;
    if (k == 3 && t > 0.0) {
      const double misalignment = std::hypot(u[1], u[2]) + (u[1] * l[1] + u[2] * l[2]) / t;
      inv.max_slip_misalignment_mm = std::max(inv.max_slip_misalignment_mm, misalignment);
    }
  }
  return inv;
}

}  // namespace cisim::contact
