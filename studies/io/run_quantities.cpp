/// @file run_quantities.cpp
/// @brief The tables of what an insertion measures, per increment and per run.

#include "studies/io/run_quantities.hpp"

#include <stdexcept>

namespace cisim {
namespace {

using I = const InsertionIncrement&;
const IncrementQuantity kIncrementQuantities[] = {
    {"depth", "mm", "tool advance along the insertion axis at each accepted push increment", [](I i) { return i.depth_mm; },
     false},
    {"time", "s", "time of the increment at the tool's constant speed", [](I i) { return i.time_s; }, false},
    {"insertion_force", "mN", "axial reaction at the tool: the force pushing the implant in along the insertion axis",
     [](I i) { return 1e3 * i.insertion_force_N; }, false},
    {"wall_normal_force", "mN", "sum of the walls' normal contact forces", [](I i) { return 1e3 * i.wall_normal_force_N; },
     false},
    {"wall_friction_force", "mN", "sum of the walls' friction force magnitudes",
     [](I i) { return 1e3 * i.wall_friction_force_N; }, false},
    {"tip_travel", "mm", "distance of the tip from its start", [](I i) { return i.tip_travel_mm; }, false},
    {"angular_depth", "deg", "angle swept by the tip about the modiolar axis since the start (round window)",
     [](I i) { return i.angular_depth_deg; }, false},
    {"outside_deflection", "mm", "largest distance off the insertion axis of the implant outside the cochlea",
     [](I i) { return i.outside_deflection_mm; }, false},
    {"tip_turn", "deg", "tip tangent against the tangent fold_length_mm behind it", [](I i) { return i.tip_turn_deg; },
     false},
    {"residual", "1", "relative out-of-balance force at acceptance", [](I i) { return i.residual; }, false},
    {"force_balance", "1", "|tool reaction + wall forces| / largest force: global force balance",
     [](I i) { return i.force_balance; }, false},
    {"moment_balance", "1", "the same for moments, over force x length", [](I i) { return i.moment_balance; }, false},
    {"max_penetration", "mm", "deepest penetration of a collision point", [](I i) { return i.max_penetration_mm; },
     false},
    {"guide_force", "mN", "magnitude of the tool's guide tube's lateral force on the implant",
     [](I i) { return 1e3 * i.guide_force_N; }, false},
    {"time_step", "s", "length of the time step (0 for an equilibrium)", [](I i) { return i.time_step_s; }, false},
    {"kinetic_energy", "mJ", "the implant's kinetic energy after the time step (N mm)",
     [](I i) { return i.kinetic_energy_mJ; }, false},
    {"input_work", "mJ", "the tool's work on the implant since the start, trapezoid over the increments (N mm)",
     [](I i) { return i.input_work_mJ; }, false},
    {"stored_energy", "mJ",
     "energy the implant, the guide and the membrane hold beyond the start's, strain and kinetic (N mm): at most "
     "input_work, the rest went to friction and damping",
     [](I i) { return i.stored_energy_mJ; }, false},
    {"membrane_force", "mN", "sum of the basilar membrane's normal contact forces",
     [](I i) { return 1e3 * i.membrane_force_N; }, true},
    {"membrane_max_contact_force", "mN", "largest force of one membrane contact",
     [](I i) { return 1e3 * i.membrane_max_contact_force_N; }, true},
    {"membrane_max_deflection", "um", "largest displacement of the membrane",
     [](I i) { return 1e3 * i.membrane_max_deflection_mm; }, true},
    {"membrane_max_stress", "kPa", "largest von Mises stress of the membrane (top or bottom surface of a triangle)",
     [](I i) { return 1e3 * i.membrane_max_stress_MPa; }, true},
};

using R = const InsertionResult&;
const SummaryQuantity kSummaryQuantities[] = {
    {"depth_mm", "mm", "tool advance reached", [](R r) { return r.depth_mm; }, false},
    {"decided_at_depth_mm", "mm", "tool advance at which the outcome was decided",
     [](R r) { return r.decided_at_depth_mm; }, false},
    {"angular_depth_deg", "deg", "angle swept by the tip about the modiolar axis at the end",
     [](R r) { return r.angular_depth_deg; }, false},
    {"peak_insertion_force_mN", "mN", "largest axial reaction at the tool",
     [](R r) { return 1e3 * r.peak_insertion_force_N; }, false},
    {"peak_wall_force_mN", "mN", "largest sum of the walls' normal forces", [](R r) { return 1e3 * r.peak_wall_force_N; },
     false},
    {"peak_membrane_force_mN", "mN",
     "largest sum of the basilar membrane's normal forces (NaN: no membrane in the scene)",
     [](R r) { return 1e3 * r.peak_membrane_force_N; }, true},
    {"peak_membrane_contact_force_mN", "mN",
     "largest force of one basilar membrane contact, what rupture is judged on (NaN: no membrane)",
     [](R r) { return 1e3 * r.peak_membrane_contact_force_N; }, true},
    {"max_membrane_deflection_um", "um", "largest displacement of the basilar membrane (NaN: no membrane)",
     [](R r) { return 1e3 * r.max_membrane_deflection_mm; }, true},
    {"max_membrane_stress_kPa", "kPa",
     "largest von Mises stress of the basilar membrane, top or bottom surface (NaN: no membrane in the scene)",
     [](R r) { return 1e3 * r.max_membrane_stress_MPa; }, true},
    {"membrane_beyond_linear_increments", "1",
     "increments in which the basilar membrane deflected more than its thickness, beyond the linear shell's "
     "range: its forces there are flagged (NaN: no membrane)",
     [](R r) { return static_cast<double>(r.membrane_beyond_linear_increments); }, true, true},
};

}  // namespace

std::span<const IncrementQuantity> increment_quantities() { return kIncrementQuantities; }

const IncrementQuantity& increment_quantity(std::string_view name) {
  for (const IncrementQuantity& q : kIncrementQuantities)
    if (q.name == name) return q;
  throw std::logic_error("no per-increment quantity is called " + std::string(name));
}

std::span<const SummaryQuantity> summary_quantities() { return kSummaryQuantities; }

std::string name_with_units(const IncrementQuantity& q) {
  return q.units == "1" ? std::string(q.name) : std::string(q.name) + "_" + std::string(q.units);
}

}  // namespace cisim
