/// @file scene_checks.cpp
/// @brief The checks of a scene that involve several keys (scene_checks.hpp).

#include "engine/scene/scene_checks.hpp"

#include "engine/scene/scene_keys.hpp"

#include <Eigen/Geometry>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace cisim::scene_detail {

std::optional<KeysProblem> solver_problem(const SolverSpec& solver) {
  if (solver.stability_check && !solver.dynamics)
    return KeysProblem{{"stability_check"}, "needs dynamics = true: an unstable equilibrium is left dynamically"};
  return std::nullopt;
}

std::optional<KeysProblem> parametric_cochlea_problem(const CochleaSpec& c, const KeyName& name) {
  if (!(c.flat_turns <= c.turns))
    return KeysProblem{{"flat_turns", "turns"},
                       fmt::format("{} = {} must be <= {} = {}", name("flat_turns"), c.flat_turns,
                                   name("turns"), c.turns)};

  if (!(c.lumen_height_apex_mm <= c.lumen_height_base_mm))
    return KeysProblem{{"lumen_height_apex", "lumen_height_base"},
                       fmt::format("{} = {} mm must be <= {} = {} mm (the lumen narrows toward the apex)",
                                   name("lumen_height_apex"), c.lumen_height_apex_mm,
                                   name("lumen_height_base"), c.lumen_height_base_mm)};

  // The lumen lies inside the lateral wall, whose distance from the modiolar axis over the basal
  // turn averages half the basal diameter (at 0 and 180 deg the two sum to it): a wider lumen
  // cannot fit between the wall and the axis.
  const double base_width_mm = c.width_to_height * c.lumen_height_base_mm;
  if (!(base_width_mm < 0.5 * c.basal_diameter_mm))
    return KeysProblem{{"lumen_height_base", "width_to_height", "basal_diameter"},
                       fmt::format("the lumen at the base is wider than half the basal diameter: "
                                   "{} * {} = {} * {} mm = {:.6g} mm must be < {} / 2 = {:.6g} mm",
                                   name("width_to_height"), name("lumen_height_base"), c.width_to_height,
                                   c.lumen_height_base_mm, base_width_mm, name("basal_diameter"),
                                   0.5 * c.basal_diameter_mm)};

  // The membrane spans part of the lumen's roof: narrower than the lumen everywhere. Its width is
  // linear in the angle, the lumen's width an exponential decay (CochleaSpec), so their
  // difference is convex: smallest at the base, at the apex, or where its slope is zero.
  const double end_deg = c.turns * 360.0;
  const double drop_mm = c.width_to_height * (c.lumen_height_base_mm - c.lumen_height_apex_mm);
  const double membrane_slope_mm_deg = (c.membrane_width_apex_mm - c.membrane_width_base_mm) / end_deg;
  auto lumen_width_mm = [&](double angle_deg) {
    return c.width_to_height * c.lumen_height_apex_mm + drop_mm * std::exp(-angle_deg / c.lumen_height_decay_deg);
  };
  auto membrane_width_mm = [&](double angle_deg) {
    return c.membrane_width_base_mm + membrane_slope_mm_deg * angle_deg;
  };
  if (!(c.membrane_width_base_mm < base_width_mm))
    return KeysProblem{{"membrane_width_base", "width_to_height", "lumen_height_base"},
                       fmt::format("{} = {} mm must be < the lumen's width at the base, {} * {} = {:.6g} mm",
                                   name("membrane_width_base"), c.membrane_width_base_mm,
                                   name("width_to_height"), name("lumen_height_base"), base_width_mm)};
  const double apex_width_mm = lumen_width_mm(end_deg);
  if (!(c.membrane_width_apex_mm < apex_width_mm))
    return KeysProblem{{"membrane_width_apex", "width_to_height", "lumen_height_apex", "lumen_height_decay", "turns"},
                       fmt::format("{} = {} mm must be < the lumen's width at the apex ({} deg), {} * the "
                                   "lumen height there (from {}, {}, {}) = {:.6g} mm",
                                   name("membrane_width_apex"), c.membrane_width_apex_mm, end_deg,
                                   name("width_to_height"), name("lumen_height_base"),
                                   name("lumen_height_apex"), name("lumen_height_decay"), apex_width_mm)};
  if (membrane_slope_mm_deg < 0.0 && drop_mm > 0.0) {
    const double decay_deg = c.lumen_height_decay_deg;
    const double angle_deg = decay_deg * std::log(drop_mm / (-membrane_slope_mm_deg * decay_deg));
    if (angle_deg > 0.0 && angle_deg < end_deg && !(membrane_width_mm(angle_deg) < lumen_width_mm(angle_deg)))
      return KeysProblem{{"membrane_width_base", "membrane_width_apex", "width_to_height", "lumen_height_base",
                          "lumen_height_apex", "lumen_height_decay"},
                         fmt::format("the membrane ({:.6g} mm, between {} and {}) is not narrower than the "
                                     "lumen ({:.6g} mm) at {:.1f} deg",
                                     membrane_width_mm(angle_deg), name("membrane_width_base"),
                                     name("membrane_width_apex"), lumen_width_mm(angle_deg), angle_deg)};
  }
  return std::nullopt;
}

