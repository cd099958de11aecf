#pragma once
/// @file scene_checks.hpp
/// @brief The checks of a scene that involve several keys, on its structs: the reader runs them
/// on what it read (naming the keys as the user wrote them, at their lines), and check_scene on a
/// scene changed after reading (a study's run). Internal to engine/scene.

#include "engine/scene/scene.hpp"

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cisim::scene_detail {

/// A check that failed: the keys it involves (stems of one table, the one to blame first) and why.
struct KeysProblem {
  std::vector<std::string_view> stems;
  std::string reason;
};

/// How a message spells a key of the table, given its stem.
using KeyName = std::function<std::string(std::string_view stem)>;

/// [solver]: the stability check needs the dynamics that leave an unstable equilibrium.
std::optional<KeysProblem> solver_problem(const SolverSpec& solver);

/// The parametric [cochlea]: turns, lumen and membrane widths that fit together. The generator
/// checks the whole geometry again; these catch, with a key to name, what is wrong at a glance.
std::optional<KeysProblem> parametric_cochlea_problem(const CochleaSpec& c, const KeyName& name);

/// The mesh [cochlea]: the implant enters across the spiral, not along the modiolus.
std::optional<KeysProblem> mesh_cochlea_problem(const CochleaSpec& c, const KeyName& name);

/// [contact]: a mode the solver has.
std::optional<KeysProblem> contact_problem(const ContactSpec& contact);

/// [insertion]: a guide the tool has, and a depth that leaves the tool outside the entry.
std::optional<KeysProblem> insertion_problem(const InsertionSpec& in, double implant_length_mm);

/// implant.elements with [contact]: the contact solve's dense arrays within their budget.
std::optional<std::string> contact_memory_problem(int elements);

}  // namespace cisim::scene_detail
