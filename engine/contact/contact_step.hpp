#pragma once
/// @file contact_step.hpp
/// @brief What the files of one contact load step share (internal to engine/contact): the run's
/// preallocated contact workspace, the step's context, and the stage functions.
///
/// - contact_delassus.cpp: the contact rows, W = H K^-1 H^T (with the membrane's compliance) and
///   the contact forces on the nodes;
/// - contact_newton.cpp: one iterate's check (queries, contact set, residual) and the Newton
///   update with the contact solve;
/// - contact_stability.cpp: the stability of an accepted equilibrium;
/// - contact_record.cpp: what an accepted step records;
/// - contact_static_solver.cpp: the load (and time) stepping that calls them.

#include "engine/contact/contact_static_solver.hpp"

#include "engine/beam/beam_workspace.hpp"
#include "engine/contact/contact_memory.hpp"
#include "engine/contact/coulomb_pgs.hpp"
#include "kernels/block_tridiagonal_inertia.hpp"
#include "kernels/block_tridiagonal_inverse.hpp"

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace cisim::contact_step {

/// Preallocated contact data of one run; sized once for every collision point in contact.
struct ContactWorkspace {
  CollisionPoints points;
  ProximityCache cache;
  std::vector<Eigen::Vector3d> positions_mm;
  std::vector<Eigen::Vector3d> step_start_mm;  ///< positions at the last accepted step
  std::vector<Contact> contacts;
  std::vector<Contact> detected;               ///< this iterate's query results, both surfaces, in point order
  std::vector<Contact> wall_detected, membrane_detected;
  const MembraneGeometry* membrane = nullptr;  ///< shared; null: no membrane in the scene
  std::unique_ptr<MembraneState> membrane_state;  ///< this run's compliance cache and field
  ProximityCache membrane_cache;
  std::vector<double> membrane_gap_shift;      ///< per contact: gap closed by the membrane's deflection
  ContactMemory memory;                        ///< planes met, and the warm start
  ContactMemory saved_memory;                  ///< at the last accepted step
  std::vector<int> rows;                       ///< selected block rows (free node - 1)
  std::vector<int> node_to_selected;           ///< node -> index in rows, -1 if none
  std::vector<double> inverse_blocks;          ///< 9 k^2
  kernels::InverseBlocksWorkspace inverse_ws;
  /// The scene's mu, one per contact (and per active contact: sub_friction): filled as the
  /// arrays grow, never per iterate. One value today; the solve takes one a contact.
  double friction_coefficient = 0.0;
  std::vector<double> delassus, free_displacement, friction, force;
  /// One row of W's centreline compliances, H_i K^-1 H_j^T (3 x 3, mm/N) for every contact j: the
  /// planes of one collision point share them.
  std::vector<Eigen::Matrix3d> point_compliance;
  /// Each contact's frame rows (n, t1, t2), gathered once an assembly.
  std::vector<Eigen::Matrix3d> frames;
  /// Per contact: is its block column of W made for the current factor? W is made column by
  /// column as the solve reads it: most contacts within the search margin stay open, and their
  /// columns are never read (contact_delassus.cpp).
  std::vector<char> delassus_column_ready;
  std::vector<contact::ContactStatus> status;
  /// The contacts that can press this iterate (solve_iterate_contacts) and their sub-problem.
  std::vector<int> active_set;
  std::vector<char> in_active_set;
  std::vector<double> sub_delassus, sub_free, sub_friction, sub_force;
  std::vector<contact::ContactStatus> sub_status;
  contact::PgsWorkspace pgs;
  /// W's structure for the solve's problem (DelassusStructure): the K whose factor made W (null
  /// when none does this iterate), and per problem contact its nodes, weights and frame.
  const kernels::BlockTridiagonal* delassus_stiffness = nullptr;
  contact::DelassusStructure structure;
  std::vector<int> structure_node_a, structure_node_b, all_contacts;
  std::vector<double> structure_weight_a, structure_weight_b, structure_frames;
  std::vector<double> free_increment, contact_increment;
  /// The exact step for the states a stabilised solve found (exact_step_for_states): the true
  /// tangent's factor, its free update, and the stabilised solve's forces to fall back to.
  kernels::BlockTridiagonalFactor exact_factor;
  std::vector<double> exact_free_increment, stabilised_force;
  std::vector<kernels::Block6> inertia_scratch;  ///< the stability check's Schur complement
  std::vector<double> mode;                      ///< a falling mode, 6 per free node

  ContactWorkspace(const BeamModel& model, const ContactSpec& spec, const MembraneGeometry* membrane_geometry)
      : points(sample_collision_points(model, spec.point_spacing)),
        membrane(membrane_geometry),
        memory(points.count()),
        saved_memory(points.count()),
        friction_coefficient(spec.friction) {
    const int m = points.count();  // typical most contacts; a crease adds more (ensure_capacity)
    const int nodes = model.elements.count() + 1;
    cache.reset(m);
    detected.reserve(2 * m);
    wall_detected.reserve(m);
    if (membrane) {  // a scene without a membrane allocates nothing for it
      membrane_state = std::make_unique<MembraneState>(membrane->model);
      membrane_cache.reset(m);
      membrane_detected.reserve(m);
    }
    positions_mm.resize(m);
    step_start_mm.resize(m);
    contacts.reserve(kPlanesPerPoint * m);
    rows.reserve(nodes);
    node_to_selected.assign(nodes, -1);
    inverse_blocks.resize(9 * static_cast<std::size_t>(nodes) * nodes);
    inverse_ws.reserve(nodes);
    ensure_capacity(m);
    free_increment.resize(6 * model.elements.count());
    mode.resize(6 * model.elements.count());
    inertia_scratch.resize(2);
    contact_increment.resize(6 * model.elements.count());
    exact_free_increment.resize(6 * model.elements.count());
  }

  /// Sizes the contact solve's arrays for m contacts. They grow (rarely: only when creases give
  /// points more than one plane) and never shrink, so a run allocates a few times at most.
  void ensure_capacity(int m) {
    if (static_cast<int>(status.size()) >= m) return;
    delassus.resize(9 * static_cast<std::size_t>(m) * m);
    free_displacement.resize(3 * m);
    friction.resize(m, friction_coefficient);
    force.resize(3 * m);
    status.resize(m);
    active_set.reserve(m);
    in_active_set.resize(m);
    sub_delassus.resize(9 * static_cast<std::size_t>(m) * m);
    sub_free.resize(3 * m);
    sub_friction.resize(m, friction_coefficient);
    sub_force.resize(3 * m);
    sub_status.resize(m);
    stabilised_force.resize(3 * m);
    point_compliance.resize(m);
    frames.resize(m);
    delassus_column_ready.resize(m);
    if (membrane) membrane_gap_shift.resize(m);
    structure_node_a.resize(m);
    all_contacts.reserve(m);
    structure_node_b.resize(m);
    structure_weight_a.resize(m);
    structure_weight_b.resize(m);
    structure_frames.resize(9 * static_cast<std::size_t>(m));
    pgs.reserve(m, 3);
  }
};

/// State of the current iterate: the contact-inclusive residual and the worst penetration.
struct IterateCheck {
  double residual = 0.0;
  double max_penetration_mm = 0.0;
};

struct NewtonOutcome {
  bool converged = false;
  int iterations = 0;
  int stabilised_iterations = 0;  ///< iterations whose tangent needed the walls' stiffness
  bool slow = false;              ///< the last iteration converged at a linear rate (see newton_with_contact)
  int exact_steps = 0;            ///< of them, those whose step came from the true tangent (exact_step_for_states)
  double relaxation = 1.0;        ///< the part of the update taken now
  /// The last Newton update's size before any shortening (scaled_increment: translations over the
  /// length, rotations in rad); infinite before the first.
  double last_update = std::numeric_limits<double>::infinity();
  double residual = 0.0;
  int contact_iterations = 0;
  bool contact_converged = true;
  double contact_residual = 0.0;  ///< the last contact solve's (0 with no contact)
  bool contact_loose = false;     ///< the last solve's tolerance was looser than the tight one (ContactTolerance)
  int squeezes_released = 0;        ///< points whose walls' undetermined squeeze was removed (contact_squeeze.hpp)
  double largest_squeeze_N = 0.0;   ///< the most normal force so removed at one point
  std::string reason;
};

/// Everything one Newton-contact solve of a load step needs.
struct StepContext {
  const BeamModel& model;
  const ContactSpec& spec;
  const SurfaceIndex& wall;
  const SolverSpec& solver;
  Vector6 tip_load;
  double force_scale_N;
  int rows_per_contact;
  contact::PgsOptions pgs;
  double skin_mm;
  const GuideTube* guide;  ///< the insertion tool's tube, or null
  double hold_N_mm;        ///< the stability check's penalty on held contact directions
  double step_limit_mm;  ///< the farthest a Newton update moves a node beyond the clamp's move (see contact_newton_update)
  const NodalInertia* inertia = nullptr;     ///< with `time_step`: this step is dynamic
  const TimeStep* time_step = nullptr;
  const std::vector<double>* velocity = nullptr;  ///< at the start of the time step
  bool exact_steps = true;  ///< may a slow Newton take the true tangent's step (exact_step_for_states)?
};

/// The stability of an equilibrium: the inertia of its tangent on the motions the contacts allow.
struct StabilityCheck {
  kernels::Inertia inertia;
  bool stable = true;
};

// contact_delassus.cpp
/// Weight of `node` in the contact's centreline point (0 if the contact does not touch it).
double node_weight(const Contact& c, int node);
/// The contact frame (n, t1, t2) as rows.
Eigen::Matrix3d frame_rows(const Contact& c);
/// Gathers each contact's rows of H for the Delassus assembly.
void select_rows(ContactWorkspace& cw);
/// Starts W = H K^-1 H^T for the tangent's block factor: K^-1's blocks and the frames, no column.
void prepare_delassus(ContactWorkspace& cw, const kernels::BlockTridiagonalFactor& factor);
/// W's diagonal blocks, with the membrane's compliance (after prepare_delassus).
void delassus_diagonal(ContactWorkspace& cw, int rows_per_contact);
/// W's block columns of the contacts listed, with the membrane's compliance, where not made yet.
void delassus_columns(ContactWorkspace& cw, int rows_per_contact, std::span<const int> contacts);
/// Every block column of W not made yet.
void delassus_all_columns(ContactWorkspace& cw, int rows_per_contact);
/// W = H K^-1 H^T whole (prepare_delassus, then every column).
void assemble_delassus(ContactWorkspace& cw, const kernels::BlockTridiagonalFactor& factor, int rows_per_contact);
/// The membrane's compliance between two membrane contacts' points.
Eigen::Matrix3d membrane_point_compliance(MembraneState& state, const Contact& cj, const Contact& ci);
/// A membrane field's displacement at a contact's point.
Eigen::Vector3d membrane_point_displacement(const Contact& c, const std::vector<double>& field);
/// A nodal update's motion of a contact's centreline point.
Eigen::Vector3d point_increment(const Contact& c, const std::vector<double>& d);
/// A contact's force vector from its rows' forces.
Eigen::Vector3d contact_force(const Contact& c, const double* lambda, int rows_per_contact);
// contact_squeeze.cpp
/// Keeps the least wall forces at every point pressed against two or more walls with one
/// sticking (their sum, and so the nodes' forces, unchanged), and counts the points in `out`.
void release_point_squeezes(const StepContext& ctx, ContactWorkspace& cw, NewtonOutcome& out);
/// out += sign H^T lambda: the contact forces on the nodes.
void add_contact_forces(const ContactWorkspace& cw, int rows_per_contact, double sign, std::vector<double>& out);

// contact_newton.cpp, contact_stability.cpp
/// Merges the wall's and the membrane's detections in point order.
void merge_by_point(const std::vector<Contact>& a, const std::vector<Contact>& b, std::vector<Contact>& out);
/// The gap each membrane contact's deflection closes.
void membrane_gap_shifts(ContactWorkspace& cw, int rows_per_contact);
/// A contact's gap to its surface as it is now (the membrane deflected).
double true_gap_mm(const ContactWorkspace& cw, std::size_t i);
/// Stage: residual, proximity queries, contact set and warm start of an iterate.
IterateCheck check_iterate(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor);
/// The step's exact tangent into ws: the beam's, the guide tube's and, in a time step, the inertia's.
void assemble_step_tangent(const StepContext& ctx, BeamWorkspace& ws);
/// Adds a 3 x 3 stiffness at a contact's point to the tangent.
void add_point_stiffness(const Contact& c, const Eigen::Matrix3d& nn, kernels::BlockTridiagonal& k);
/// Which contacts the walls' stabilising stiffness reaches, narrowest first.
enum class StiffnessReach {
  sticking,  ///< normal at the pressed contacts, tangential at the sticking ones
  pressed,   ///< normal and tangential at the pressed contacts
  all,       ///< at every contact within the margin
};
/// Adds the walls' stabilising stiffness eps at the contacts the reach takes in.
void add_contact_stiffness(const ContactWorkspace& cw, double eps_N_mm, bool normal, StiffnessReach reach,
                           int rows_per_contact, double friction, kernels::BlockTridiagonal& k);
/// Stage: is the accepted equilibrium stable (the falling mode into `mode` if not)?
StabilityCheck check_stability(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw,
                               std::vector<double>* mode);
/// Stage: the contact problem of the iterate (cw's W, b, mu and warm start), solved on the
/// contacts that can press: those pressed in the warm start or closed by the free update, and
/// then any that the set's forces close by more than `closing_tolerance_mm` (`rounds` of them).
/// Every contact left out is open at the solution, so it is the whole problem's solution.
contact::PgsReport solve_iterate_contacts(ContactWorkspace& cw, int rows_per_contact, const contact::PgsOptions& options,
                                          double closing_tolerance_mm, int& rounds);
/// How tightly an iterate's contact problem is solved (dimensionless, coulomb_pgs.hpp's residual).
struct ContactTolerance {
  double stop;   ///< the solve's own tolerance: looser than `tight` far from balance
  double tight;  ///< what the forces of a result are solved to
};
/// Stage: linearise, build W, solve the contact problem, update.
bool contact_newton_update(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double update_limit_mm,
                           ContactTolerance contact_tolerance, NewtonOutcome& out);
/// Newton with contact for one load (or time) step, to convergence or failure.
NewtonOutcome newton_with_contact(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor,
                                  double update_limit_mm,
                                  std::vector<double>& history);

// contact_record.cpp
/// Stage: the membrane's field, deflection and stress at an accepted step.
void record_membrane(ContactWorkspace& cw, int rows_per_contact, ContactStepRecord& rec);
/// The clamp's force on the implant, N (after evaluate_elements): the first element's less the
/// share of the contacts on it that the clamped node takes directly.
Eigen::Vector3d tool_reaction_force_N(const BeamWorkspace& ws, const ContactWorkspace& cw, int rows_per_contact);
/// Stage: the balance, force sums and contact counts of an accepted step.
void record_diagnostics(const StepContext& ctx, BeamWorkspace& ws, ContactWorkspace& cw, double load_factor,
                        ContactStepRecord& rec);

}  // namespace cisim::contact_step
