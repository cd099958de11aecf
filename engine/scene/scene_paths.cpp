/// @file scene_paths.cpp
/// @brief A scene's numbers by their dotted paths (scene_paths.hpp), through the key tables.

#include "engine/scene/scene_paths.hpp"

#include "engine/scene/scene_checks.hpp"
#include "engine/scene/scene_fields.hpp"
#include "engine/scene/scene_keys.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <span>
#include <type_traits>

namespace cisim {
namespace {

using namespace scene_detail;

/// Calls found(path, spec, pointer) for each number of the scene (a double* or an int*, const
/// when the scene is), in print order.
template <class Scene, class Found>
void for_each_number(Scene& scene, Found&& found) {
  for_each_table(scene, [&](std::string_view, const std::string& table, auto& object, const auto& keys) {
    using T = std::remove_cvref_t<decltype(object)>;
    for (const MemberKey<T>& k : keys) {
      if (const auto* real = std::get_if<double T::*>(&k.member))
        found(join(table, canonical_name(k.spec)), k.spec, &(object.*(*real)));
      else if (const auto* integer = std::get_if<int T::*>(&k.member))
        found(join(table, canonical_name(k.spec)), k.spec, &(object.*(*integer)));
    }
  });
}

/// Calls use(path, spec, pointer) for the scene's number at `path`; false if it has none.
template <class Scene, class Use>
bool with_number(Scene& scene, std::string_view path, Use&& use) {
  bool found = false;
  for_each_number(scene, [&](const std::string& p, const KeySpec& spec, auto* member) {
    if (found || p != path) return;
    found = true;
    use(p, spec, member);
  });
  return found;
}

/// The canonical name of a table's key by its stem ("target_depth" -> "target_depth_mm").
std::string canonical_in(std::span<const KeySpec> specs, std::string_view stem) {
  for (const KeySpec& spec : specs)
    if (spec.stem == stem) return canonical_name(spec);
  return std::string(stem);
}

/// Throws the problem a several-key check found, at its first key, if it found one.
void throw_on(const std::optional<KeysProblem>& problem, std::string_view table, std::span<const KeySpec> specs,
              const std::string& source_name) {
  if (!problem) return;
  throw SceneError(source_name, 0, 0, join(std::string(table), canonical_in(specs, problem->stems.front())),
                   problem->reason);
}

}  // namespace

std::vector<std::string> scene_number_paths(const BeamScene& scene) {
  std::vector<std::string> paths;
  for_each_number(scene, [&](std::string path, const KeySpec&, const auto*) { paths.push_back(std::move(path)); });
  return paths;
}

bool scene_has_number(const BeamScene& scene, std::string_view path, bool* integer) {
  return with_number(scene, path, [&](const std::string&, const KeySpec& spec, const auto*) {
    if (integer != nullptr) *integer = spec.kind == Kind::Integer;
  });
}

double scene_number(const BeamScene& scene, std::string_view path) {
  double value = std::nan("");
  with_number(scene, path,
              [&](const std::string&, const KeySpec&, const auto* member) { value = static_cast<double>(*member); });
  return value;
}

void set_scene_number(BeamScene& scene, std::string_view path, double value, const std::string& source_name) {
  const bool found = with_number(scene, path, [&](const std::string& p, const KeySpec& spec, auto* member) {
    using Number = std::remove_pointer_t<decltype(member)>;
    // An integer key takes the nearest integer, checked before it is narrowed to an int.
    const double x = std::is_same_v<Number, int> && std::isfinite(value) ? std::round(value) : value;
    if (const auto problem = range_problem(spec, x)) throw SceneError(source_name, 0, 0, p, *problem);
    *member = static_cast<Number>(x);
  });
  if (!found) throw SceneError(source_name, 0, 0, std::string(path), "names no number of the scene");
}

void check_scene(const BeamScene& scene, const std::string& source_name) {
  throw_on(solver_problem(scene.solver), "solver", solver_specs(), source_name);
  if (scene.has_cochlea) {
    const bool mesh = scene.cochlea.source == "mesh";
    const std::span<const KeySpec> specs = mesh ? mesh_cochlea_specs() : parametric_cochlea_specs();
    const KeyName name = [specs](std::string_view stem) { return canonical_in(specs, stem); };
    throw_on(mesh ? mesh_cochlea_problem(scene.cochlea, name) : parametric_cochlea_problem(scene.cochlea, name),
             "cochlea", specs, source_name);
  }
  if (scene.has_contact) {
    throw_on(contact_problem(scene.contact), "contact", contact_specs(), source_name);
    if (const auto too_big = contact_memory_problem(scene.implant.elements))
      throw SceneError(source_name, 0, 0, "implant.elements", *too_big);
  }
  if (scene.has_insertion)
    throw_on(insertion_problem(scene.insertion, implant_length_mm(scene.implant)), "insertion", insertion_specs(),
             source_name);
}

}  // namespace cisim
