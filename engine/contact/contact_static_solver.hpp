#pragma once
/// @file contact_static_solver.hpp
/// @brief Quasi-static equilibrium of the implant against rigid walls: load steps (tip loads and
/// a prescribed motion of the clamp), each solved by Newton's method coupled with a frictional
/// contact solve (Signorini + Coulomb, projected Gauss-Seidel on the Delassus operator).
///
/// One Newton iteration: evaluate the beam's out-of-balance force r at the iterate; query the
/// walls at the collision points (skipping those provably far); factorise the block-tridiagonal
/// tangent K; take the free update dq_f = -K^-1 r; build W = H K^-1 H^T from selected blocks of
/// K^-1 (O(n + m^2), kernels/block_tridiagonal_inverse.hpp) and b = gap + H dq_f (normal) or
/// slip-since-step-start + H dq_f (tangential); solve for the contact forces lambda; update by
/// dq = dq_f + K^-1 H^T lambda, shortened so that no node moves farther than the search margin plus
/// the clamp's move in the load step (walls are known only within the margin). "coupled" mode iterates until the residual r - H^T lambda, the
/// contact solve and the gaps all converge; "single_linearisation" does one iteration per load
/// step (SOFA's scheme), whose error a test measures.

#include "engine/beam/beam_model.hpp"
#include "engine/beam/guide_tube.hpp"
#include "engine/beam/inertia.hpp"
#include "engine/beam/static_solver.hpp"
#include "engine/contact/collision_points.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/membrane/membrane_geometry.hpp"
#include "engine/membrane/membrane_state.hpp"
#include "engine/scene/scene.hpp"

#include <functional>
#include <span>
#include <string>
#include <vector>

