/// @file insertion_output.cpp
/// @brief Layout of /insertion: per-increment series and the summary attributes.

#include "studies/io/insertion_output.hpp"

#include "studies/io/contact_output.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/io/h5_layout.hpp"
#include "studies/io/paraview_frames.hpp"
#include "studies/io/run_quantities.hpp"

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace cisim {
namespace {

using h5_layout::append;
using h5_layout::put;
using h5_layout::put_rows;

/// One column of /insertion that is not a scalar quantity (run_quantities.hpp holds those): its
/// name, units and description, and how an increment gives it.
template <class T>
struct Column {
  const char* name;
  const char* units;
  const char* description;
  T (*value)(const InsertionIncrement&);
};

using I = const InsertionIncrement&;
const Column<int> kCountColumns[] = {
    {"contacts", "1", "contacts carrying a force", [](I i) { return i.contacts; }},
    {"newton_iterations", "1", "Newton iterations of the increment's last solve", [](I i) { return i.newton_iterations; }},
    {"contact_sweeps", "1", "Gauss-Seidel sweeps over the increment's contact solves",
     [](I i) { return i.contact_iterations; }},
    {"queries_made", "1", "proximity queries made in the increment", [](I i) { return static_cast<int>(i.queries_made); }},
    {"queries_skipped", "1", "proximity queries skipped (point provably far)",
     [](I i) { return static_cast<int>(i.queries_skipped); }},
    {"dynamic", "1", "1: an implicit time step with the implant's inertia (no equilibrium was near); 0: an equilibrium",
     [](I i) { return i.dynamic ? 1 : 0; }},
};
const Column<Eigen::Vector3d> kVectorColumns[] = {
    {"wall_force", "mN", "resultant of the walls' forces on the implant, x y z", [](I i) -> Eigen::Vector3d {
       return 1e3 * i.wall_force_N;
     }},
    {"tip_position", "mm", "tip node position, x y z", [](I i) { return i.tip_position_mm; }},
};

/// Writes one column of every increment.
template <class T>
void write_column(h5::Writer& out, const Column<T>& c, const std::vector<InsertionIncrement>& increments) {
  const std::string path = std::string("/insertion/") + c.name;
  if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
    std::vector<double> rows;
    rows.reserve(3 * increments.size());
    for (const InsertionIncrement& i : increments) append(rows, c.value(i));
    put_rows(out, path, rows, 3, c.units, c.description);
  } else {
    std::vector<T> values;
    values.reserve(increments.size());
    for (const InsertionIncrement& i : increments) values.push_back(c.value(i));
    put(out, path, values, c.units, c.description);
  }
}

/// Writes one scalar quantity of every increment.
void write_quantity(h5::Writer& out, const IncrementQuantity& q, const std::vector<InsertionIncrement>& increments) {
  std::vector<double> values;
  values.reserve(increments.size());
  for (const InsertionIncrement& i : increments) values.push_back(q.value(i));
  put(out, "/insertion/" + std::string(q.name), values, std::string(q.units), std::string(q.description));
}

/// /insertion/membrane_*: the membrane's series, written only when the scene has a membrane.
void write_membrane_increments(h5::Writer& out, const std::vector<InsertionIncrement>& increments) {
  for (const IncrementQuantity& q : increment_quantities())
    if (q.membrane_only) write_quantity(out, q, increments);
  std::vector<int> contacts;
  for (const InsertionIncrement& i : increments) contacts.push_back(i.membrane_contacts);
  put(out, "/insertion/membrane_contacts", contacts, "1", "membrane contacts carrying a force");
}

/// /insertion/*: one row per accepted push increment.
void write_increments(h5::Writer& out, const std::vector<InsertionIncrement>& increments) {
  for (const IncrementQuantity& q : increment_quantities())
    if (!q.membrane_only) write_quantity(out, q, increments);
  for (const auto& c : kCountColumns) write_column(out, c, increments);
  for (const auto& c : kVectorColumns) write_column(out, c, increments);
}

/// /stability/*: every loss of stability the solve met, in order.
void write_stability(h5::Writer& out, const ContactStaticResult& solve, double target_depth_mm) {
  std::vector<double> depth, stable_depth, force, wall, pivot, direction;
  std::vector<int> node;
  for (const StabilityLoss& l : solve.stability_losses) {
    depth.push_back(l.load_factor * target_depth_mm);
    stable_depth.push_back(l.stable_load_factor * target_depth_mm);
    force.push_back(1e3 * l.base_reaction_force_N.norm());
    wall.push_back(1e3 * l.wall_normal_force_N);
    pivot.push_back(l.lowest_pivot);
    node.push_back(l.mode_node);
    append(direction, l.mode_direction);
  }
  put(out, "/stability/depth", depth, "mm", "tool advance of the first unstable equilibrium found");
  put(out, "/stability/stable_depth", stable_depth, "mm", "tool advance of the last stable one before it");
  put(out, "/stability/tool_force", force, "mN", "magnitude of the tool's reaction at the last stable equilibrium");
  put(out, "/stability/wall_normal_force", wall, "mN", "the walls' normal forces then");
  put(out, "/stability/lowest_pivot", pivot, "N/mm", "the tangent's most negative pivot eigenvalue (block LDL^T)");
  put(out, "/stability/mode_node", node, "1", "the node the falling mode moves most (0 = the tool's clamp)");
  put_rows(out, "/stability/mode_direction", direction, 3, "1", "that node's direction of fall, unit, x y z");
  out.write_attribute("/stability", "checks", static_cast<std::int64_t>(solve.stability_checks));
  // The energy audit of every accepted state (plausibility.hpp): held over put in, at most kEnergyLimit.
  out.write_attribute("/stability", "energy_checks", static_cast<std::int64_t>(solve.energy_checks));
  out.write_attribute("/stability", "max_energy_ratio", solve.max_energy_ratio);
  // Steps halved to land on the force limit instead of past it.
  out.write_attribute("/stability", "force_cap_cuts", static_cast<std::int64_t>(solve.force_cap_cuts));
  out.write_attribute("/stability", "steps_shortened_before_walls",
                      static_cast<std::int64_t>(solve.steps_shortened_before_walls));
  out.write_attribute("/stability", "energy_cuts", static_cast<std::int64_t>(solve.energy_cuts));
  // Points whose walls' self-balanced squeeze was removed (contact_squeeze.hpp): iterates, and
  // the most normal force removed at one point, mN.
  out.write_attribute("/stability", "squeezes_released", static_cast<std::int64_t>(solve.squeezes_released));
  out.write_attribute("/stability", "largest_squeeze_mN", 1e3 * solve.largest_squeeze_N);
  out.write_attribute("/stability", "losses", static_cast<std::int64_t>(solve.stability_losses.size()));
}

/// The summary: attributes of /insertion.
void write_summary(h5::Writer& out, const InsertionResult& r) {
  out.write_attribute("/insertion", "status", std::string(status_name(r.status)));
  out.write_attribute("/insertion", "reason", r.reason);
  out.write_attribute("/insertion", "has_membrane", static_cast<int>(r.has_membrane));
  // Beyond its thickness a real membrane stiffens by stretching: the linear shell's forces there
  // are flagged (membrane_beyond_linear_increments), not trusted.
  for (const SummaryQuantity& q : summary_quantities()) {
    if (q.membrane_only && !r.has_membrane) continue;
    const std::string name(q.name);
    if (q.count)
      out.write_attribute("/insertion", name, static_cast<std::int64_t>(q.value(r)));
    else
      out.write_attribute("/insertion", name, q.value(r));
  }
  if (r.has_membrane) {
    const MembraneCounters& c = r.solve.membrane_counters;
    out.write_attribute("/insertion", "membrane_idle_increments", static_cast<std::int64_t>(c.idle_steps));
    out.write_attribute("/insertion", "membrane_active_increments", static_cast<std::int64_t>(c.active_steps));
    out.write_attribute("/insertion", "membrane_column_solves", static_cast<std::int64_t>(c.column_solves));
    out.write_attribute("/insertion", "membrane_column_hits", static_cast<std::int64_t>(c.column_hits));
    out.write_attribute("/insertion", "membrane_field_solves", static_cast<std::int64_t>(c.field_solves));
  }
  put(out, "/insertion/axis", std::vector<double>{r.pose.axis.x(), r.pose.axis.y(), r.pose.axis.z()}, "1",
      "unit insertion axis, x y z");
  out.write_attribute("/insertion", "quasi_static_increments", static_cast<std::int64_t>(r.solve.quasi_static_steps));
  out.write_attribute("/insertion", "dynamic_increments", static_cast<std::int64_t>(r.solve.dynamic_steps));
  out.write_attribute("/insertion", "dynamic_episodes", static_cast<std::int64_t>(r.solve.dynamic_episodes));
  out.write_attribute("/insertion", "dynamic_time_ms", r.solve.dynamic_time_ms);
  out.write_attribute("/insertion", "stability_losses", static_cast<std::int64_t>(r.solve.stability_losses.size()));
  // The work budget: every attempt's Newton iterations against what the run may spend.
  out.write_attribute("/insertion", "newton_iterations", static_cast<std::int64_t>(r.solve.newton_iterations_attempted));
  out.write_attribute("/insertion", "newton_budget", static_cast<std::int64_t>(r.solve.newton_budget));
}

}  // namespace

void write_insertion_result(const std::string& path, const BeamScene& scene, const InsertionResult& result,
                            const std::string& resolved_scene_toml, const std::string& build_info,
                            const TriangleMesh* frames_wall, const TriangleMesh* frames_membrane) {
  h5::Writer out = h5::Writer::create(path);
  h5_layout::write_root_attributes(out, scene, status_name(result.status), resolved_scene_toml, build_info);
  write_contact_groups(out, scene, result.solve);
  write_increments(out, result.increments);
  if (result.has_membrane) write_membrane_increments(out, result.increments);
  write_summary(out, result);
  write_stability(out, result.solve, scene.insertion.target_depth_mm);
  if (frames_wall != nullptr && !result.frames_mm.empty()) write_frames(out, result, *frames_wall, frames_membrane);
  out.commit();
}

}  // namespace cisim
