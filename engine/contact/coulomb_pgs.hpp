#pragma once
/// @file coulomb_pgs.hpp
/// @brief Frictional contact of one linearised quasi-static step: Signorini + Coulomb on the
/// Delassus operator W = H K^-1 H^T, solved by projected block Gauss-Seidel with an exact
/// minimisation on the Coulomb disk.
///
/// Problem. m contacts; a force lambda (N) produces the relative displacement
///   u = W lambda + b   (mm),
/// W (mm/N) dense, row-major, rows x rows with rows = m * rows_per_contact. Contact c owns rows
/// [k c, k c + k), k = rows_per_contact: row 0 is the normal n, rows 1 and 2 the tangents t1, t2.
/// b_n is the normal gap left if no contact force acts, b_t the tangential slip increment of the
/// step if no contact force acts. Per contact:
///   Signorini  0 <= lambda_n  _|_  u_n >= 0;
///   Coulomb    |lambda_t| <= mu lambda_n; stick (|lambda_t| < mu lambda_n) => u_t = 0;
///              slip => lambda_t = -mu lambda_n u_t / |u_t| (maximal dissipation).
/// When every mu is 0 the caller uses rows_per_contact = 1: W is m x m and no tangential unknown
/// exists at all (see rows_per_contact_for()).
///
/// Residual (dimensionless, what the tolerance is compared with). With the compliance scales
///   w_n = mean over contacts of W_nn,  w_t = mean over contacts of (W_t1t1 + W_t2t2) / 2,
///   rho_n = 1 / w_n,  rho_t = 1 / w_t,
/// the natural-map residual of contact c (in N) is
///   phi_n = min(lambda_n, rho_n u_n),
///   phi_t = lambda_t - proj_{disk(mu lambda_n)}(lambda_t - rho_t u_t),
/// which is zero exactly when contact c satisfies Signorini and Coulomb. It is divided by the
/// force scale
///   F = max( max_c |lambda_c|,  rho_n max_c max(-b_n, 0),  options.force_floor_N )
/// (the largest contact force, or the force that would close the deepest free penetration at
/// compliance w_n: tangential demand and open gaps are left out on purpose, so that a large push
/// increment or a far-away wall does not loosen the tolerance). The reported residual is
///   max_c sqrt(phi_n^2 + |phi_t|^2) / F,   and 0 when F = 0 (then lambda = 0 and phi = 0).
///
/// Sweep. Contacts are visited in index order (deterministic: same input, same bits). Visiting
/// contact c fixes the others, r = u_c - W_cc lambda_c, and solves the local 3x3 problem
/// exactly (to round-off), not by an averaged tangential diagonal:
///  - for a trial lambda_n, lambda_t(lambda_n) is the exact minimiser of
///    1/2 lt^T A lt + lt^T (r_t + W_tn lambda_n) over |lt| <= mu lambda_n, A = sym(W_tt):
///    the free minimiser if inside (stick), else the KKT point (A + gamma I) lt = -c, |lt| = R,
///    by safeguarded Newton on the secular equation in A's closed-form eigenbasis (slip);
///  - lambda_n is a root of g(n) = n - max(0, -(r_n + W_nt lt(n)) / W_nn): by secant from the
///    contact's previous lambda_n when it was pressed (continuation: this also keeps a wedged
///    contact, held shut by friction although r_n >= 0), else 0 when r_n >= 0, else by a
///    bracketed Illinois search on (0, inf). Plain alternation of normal and tangential updates
///    cycles when mu |W_nt| > W_nn, which is why the root is solved for.
/// Then u is updated with W's columns of the contact (contiguous when delassus_columns is given).
/// Frictional Gauss-Seidel can fall into a cycle (Coulomb's law is not associated): when the best
/// residual has not dropped by 1% within stall_window sweeps the relaxation is multiplied by
/// stall_damping (down to min_relaxation); the report counts these cuts.
///
/// Nonsymmetric W (the tangent of a rotating beam is slightly so): the disk problem uses
/// A = sym(W_tt) and carries the skew part S = W_tt - A in its linear term, lagged from the
/// contact's previous force. At a fixed point A lt + S lt + c = W_tt lt + c = u_t, so a converged
/// solution satisfies the law for W itself (u_t = 0 at stick, u_t = -gamma lt at slip), not for
/// its symmetric part. W_nt and W_tn enter as they are.
///
/// The residual is evaluated after every sweep on the incrementally updated u, and confirmed on
/// the exact u = W lambda + b before converged is set. The warm start's residual is checked
/// first: a warm start that already meets the tolerance returns after 0 sweeps.
///
/// Polish (subspace minimisation). Gauss-Seidel is slow where contacts are nearly redundant: a
/// beam's collision points a radius apart move almost together, and W has correlations near 1.
/// Every polish_interval sweeps the solver guesses that the current active set and stick/slip
/// states are the final ones and solves for them exactly: stick contacts get u_c = 0 (3 rows),
/// slip contacts u_n = 0 with lambda_t = mu lambda_n along the current tangential force, frictionless
/// ones u_n = 0. That square system is solved by Gaussian elimination with partial pivoting on M +
/// eps I (eps = 1e-12 of its largest diagonal, which picks a near minimum-norm solution when
/// redundant contacts make M singular). The result is kept only if it is feasible (lambda_n >= 0,
/// stick forces inside the disk) and lowers the residual; the sweeps then go on from it, so a
/// wrong guess costs time, never correctness.
///
/// Newton. Gauss-Seidel converges linearly, and slowly or not at all where contacts are wedged or
/// nearly redundant. For problems of at most newton_max_rows rows, the solve first runs a
/// semismooth Newton method on the natural map phi(lambda) = 0 of the residual above (the
/// Alart-Curnier approach, with the disk's radius mu lambda_n): each iteration takes one element of
/// phi's generalised Jacobian (rho_n W's row for a pressed normal, the identity for an open one;
/// rho_t W's rows at stick; at slip the derivative of lambda_t - mu lambda_n z / |z|,
/// z = lambda_t - rho_t u_t), solves with it by dense Gaussian elimination, and backtracks until
/// |phi|^2 falls by the Armijo factor. Redundant contacts (several points on one element, the
/// planes of a crease) make that Jacobian singular: its diagonal gets a Levenberg-Marquardt shift
/// proportional to the current residual, which vanishes as Newton converges, and which grows
/// 100-fold when the line search fails (newton_shift_retries times) before Newton gives up.
/// Problems of more than newton_max_rows rows (and at most newton_late_max_rows) get Newton only
/// after the sweeps, from their forces, when the sweeps did not meet the tolerance. Its best iterate, put on the cone, replaces the warm start
/// if it lowers the residual; the sweeps then only run if it has not met the tolerance, so
/// Newton's failures cost time, never correctness.
///
/// No allocation inside solve_contact_pgs(): the caller owns the force and status spans and a
/// PgsWorkspace, which grows only when it is smaller than the problem (reserve() it once for the
/// largest contact count and it never allocates again).