namespace cisim {

/// One accepted load step, with the diagnostics that show Signorini, Coulomb and balance held.
struct ContactStepRecord {
  double load_factor = 0.0;
  Eigen::Vector3d base_position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_position_mm = Eigen::Vector3d::Zero();
  int newton_iterations = 0;
  int stabilised_iterations = 0;          ///< of them, those whose tangent needed the walls' stiffness
  double final_residual = 0.0;            ///< relative out-of-balance force, contact included
  int cuts_before = 0;
  int contacts = 0;                       ///< contacts carrying a force
  int stick = 0, slip = 0;
  int contact_iterations = 0;             ///< Gauss-Seidel sweeps, summed over the step's solves
  bool contact_converged = true;          ///< every contact solve of the step met its tolerance
  double contact_residual = 0.0;          ///< complementarity residual of the last contact solve
  Eigen::Vector3d wall_force_N = Eigen::Vector3d::Zero();  ///< sum of the walls' forces on the implant
  double wall_normal_force_N = 0.0;       ///< sum of the normal force magnitudes
  double wall_friction_force_N = 0.0;     ///< sum of the friction force magnitudes
  Eigen::Vector3d base_reaction_force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_reaction_moment_N_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d guide_force_N = Eigen::Vector3d::Zero();      ///< the guide tube's force on the implant (zero without one)
  Eigen::Vector3d guide_moment_N_mm = Eigen::Vector3d::Zero();  ///< ... and its moment about the base
  int guide_held_nodes = 0;               ///< free nodes inside the guide
  bool dynamic = false;                   ///< an implicit time step with the implant's inertia
  double time_step_s = 0.0;               ///< its length (0 for a quasi-static step)
  double kinetic_energy_mJ = 0.0;         ///< at the end of the step (0 for a quasi-static one)
  double max_speed_mm_s = 0.0;            ///< fastest node at the end of the step
  // The energy audit (energy_ledger.hpp), N mm = mJ.
  double input_work_mJ = 0.0;     ///< the clamp's and the tip loads' work since the start
  double initial_energy_mJ = 0.0; ///< the energy held at the start (a pre-curved array in its tube)
  double stored_energy_mJ = 0.0;  ///< held now: the implant's strain, the guide's and the membrane's, the motion's
  double force_balance = 0.0;   ///< |reaction + tip load + wall, membrane and guide forces| / force scale
  double moment_balance = 0.0;  ///< the same for moments about the base, over force scale x length
  double max_penetration_mm = 0.0;        ///< max(-gap) over the contacts, 0 if none penetrates
  double max_cone_violation = 0.0;        ///< max(|lambda_t| - mu lambda_n) / force scale
  long long queries_made = 0;             ///< proximity queries in this step
  long long queries_skipped = 0;          ///< ... skipped because the point was provably far
  // The basilar membrane (all zero when the scene has none). Its forces are in the balance
  // above, not in the wall's sums.
  int membrane_contacts = 0;                ///< membrane contacts carrying a force
  Eigen::Vector3d membrane_force_N = Eigen::Vector3d::Zero();  ///< sum of its forces on the implant
  double membrane_normal_force_N = 0.0;     ///< sum of its normal force magnitudes
  double membrane_max_contact_force_N = 0.0;  ///< largest force of one membrane contact (magnitude)
  double membrane_max_deflection_mm = 0.0;  ///< largest displacement of a membrane vertex
  double membrane_max_stress_MPa = 0.0;     ///< largest von Mises stress, top or bottom surface
  long long membrane_queries_made = 0;      ///< proximity queries of the membrane in this step
  long long membrane_queries_skipped = 0;
};

/// A contact of the final state, for output.
struct ContactForce {
  int point = -1;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  ///< on the centreline
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();      ///< the wall's force on the implant
  double normal_force_N = 0.0;
  double gap_mm = 0.0;
  bool slipping = false;
  ContactSurface surface = ContactSurface::wall;
};

/// A loss of stability: the equilibrium found stops being a minimum of the energy (the tangent,
/// with the pressed contacts held, has a negative eigenvalue), located by bisecting the load step.
struct StabilityLoss {
  double load_factor = 0.0;                   ///< the first unstable equilibrium found
  double stable_load_factor = 0.0;            ///< the last stable one
  Eigen::Vector3d base_reaction_force_N = Eigen::Vector3d::Zero();  ///< at the last stable one
  double wall_normal_force_N = 0.0;           ///< ... and the walls' normal forces then
  double lowest_pivot = 0.0;                  ///< the tangent's most negative pivot eigenvalue, N/mm
  int mode_node = 0;                          ///< the node the falling mode moves most
  Eigen::Vector3d mode_direction = Eigen::Vector3d::Zero();  ///< ... and its direction (unit)
};

/// Everything a contact solve produces.
struct ContactStaticResult {
  bool converged = false;      ///< every step solved (up to the observer's stop, if any)
  bool stopped = false;        ///< the observer stopped the solve before the last step
  SolveFailure failure;        ///< kind none when converged (describe() gives the words)
  BeamState final_state;
  std::vector<ContactStepRecord> steps;
  std::vector<double> residual_history;
  std::vector<ContactForce> final_contacts;
  int collision_points = 0;
  double solve_time_ms = 0.0;
  int quasi_static_steps = 0;  ///< accepted equilibrium steps
  int dynamic_steps = 0;       ///< accepted implicit time steps
  int dynamic_episodes = 0;    ///< times the solve went dynamic because no equilibrium was near
  double dynamic_time_ms = 0.0;  ///< wall time spent in dynamic steps (accepted or not)
  int stability_checks = 0;    ///< equilibria whose stability was checked
  long long newton_iterations_attempted = 0;  ///< Newton iterations of every attempt, kept or undone
  long long newton_budget = 0;  ///< ... of at most this many (SolverSpec's work budget)
  int force_cap_cuts = 0;      ///< steps halved because the tool's force overshot its cap (LoadSpec)
  /// Quasi-static steps shortened so that the predictor carries no point through a wall it has
  /// seen ahead (load_stepping.cpp, wall_safe_move_mm).
  int steps_shortened_before_walls = 0;
  /// Proximity queries of the start, before any step (which the steps' records do not count): one
  /// per collision point and surface, for the first step's shortening.
  long long start_queries = 0;
  /// Equilibrium steps halved because their state held more energy than the ledger's work in
  /// (load_stepping.cpp, accept_step: the ledger's error is the step's length times its change of force).
  int energy_cuts = 0;
  int energy_checks = 0;       ///< accepted states whose energy was audited (plausibility.hpp)
  double max_energy_ratio = 0.0;  ///< the largest energy held (beyond the start's) over the work put in
  /// Newton iterates of the accepted steps at which a point's undetermined squeeze between walls
  /// was removed (contact_squeeze.hpp), and the most normal force so removed at one point.
  long long squeezes_released = 0;
  double largest_squeeze_N = 0.0;
  std::vector<StabilityLoss> stability_losses;  ///< every loss of stability, in order
  bool has_membrane = false;          ///< the solve had a membrane to meet
  MembraneCounters membrane_counters; ///< its work, and the increments that needed none
  /// The membrane's displacement at the last accepted step (kShellDofs per vertex; empty without one).
  std::vector<double> membrane_displacement;
};

/// What an observer sees after each accepted load step: its record and the nodes' positions.
struct AcceptedStep {
  const ContactStepRecord& record;
  std::span<const double> x_mm, y_mm, z_mm;  ///< node positions, base (0) to tip
  /// The membrane's displacement at this step (kShellDofs per vertex); empty without a membrane.
  std::span<const double> membrane_displacement = {};
};

/// Called after each accepted step; false stops the solve there (ContactStaticResult::stopped).
using StepObserver = std::function<bool(const AcceptedStep&)>;

/// Solves the scene's load steps against `wall` and, when given, the basilar membrane: its
/// triangles are a second contact surface whose compliance adds to the Delassus operator and
/// whose deflection enters the gaps (engine/membrane). A step that cannot converge is halved up to
/// max_step_cuts times; a solve whose accepted steps all stay below 1/64 of the nominal increment
/// for 16 steps in a row ends as failed too ("creep"), with the last failure's reason. With
/// solver.dynamics, a step that still fails after kCutsBeforeDynamics cuts goes on as implicit time
/// steps with the implant's inertia (inertia.hpp) from the last equilibrium at rest; once no node
/// moves faster than settle_speed_mm_s, after at least 5 damping times, and the time step has grown
/// back to 1/16 of the nominal increment's time (or 100 slow steps have passed), the quasi-static
/// steps resume. An episode of 2000 steps, a 25th episode or 6000 time steps in all end the solve
/// as failed, with the reason. With solver.stability_check, every equilibrium is checked for stability
/// (kernels/block_tridiagonal_inertia.hpp: the symmetric tangent with the pressed contacts, and the
/// sticking ones' tangential directions, held by a stiff penalty); an unstable one is not accepted:
/// the step is bisected to the loss of stability, which is recorded, and the solve goes on
/// dynamically from the state pushed a little along the falling mode. Dynamic steps adapt their length (halved on failure, doubled after easy ones, at most
/// the nominal increment's time) and do not count toward creep. `guide`,
/// when given, holds the part of the implant inside the insertion tool's tube (guide_tube.hpp).
ContactStaticResult solve_contact_static(const BeamModel& model, const LoadSpec& load, const SolverSpec& solver,
                                         const ContactSpec& contact, const SurfaceIndex& wall,
                                         const StepObserver& observer = {},
                                         const MembraneGeometry* membrane = nullptr,
                                         const GuideTube* guide = nullptr);

}  // namespace cisim
