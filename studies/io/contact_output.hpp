#pragma once
/// @file contact_output.hpp
/// @brief Writes one contact solve (scene, centreline, load history with the clamp's reaction,
/// per-step contact diagnostics, the final contacts, solver trace) to an HDF5 file, atomically.

#include "engine/contact/contact_static_solver.hpp"
#include "engine/scene/scene.hpp"

#include <string>

namespace cisim {

/// The force the tool pushes the implant with along the base axis, in N: the clamp's force on
/// the implant (`base_reaction_force_N`, which balances the tip load and the walls) projected on
/// `base.axis`; positive while the tool drives the implant forward against a resistance.
double push_force_N(const ContactStepRecord& step, const BaseSpec& base);

namespace h5 {
class Writer;
}

/// Writes /centreline, /load_history, /contact and /solver of `result` (and the root's
/// `collision_points`) into an open file.
void write_contact_groups(h5::Writer& out, const BeamScene& scene, const ContactStaticResult& result);

/// Writes `result` of solving `scene` against its walls to `path` (replacing any existing file
/// only once the whole file is written). Root attributes as write_static_result's, plus
/// `collision_points`. Throws cisim::h5::Error.
void write_contact_result(const std::string& path, const BeamScene& scene, const ContactStaticResult& result,
                          const std::string& resolved_scene_toml, const std::string& build_info);

}  // namespace cisim