std::optional<KeysProblem> mesh_cochlea_problem(const CochleaSpec& c, const KeyName& name) {
  // As for the base's normal, below ~1e-6 rad the angle between them is mostly rounding noise.
  if (!(c.entry_tangent.cross(c.modiolar_axis).stableNorm() > 1e-6))
    return KeysProblem{{"entry_tangent", "modiolar_axis"},
                       fmt::format("{} must not be parallel to {} [{}, {}, {}]", name("entry_tangent"),
                                   name("modiolar_axis"), c.modiolar_axis[0], c.modiolar_axis[1],
                                   c.modiolar_axis[2])};
  return std::nullopt;
}

std::optional<KeysProblem> contact_problem(const ContactSpec& contact) {
  if (std::find(contact_modes.begin(), contact_modes.end(), contact.mode) == contact_modes.end())
    return KeysProblem{{"mode"}, fmt::format("must be \"{}\" or \"{}\", got \"{}\"", contact_modes[0],
                                             contact_modes[1], contact.mode)};
  return std::nullopt;
}

std::optional<KeysProblem> insertion_problem(const InsertionSpec& in, double implant_length_mm) {
  if (in.guide != "tube" && in.guide != "none")
    return KeysProblem{{"guide"}, fmt::format("must be \"tube\" or \"none\", got \"{}\"", in.guide)};
  // The tool feeds the implant from behind the guide's end: its clamp may not pass that end.
  if (in.guide == "tube" && in.target_depth_mm > implant_length_mm + in.start_gap_mm - in.free_length_mm + 1e-9)
    return KeysProblem{{"target_depth"},
                       fmt::format("{} mm would push the tool out of its guide: the implant is {} mm long, starts {} mm before "
                                   "the entry, and the guide ends {} mm before it (free_length_mm), so at most {} mm",
                                   in.target_depth_mm, implant_length_mm, in.start_gap_mm, in.free_length_mm,
                                   implant_length_mm + in.start_gap_mm - in.free_length_mm)};
  // The tool holds the implant's base: it may push the tip in by at most the implant's length.
  if (in.target_depth_mm > implant_length_mm + in.start_gap_mm)
    return KeysProblem{{"target_depth"},
                       fmt::format("{} mm would push the tool into the cochlea: the implant is {} mm long and starts {} mm "
                                   "before the entry",
                                   in.target_depth_mm, implant_length_mm, in.start_gap_mm)};
  return std::nullopt;
}

std::optional<std::string> contact_memory_problem(int elements) {
  const double bytes = contact_memory_bytes(elements);
  if (!(bytes > kContactMemoryBudgetBytes)) return std::nullopt;
  int most = elements;
  while (most > 1 && contact_memory_bytes(most) > kContactMemoryBudgetBytes) most = most * 9 / 10;
  while (contact_memory_bytes(most + 1) <= kContactMemoryBudgetBytes) ++most;
  return fmt::format("{} elements with [contact] need {:.3g} GB for the contact solve's dense arrays (27 (n+1)^2 "
                     "doubles), more than its budget of {:.3g} GB: at most {} elements",
                     elements, 1e-9 * bytes, 1e-9 * kContactMemoryBudgetBytes, most);
}

}  // namespace cisim::scene_detail