#include "kernels/block_tridiagonal.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cisim::contact {

/// Status of one contact in a solution.
enum class ContactStatus : std::uint8_t {
  separated,  ///< lambda_n == 0: no force
  stick,      ///< pressed, |lambda_t| strictly inside the disk mu lambda_n
  slip,       ///< pressed, on the disk's boundary; also every pressed frictionless contact
};

/// Where W comes from, when it is W = C K^-1 C^T of a beam (no membrane contact in the problem):
/// K block tridiagonal, 6 dofs a free node; contact c's rows of C are its frame's rows times its
/// centreline point's weights on the translations of (at most) two consecutive free nodes. With
/// it, Newton's step solves an augmented banded system in node order, O(n) instead of a dense
/// O(rows^3) LU (coulomb_newton_banded.cpp). Every span has one entry a contact (frames 9, row-major).
struct DelassusStructure {
  const kernels::BlockTridiagonal* stiffness = nullptr;  ///< K, whose factor made W
  std::span<const int> node_a;         ///< free node of the weight weight_a, -1 for the clamp
  std::span<const int> node_b;         ///< free node of weight_b, node_a + 1
  std::span<const double> weight_a, weight_b;
  std::span<const double> frames;      ///< (n; t1; t2), 9 doubles a contact
};

/// Read-only view of one step's contact problem (nothing is copied).
struct ContactProblem {
  int contacts = 0;                              ///< m
  int rows_per_contact = 3;                      ///< 3 (n, t1, t2) or 1 (normal only, every mu = 0)
  std::span<const double> delassus_mm_per_N;     ///< W, rows x rows, row-major
  std::span<const double> free_displacement_mm;  ///< b, rows values
  std::span<const double> friction;              ///< mu, m values, >= 0
  /// Optional W^T, row-major (W's columns contiguous), for the sweeps' column updates; pass W
  /// itself when W is symmetric. Empty: W's columns are read with a stride of rows (slower for
  /// large m, same result bit for bit when W^T is W's exact transpose).
  std::span<const double> delassus_columns_mm_per_N = {};
  /// Optional: W's structure, for Newton's steps in O(n) (null: the dense LU alone).
  const DelassusStructure* structure = nullptr;
  /// Number of rows (unknowns).
  int rows() const { return contacts * rows_per_contact; }
};

