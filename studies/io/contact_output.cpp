/// @file contact_output.cpp
/// @brief Layout of the contact-solve HDF5 file: /centreline as in the static file,
/// /load_history with the clamp's motion and reaction, /contact with the per-step Signorini,
/// Coulomb and balance diagnostics and the final contacts, /solver; every dataset with `units`
/// and a one-line `description`.

#include "studies/io/contact_output.hpp"

#include "studies/io/h5_file.hpp"
#include "studies/io/h5_layout.hpp"

#include <algorithm>
#include <limits>
#include <vector>

namespace cisim {
namespace {

using h5_layout::append;
using h5_layout::put;
using h5_layout::put_rows;

/// The writer stores int32: query counts are clamped rather than wrapped, in the unlikely case
/// that one step makes more than 2^31 of them.
int to_int32(long long count) {
  return static_cast<int>(std::clamp<long long>(count, std::numeric_limits<int>::min(),
                                                std::numeric_limits<int>::max()));
}

/// /load_history: the load and the clamp, one row per accepted load step.
void write_load_history(h5::Writer& out, const BeamScene& scene, const std::vector<ContactStepRecord>& steps) {
  h5_layout::LoadHistory history;
  std::vector<double> base_position, push_force, reaction_force, reaction_moment;
  for (const ContactStepRecord& step : steps) {
    history.add(step.load_factor, step.tip_position_mm, scene.load, step.newton_iterations, step.final_residual,
                step.cuts_before);
    append(base_position, step.base_position_mm);
    push_force.push_back(1e3 * push_force_N(step, scene.base));
    append(reaction_force, 1e3 * step.base_reaction_force_N);
    append(reaction_moment, 1e3 * step.base_reaction_moment_N_mm);
  }
  history.write(out, "tip loads and base displacement",
                "relative out-of-balance force, contact included, at which each step was accepted");
  put_rows(out, "/load_history/base_position", base_position, 3, "mm",
           "clamped base node position at each accepted step, x y z");
  put(out, "/load_history/push_force", push_force, "mN",
      "force the tool pushes the implant with along the base axis: base_reaction_force . base axis, "
      "positive forward");
  put_rows(out, "/load_history/base_reaction_force", reaction_force, 3, "mN",
           "force the clamp exerts on the implant at each accepted step, x y z");
  put_rows(out, "/load_history/base_reaction_moment", reaction_moment, 3, "mN*mm",
           "moment the clamp exerts on the implant about the base node at each accepted step, x y z");
}

/// /contact, per step: how many contacts, how the contact solve went, what the walls carry.
void write_contact_counts(h5::Writer& out, const std::vector<ContactStepRecord>& steps) {
  std::vector<int> contacts, stick, slip, solver_iterations, solver_converged, made, skipped;
  std::vector<double> solver_residual;
  for (const ContactStepRecord& step : steps) {
    contacts.push_back(step.contacts);
    stick.push_back(step.stick);
    slip.push_back(step.slip);
    solver_iterations.push_back(step.contact_iterations);
    solver_converged.push_back(step.contact_converged ? 1 : 0);
    solver_residual.push_back(step.contact_residual);
    made.push_back(to_int32(step.queries_made));
    skipped.push_back(to_int32(step.queries_skipped));
  }
  put(out, "/contact/contacts", contacts, "1", "contacts carrying a force at the end of each accepted step");
  put(out, "/contact/stick", stick, "1", "of those, contacts that stick (inside the friction cone)");
  put(out, "/contact/slip", slip, "1", "of those, contacts that slip (on the friction cone)");
  put(out, "/contact/solver_iterations", solver_iterations, "1",
      "Gauss-Seidel sweeps of the contact solver, summed over the step's contact solves");
  put(out, "/contact/solver_converged", solver_converged, "1",
      "1 when every contact solve of the step met its tolerance, else 0");
  put(out, "/contact/solver_residual", solver_residual, "1",
      "relative complementarity residual of the step's last contact solve");
  put(out, "/contact/queries_made", made, "1", "wall proximity queries made during the step");
  put(out, "/contact/queries_skipped", skipped, "1",
      "wall proximity queries skipped during the step because the point was provably far");
}

/// /contact, per step: the walls' forces and the balance, Signorini and Coulomb checks.
void write_contact_forces(h5::Writer& out, const std::vector<ContactStepRecord>& steps) {
  std::vector<double> wall_force, normal_force, friction_force, force_balance, moment_balance;
  std::vector<double> penetration, cone_violation;
  for (const ContactStepRecord& step : steps) {
    append(wall_force, 1e3 * step.wall_force_N);
    normal_force.push_back(1e3 * step.wall_normal_force_N);
    friction_force.push_back(1e3 * step.wall_friction_force_N);
    force_balance.push_back(step.force_balance);
    moment_balance.push_back(step.moment_balance);
    penetration.push_back(step.max_penetration_mm);
    cone_violation.push_back(step.max_cone_violation);
  }
  put_rows(out, "/contact/wall_force", wall_force, 3, "mN",
           "sum of the walls' forces on the implant at each accepted step, x y z");
  put(out, "/contact/wall_normal_force", normal_force, "mN", "sum of the contacts' normal force magnitudes");
  put(out, "/contact/wall_friction_force", friction_force, "mN", "sum of the contacts' friction force magnitudes");
  put(out, "/contact/force_balance", force_balance, "1",
      "|base reaction + tip force + wall forces| over the force scale");
  put(out, "/contact/moment_balance", moment_balance, "1",
      "|moments of the same about the base| over force scale x length");
  put(out, "/contact/max_penetration", penetration, "mm", "largest -gap over the contacts, 0 when none penetrates");
  put(out, "/contact/max_cone_violation", cone_violation, "1",
      "largest |friction force| - mu |normal force| over the contacts, over the force scale");
}

/// /contact/membrane_*, per step, and /membrane/displacement at the end: only with a membrane.
void write_membrane(h5::Writer& out, const ContactStaticResult& result) {
  std::vector<double> force, normal_force, largest, deflection, stress;
  std::vector<int> contacts, made, skipped;
  for (const ContactStepRecord& step : result.steps) {
    append(force, 1e3 * step.membrane_force_N);
    normal_force.push_back(1e3 * step.membrane_normal_force_N);
    largest.push_back(1e3 * step.membrane_max_contact_force_N);
    deflection.push_back(1e3 * step.membrane_max_deflection_mm);
    stress.push_back(1e3 * step.membrane_max_stress_MPa);
    contacts.push_back(step.membrane_contacts);
    made.push_back(static_cast<int>(step.membrane_queries_made));
    skipped.push_back(static_cast<int>(step.membrane_queries_skipped));
  }
  put_rows(out, "/contact/membrane_force", force, 3, "mN", "sum of the membrane's forces on the implant, x y z");
  put(out, "/contact/membrane_normal_force", normal_force, "mN", "sum of the membrane contacts' normal forces");
  put(out, "/contact/membrane_max_contact_force", largest, "mN", "largest force of one membrane contact");
  put(out, "/contact/membrane_max_deflection", deflection, "um", "largest displacement of the membrane");
  put(out, "/contact/membrane_max_stress", stress, "kPa", "largest von Mises stress of the membrane");
  put(out, "/contact/membrane_contacts", contacts, "1", "membrane contacts carrying a force");
  put(out, "/contact/membrane_queries_made", made, "1", "membrane proximity queries made during the step");
  put(out, "/contact/membrane_queries_skipped", skipped, "1", "membrane proximity queries skipped (provably far)");
  put_rows(out, "/membrane/displacement", result.membrane_displacement, 6, "mm, rad",
           "membrane vertices' displacement at the last step: u_x u_y u_z (mm), theta_x theta_y theta_z (rad)");
  const MembraneCounters& c = result.membrane_counters;
  out.write_attribute("/membrane", "idle_steps", static_cast<std::int64_t>(c.idle_steps));
  out.write_attribute("/membrane", "active_steps", static_cast<std::int64_t>(c.active_steps));
  out.write_attribute("/membrane", "column_solves", static_cast<std::int64_t>(c.column_solves));
  out.write_attribute("/membrane", "column_hits", static_cast<std::int64_t>(c.column_hits));
  out.write_attribute("/membrane", "field_solves", static_cast<std::int64_t>(c.field_solves));
}

/// /contact/final_*: one row per contact of the final state.
void write_final_contacts(h5::Writer& out, const std::vector<ContactForce>& contacts) {
  std::vector<double> position, normal, force, normal_force, gap;
  std::vector<int> point, slipping, surface;
  for (const ContactForce& c : contacts) {
    point.push_back(c.point);
    surface.push_back(static_cast<int>(c.surface));
    append(position, c.position_mm);
    append(normal, c.normal);
    append(force, 1e3 * c.force_N);
    normal_force.push_back(1e3 * c.normal_force_N);
    gap.push_back(c.gap_mm);
    slipping.push_back(c.slipping ? 1 : 0);
  }
  put(out, "/contact/final_point", point, "1", "collision point index of each final contact");
  put_rows(out, "/contact/final_position", position, 3, "mm",
           "centreline position of each final contact's collision point, x y z");
  put_rows(out, "/contact/final_normal", normal, 3, "1", "unit wall normal at each final contact, toward the lumen");
  put_rows(out, "/contact/final_force", force, 3, "mN", "wall's force on the implant at each final contact, x y z");
  put(out, "/contact/final_normal_force", normal_force, "mN", "normal force magnitude at each final contact");
  put(out, "/contact/final_gap", gap, "mm", "gap (signed distance minus local radius) at each final contact");
  put(out, "/contact/final_slipping", slipping, "1", "1 when the final contact slips, 0 when it sticks");
  put(out, "/contact/final_surface", surface, "1", "0: a wall contact, 1: a membrane contact");
}

/// /solver: the residual after every Newton iteration, and the solve time.
void write_solver(h5::Writer& out, const ContactStaticResult& result) {
  put(out, "/solver/residual_history", result.residual_history, "1",
      "relative residual after every Newton iteration, in order, cut attempts included");
  out.write_attribute("/solver", "solve_time_ms", result.solve_time_ms);
  // Why it failed, by kind (SolveFailureKind; "none" when it converged), for scripts to count.
  out.write_attribute("/solver", "failure_kind", std::string(failure_kind_name(result.failure.kind)));
}

}  // namespace

double push_force_N(const ContactStepRecord& step, const BaseSpec& base) {
  return step.base_reaction_force_N.dot(base.axis);
}

void write_contact_groups(h5::Writer& out, const BeamScene& scene, const ContactStaticResult& result) {
  out.write_attribute("/", "collision_points", result.collision_points);
  h5_layout::write_centreline(out, result.final_state);
  write_load_history(out, scene, result.steps);
  write_contact_counts(out, result.steps);
  write_contact_forces(out, result.steps);
  write_final_contacts(out, result.final_contacts);
  if (result.has_membrane) write_membrane(out, result);
  write_solver(out, result);
}

void write_contact_result(const std::string& path, const BeamScene& scene, const ContactStaticResult& result,
                          const std::string& resolved_scene_toml, const std::string& build_info) {
  h5::Writer out = h5::Writer::create(path);
  h5_layout::write_root_attributes(out, scene, h5_layout::status_text(result.converged, describe(result.failure)),
                                   resolved_scene_toml, build_info);
  write_contact_groups(out, scene, result);
  out.commit();
}

}  // namespace cisim