/// Rows per contact for these friction coefficients: 1 when every mu is 0, else 3.
int rows_per_contact_for(std::span<const double> friction);

/// Solver settings (the tolerance and the cap come from the scene).
struct PgsOptions {
  double tolerance = 1e-8;    ///< on the dimensionless residual defined in this file's header
  int max_iterations = 500;   ///< sweeps over all contacts
  double relaxation = 1.0;    ///< (over-)relaxation of each block update at the start, in (0, 2)
  int stall_window = 10;      ///< sweeps without a 1% drop of the best residual before damping; 0: never damp
  double stall_damping = 0.7; ///< factor on the relaxation at each stall, in (0, 1)
  double min_relaxation = 0.05;  ///< the damping stops here
  double force_floor_N = 0.0; ///< lower bound of the residual's force scale F
  /// Every this many sweeps, try an exact solve on the current active set (see polish below);
  /// 0: pure Gauss-Seidel.
  int polish_interval = 8;
  int polish_max_rows = 240;  ///< skip the polish when the active set has more rows than this
  /// Semismooth Newton iterations tried before any sweep (see "Newton" above); 0: none.
  int newton_max_iterations = 40;
  int newton_max_rows = 240;  ///< Newton first for problems of at most this many rows (dense LU)
  /// Larger problems, up to this many rows, get Newton after the sweeps when those did not
  /// converge: its O(rows^3) LU is then paid only where the sweeps failed.
  int newton_late_max_rows = 600;
  /// Levenberg-Marquardt shift of the Newton Jacobian's diagonal per unit of the current
  /// residual, capped at newton_max_shift (the Jacobian's rows are rho W or the identity: of order one).
  double newton_shift_per_residual = 0.1;
  double newton_max_shift = 1e-2;
  int newton_shift_retries = 3;  ///< times a failed line search retries with a 100x larger shift
  /// Run Newton (toward 1e-4 of the tolerance) even when the warm start already meets the
  /// tolerance: an outer Newton whose contact forces must keep improving as its residual falls.
  bool refine_converged = false;
};

/// What a solve did. hit_iteration_cap is never silent: the caller must look at it.
struct PgsReport {
  int iterations = 0;              ///< sweeps done (0 when the warm start already met the tolerance)
  bool converged = false;          ///< residual <= tolerance on the exact u = W lambda + b
  bool hit_iteration_cap = false;  ///< stopped at max_iterations without converging
  bool non_finite = false;         ///< a NaN or infinity appeared; lambda is then meaningless
  double initial_residual = 0.0;   ///< residual of the warm start
  double residual = 0.0;           ///< final residual
  double force_scale_N = 0.0;      ///< F of the final residual
  double final_relaxation = 1.0;   ///< relaxation in use at the end (below the option after stalls)
  int relaxation_cuts = 0;         ///< times a stall damped the relaxation
  int polishes_accepted = 0;       ///< active-set solves that lowered the residual and were kept
  /// Non-empty: the problem as posed has no solve here (problem_error, with the solver's prefix);
  /// nothing was solved. Set by the Newton-contact iterate's own callers, which do not throw.
  std::string refused;
  int newton_iterations = 0;       ///< semismooth Newton iterations before the sweeps
  int separated = 0;               ///< contacts by status in the final solution
  int stick = 0;
  int slip = 0;
};

/// Caller-owned scratch of a solve: u and the per-contact block factors.
struct PgsWorkspace {
  std::vector<double> displacement_mm;  ///< u = W lambda + b, maintained during the sweeps
  std::vector<double> block;            ///< per contact: 1 / W_nn, eigen-decomposition of sym(W_tt)
  std::vector<double> polish_matrix, polish_rhs, polish_force, polish_displacement;  ///< active-set solve
  std::vector<int> polish_unknown_row;  ///< for each unknown of the active-set solve: its row
  std::vector<int> polish_state;        ///< per contact: 0 inactive, 1 stick, 2 slip
  std::vector<double> polish_direction; ///< per slip contact: mu times the unit slip-force direction
  std::vector<double> newton_matrix;    ///< the Newton step's generalised Jacobian, rows x rows
  std::vector<double> newton_force, newton_displacement, newton_residual, newton_step, newton_trial_force,
      newton_trial_displacement, newton_best_force, newton_step_displacement;  ///< rows values each: iterate, its u, phi, step, ...
  std::vector<int> newton_coupled_row;  ///< the Jacobian's rows that are not unit rows (open contacts')
  /// The banded Newton step's (coulomb_newton_banded.cpp): the augmented matrix in band storage,
  /// its right-hand side, per row its unknown's position, per contact its Jacobian blocks.
  std::vector<double> banded_matrix, banded_rhs, newton_blocks;
  std::vector<int> banded_position, banded_anchor_start;
  /// Reserves room for problems up to this size, so that later solves never allocate.
  void reserve(int contacts, int rows_per_contact);
};

/// Why solve_contact_pgs cannot take `problem`: sizes, a negative or non-finite mu, mu > 0 in the
/// 1-row layout, or a diagonal entry of W <= 0 (an indefinite tangent makes W lose definiteness);
/// empty when it can. Callers that must not throw check this first.
[[nodiscard]] std::string problem_error(const ContactProblem& problem);

/// Solves the step's contact problem in place: force_N (rows values) holds the warm start on entry
/// (last step's forces, remapped, or zeros) and the solution on exit; status gets m values; u
/// (= W lambda + b, exact) is left in workspace.displacement_mm. Throws std::invalid_argument on
/// inconsistent sizes, a negative or non-finite mu, mu > 0 in the 1-row layout, a diagonal entry
/// of W <= 0, or options out of range. A NaN or infinity in b, W or the warm start is reported
/// (non_finite), not thrown.
[[nodiscard]] PgsReport solve_contact_pgs(const ContactProblem& problem, const PgsOptions& options,
                                          std::span<double> force_N, std::span<ContactStatus> status,
                                          PgsWorkspace& workspace);

/// u = W lambda + b (rows values) into displacement_mm.
void relative_displacement(const ContactProblem& problem, std::span<const double> force_N,
                           std::span<double> displacement_mm);

/// The dimensionless residual defined above, for forces with their displacement u = W lambda + b.
double complementarity_residual(const ContactProblem& problem, std::span<const double> force_N,
                                std::span<const double> displacement_mm, double force_floor_N = 0.0);

/// Status of one contact from its force: separated if lambda_n <= 0, stick if
/// |lambda_t| < (1 - 1e-10) mu lambda_n, else slip.
ContactStatus classify_contact(double normal_force_N, double tangential_force_N, double mu);

/// Violations of Signorini and Coulomb by a given solution (0 for an exact one). Stick and slip
/// are told apart by classify_contact().
struct ContactInvariants {
  double max_penetration_mm = 0.0;         ///< max -min(u_n, 0)
  double max_negative_force_N = 0.0;       ///< max -min(lambda_n, 0)
  double max_complementarity_N_mm = 0.0;   ///< max |lambda_n u_n|
  double max_cone_violation_N = 0.0;       ///< max (|lambda_t| - mu lambda_n), 0 if inside (mu = 0 too)
  double max_stick_slip_mm = 0.0;          ///< max |u_t| at stick contacts
  double max_slip_misalignment_mm = 0.0;   ///< max |u_t| + u_t . lambda_t / |lambda_t| at slip contacts
                                           ///< with lambda_t != 0 (0 iff u_t is along -lambda_t)
  int separated = 0;
  int stick = 0;
  int slip = 0;
};

/// Evaluates the invariants of force_N; writes u = W lambda + b into displacement_mm (rows values).
ContactInvariants evaluate_contact_invariants(const ContactProblem& problem, std::span<const double> force_N,
                                              std::span<double> displacement_mm);

}  // namespace cisim::contact
