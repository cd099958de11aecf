/// @file scene_commands.cpp
/// @brief `cisim run` (a static, contact or insertion scene) and `cisim geometry`.

#include "studies/cli/commands.hpp"

#include "engine/beam/beam_model.hpp"
#include "engine/beam/static_solver.hpp"
#include "engine/contact/contact_static_solver.hpp"
#include "engine/geometry/cochlea.hpp"
#include "engine/geometry/mesh_io.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/insertion/insertion.hpp"
#include "engine/insertion/scene_geometry.hpp"
#include "engine/scene/scene.hpp"
#include "studies/io/contact_output.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/io/insertion_output.hpp"
#include "studies/io/paraview_frames.hpp"
#include "studies/io/static_output.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>

namespace cisim::cli {
namespace {

/// Reads the scene file (the built-in insertion when none is given); logs why on failure.
std::optional<cisim::BeamScene> load_scene(const std::string& scene_path) {
  return parsed_or_logged([&] {
    return scene_path.empty() ? cisim::parse_scene_text(cisim::default_insertion_toml(), "<built-in insertion>")
                              : cisim::parse_scene_file(scene_path);
  });
}

/// Discretises the scene's implant; logs why on failure.
std::optional<cisim::BeamModel> load_model(const cisim::BeamScene& scene) {
  try {
    return cisim::build_beam_model(scene.implant, scene.base);
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}: {}", scene.source_name, e.what());
    return std::nullopt;
  }
}

/// The scene's title, implant and loads, before the solve.
void log_scene(const cisim::BeamScene& scene, const cisim::BeamModel& model) {
  spdlog::info("scene {}: {}", scene.source_name, scene.title.empty() ? "(untitled)" : scene.title);
  spdlog::info("implant {:.3f} mm, {} elements; tip force [{:.4g}, {:.4g}, {:.4g}] N, tip moment [{:.4g}, {:.4g}, {:.4g}] N*mm, {} load steps",
               model.length_mm, model.elements.count(), scene.load.tip_force_N.x(), scene.load.tip_force_N.y(),
               scene.load.tip_force_N.z(), scene.load.tip_moment_N_mm.x(), scene.load.tip_moment_N_mm.y(),
               scene.load.tip_moment_N_mm.z(), scene.load.steps);
}

/// Writes a solve's file with `write`; the exit code of a run that could not be written (4) or
/// did not converge (3, the file records why), else 0.
template <class Write>
int write_result(const std::string& out, bool converged, const std::string& failure_reason, Write&& write) {
  try {
    write();
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", out, e.what());
    return kExitOutputError;
  }
  if (!converged) {
    spdlog::error("not converged: {} (recorded in {})", failure_reason, out);
    return kExitNotConverged;
  }
  return 0;
}

/// `cisim run` without [contact]: the free beam under its tip loads.
int run_static(const cisim::BeamScene& scene, const cisim::BeamModel& model, const std::string& out) {
  const cisim::StaticResult result = cisim::solve_static(model, scene.load, scene.solver);
  for (const auto& s : result.steps) {
    spdlog::info("  load {:6.2f} %  tip [{:9.4f}, {:9.4f}, {:9.4f}] mm  {} Newton iterations, residual {:.2e}{}",
                 100.0 * s.load_factor, s.tip_position_mm.x(), s.tip_position_mm.y(), s.tip_position_mm.z(),
                 s.newton_iterations, s.final_residual,
                 s.cuts_before > 0 ? fmt::format(" (after {} step cuts)", s.cuts_before) : "");
  }
  const int code = write_result(out, result.converged, cisim::describe(result.failure), [&] {
    cisim::write_static_result(out, scene, result, cisim::to_toml(scene), build_info());
  });
  if (code != 0) return code;
  const auto& f = result.base_reaction_force_N;
  const auto& m = result.base_reaction_moment_N_mm;
  spdlog::info("converged in {:.2f} ms; base reaction [{:.5g}, {:.5g}, {:.5g}] N, [{:.5g}, {:.5g}, {:.5g}] N*mm",
               result.solve_time_ms, f.x(), f.y(), f.z(), m.x(), m.y(), m.z());
  spdlog::info("wrote {}", out);
  return 0;
}

/// The scene's cochlea, wall index and membrane (engine/insertion/scene_geometry.hpp), described in
/// the log; logs why on failure (bad parameters, an unreadable or unusable mesh, a membrane that
/// cannot be built).
std::optional<cisim::SceneGeometry> load_geometry(const cisim::BeamScene& scene) {
  try {
    cisim::SceneGeometry g = cisim::build_scene_geometry(scene);
    spdlog::info("{}", cisim::describe_mesh(g.cochlea.wall));
    if (g.membrane) spdlog::info("{}", cisim::describe_membrane(*g.membrane));
    return g;
  } catch (const cisim::GeometryError& e) {
    if (e.names_file())
      spdlog::error("{}", e.what());  // the message starts with the mesh file
    else if (e.part() == cisim::GeometryPart::wall)
      spdlog::error("{}: wall mesh: {}", scene.source_name, e.what());
    else
      spdlog::error("{}: {}", scene.source_name, e.what());
  }
  return std::nullopt;
}

/// A force in N as mN for the log; values that print as zero are zero, so that a reaction of
/// -1e-17 N (rounding) does not show as "-0.0000".
double to_mN(double force_N) {
  const double mN = 1e3 * force_N;
  return std::abs(mN) < 5e-5 ? 0.0 : mN;
}

/// One line per accepted step: where the clamp and tip are, what touches, what it carries.
void log_contact_step(const cisim::ContactStepRecord& s, const cisim::BaseSpec& base) {
  spdlog::info("  load {:6.2f} %  base x {:8.4f} mm  tip [{:9.4f}, {:9.4f}, {:9.4f}] mm  "
               "{:3} contacts ({} stick, {} slip)  wall {:9.4f} mN  push {:9.4f} mN  "
               "{} Newton, {} PGS sweeps  queries {}/{} made/skipped{}",
               100.0 * s.load_factor, s.base_position_mm.x(), s.tip_position_mm.x(), s.tip_position_mm.y(),
               s.tip_position_mm.z(), s.contacts, s.stick, s.slip, to_mN(s.wall_normal_force_N),
               to_mN(cisim::push_force_N(s, base)), s.newton_iterations, s.contact_iterations, s.queries_made,
               s.queries_skipped, s.cuts_before > 0 ? fmt::format(" (after {} step cuts)", s.cuts_before) : "");
}

/// The worst balance residual and penetration over all steps, and the solve time.
void log_contact_summary(const cisim::ContactStaticResult& result) {
  double force_balance = 0.0, moment_balance = 0.0, penetration_mm = 0.0;
  for (const auto& s : result.steps) {
    force_balance = std::max(force_balance, s.force_balance);
    moment_balance = std::max(moment_balance, s.moment_balance);
    penetration_mm = std::max(penetration_mm, s.max_penetration_mm);
  }
  spdlog::info("converged in {:.2f} ms; worst balance residual {:.2e} (force), {:.2e} (moment); "
               "max penetration {:.2e} mm; {} collision points",
               result.solve_time_ms, force_balance, moment_balance, penetration_mm, result.collision_points);
}

/// `cisim run` with [contact]: the implant against the cochlea's wall.
int run_contact(const cisim::BeamScene& scene, const cisim::BeamModel& model, const std::string& out) {
  const std::optional<cisim::SceneGeometry> g = load_geometry(scene);
  if (!g) return kExitBadInput;
  const auto& c = scene.contact;
  const auto& d = scene.load.base_displacement_mm;
  spdlog::info("contact: friction {:.3g}, margin {:.3g} mm, mode {}; base displacement [{:.4g}, {:.4g}, {:.4g}] mm",
               c.friction, c.margin_mm, c.mode, d.x(), d.y(), d.z());
  const cisim::ContactStaticResult result =
      cisim::solve_contact_static(model, scene.load, scene.solver, scene.contact, g->wall, {}, g->membrane.get());
  for (const auto& s : result.steps) log_contact_step(s, scene.base);
  const int code = write_result(out, result.converged, cisim::describe(result.failure), [&] {
    cisim::write_contact_result(out, scene, result, cisim::to_toml(scene), build_info());
  });
  if (code != 0) return code;
  log_contact_summary(result);
  spdlog::info("wrote {}", out);
  return 0;
}

/// `cisim run` with [insertion]: the tool pushes the implant in until the outcome is decided.
int run_insertion(const cisim::BeamScene& scene, const std::string& out, bool frames, const std::string& png) {
  const std::optional<cisim::SceneGeometry> g = load_geometry(scene);
  if (!g) return kExitBadInput;
  const auto& in = scene.insertion;
  spdlog::info("insertion: angle {:.3g} deg, azimuth {:.3g} deg, to {:.3g} mm in {:.3g} mm steps at {:.3g} mm/s; "
               "friction {:.3g}",
               in.angle_deg, in.azimuth_deg, in.target_depth_mm, in.step_mm, in.speed_mm_s, scene.contact.friction);
  const cisim::InsertionResult result = cisim::run_insertion(scene, g->cochlea, g->wall, frames, g->membrane.get());
  const cisim::TriangleMesh* frames_membrane = frames && g->membrane ? &g->membrane->index.mesh() : nullptr;
  for (const auto& i : result.increments) {
    spdlog::info("  depth {:7.3f} mm  t {:6.2f} s  insertion force {:8.3f} mN  wall {:8.3f} mN  {:3} contacts  "
                 "angular depth {:6.1f} deg  tip [{:8.4f}, {:8.4f}, {:8.4f}] mm  {} Newton{}",
                 i.depth_mm, i.time_s, to_mN(i.insertion_force_N), to_mN(i.wall_normal_force_N), i.contacts,
                 i.angular_depth_deg, i.tip_position_mm.x(), i.tip_position_mm.y(), i.tip_position_mm.z(),
                 i.newton_iterations,
                 i.membrane_contacts > 0
                     ? fmt::format("  membrane {:.4f} mN on {} contacts, {:.2f} um, {:.4f} kPa", to_mN(i.membrane_force_N),
                                   i.membrane_contacts, 1e3 * i.membrane_max_deflection_mm,
                                   1e3 * i.membrane_max_stress_MPa)
                     : std::string());
  }
  try {
    cisim::write_insertion_result(out, scene, result, cisim::to_toml(scene), build_info(),
                                  frames ? &g->cochlea.wall : nullptr, frames_membrane);
    if (frames) {
      const std::string xmf = std::filesystem::path(out).replace_extension(".xmf").string();
      cisim::write_frames_xdmf(xmf, out, result, g->cochlea.wall, frames_membrane);
      spdlog::info("wrote {} ({} frames for ParaView, pointing into {})", xmf, result.increments.size(), out);
    }
  } catch (const std::exception& e) {
    spdlog::error("writing {}: {}", out, e.what());
    return kExitOutputError;
  }
  if (!png.empty()) {
    // The picture is matplotlib's (studies/plots/plot_run.py, in the source tree this was built from).
    const std::string cmd = fmt::format("/usr/bin/python3 '{}/studies/plots/plot_run.py' '{}' -o '{}'",
                                        CISIM_SOURCE_DIR, out, png);
    if (std::system(cmd.c_str()) != 0) {
      spdlog::error("drawing {} failed (the run's file {} is written): {}", png, out, cmd);
      return kExitOutputError;
    }
  }
  const std::string membrane_summary =
      result.has_membrane
          ? fmt::format("; membrane: peak force {:.4f} mN (one contact {:.4f} mN), deflection {:.2f} um, stress {:.4f} kPa "
                        "({} of {} increments touched it)",
                        1e3 * result.peak_membrane_force_N, 1e3 * result.peak_membrane_contact_force_N,
                        1e3 * result.max_membrane_deflection_mm, 1e3 * result.max_membrane_stress_MPa,
                        result.solve.membrane_counters.active_steps, result.increments.size())
          : std::string("; no membrane in the scene");
  const std::string summary = fmt::format(
      "{} at {:.3f} mm ({}); angular depth {:.1f} deg; peak insertion force {:.3f} mN, peak wall force {:.3f} mN{}; "
      "{} increments ({} Newton iterations, every attempt's{}) in {:.1f} ms",
      cisim::status_name(result.status), result.decided_at_depth_mm, result.reason, result.angular_depth_deg,
      1e3 * result.peak_insertion_force_N, 1e3 * result.peak_wall_force_N, membrane_summary, result.increments.size(),
      result.solve.newton_iterations_attempted,
      result.solve.squeezes_released > 0
          ? fmt::format("; {} of them removed a squeeze between walls, at most {:.3f} mN", result.solve.squeezes_released,
                        1e3 * result.solve.largest_squeeze_N)
          : std::string(),
      result.solve.solve_time_ms);
  if (result.status == cisim::InsertionStatus::failed) {
    spdlog::error("{} (recorded in {})", summary, out);
    return kExitNotConverged;
  }
  spdlog::info("{}", summary);
  spdlog::info("wrote {}", out);
  return 0;
}

}  // namespace

/// `cisim run`: the static solve, against the walls when the scene has [contact].
int run_scene(const std::string& scene_path, const std::string& out_given, bool frames, const std::string& png,
              const std::string& preset) {
  std::optional<cisim::BeamScene> scene = load_scene(scene_path);
  if (!scene) return kExitBadInput;
  if (!preset.empty()) {
    // CLI11 checked the name; a static scene has no push increment to set.
    if (!scene->has_insertion) {
      spdlog::error("--preset sets an insertion's resolution, and {} has no [insertion] table", scene->source_name);
      return kExitBadInput;
    }
    const cisim::ResolutionPreset& named = *cisim::find_resolution_preset(preset);
    cisim::apply_resolution_preset(*scene, named);
    spdlog::info("preset {}: {}", named.name, named.summary);
  }
  if (!png.empty() && !scene->has_insertion) {
    spdlog::error("--png draws an insertion, and {} has no [insertion] table", scene->source_name);
    return kExitBadInput;
  }
  const std::string out = output_beside(out_given, scene_path, "cisim_default.h5");
  const std::optional<cisim::BeamModel> model = load_model(*scene);
  if (!model) return kExitBadInput;
  if (scene->has_insertion) {
    spdlog::info("scene {}: {}", scene->source_name, scene->title.empty() ? "(untitled)" : scene->title);
    return run_insertion(*scene, out, frames || !png.empty(), png);
  }
  log_scene(*scene, *model);
  return scene->has_contact ? run_contact(*scene, *model, out) : run_static(*scene, *model, out);
}

namespace {

/// Logs the measured dimensions of a generated cochlea.
void log_dimensions(const cisim::CochleaDimensions& d) {
  spdlog::info("basal-turn diameter A {:.3f} mm; {:.1f} deg of spiral from the round window, "
               "hook meets the spiral at {:.2f} deg; rise {:.3f} mm",
               d.basal_diameter_mm, d.total_angle_deg, d.spiral_start_deg, d.rise_mm);
  spdlog::info("duct length {:.3f} mm along the lateral wall, {:.3f} mm along the centreline",
               d.lateral_wall_length_mm, d.centreline_length_mm);
  const char* at[3] = {"0", "180", "360"};
  for (int a = 0; a < 3; ++a) {
    spdlog::info("at {:>3} deg: lumen {:.3f} mm high, {:.3f} mm wide, {:.3f} mm^2; membrane {:.3f} mm wide",
                 at[a], d.lumen_height_mm[a], d.lumen_width_mm[a], d.lumen_area_mm2[a], d.membrane_width_mm[a]);
  }
  spdlog::info("membrane {:.3f} mm wide at the apex", d.membrane_width_apex_mm);
}

}  // namespace

/// `cisim geometry`: builds the scene's cochlea and writes its walls and membrane as one mesh file.
int run_geometry(const std::string& scene_path, const std::string& out_given) {
  cisim::CochleaSpec spec;
  if (!scene_path.empty()) {
    try {
      const cisim::BeamScene scene = cisim::parse_scene_file(scene_path);
      if (!scene.has_cochlea) spdlog::info("{} has no [cochlea] table: the built-in cochlea", scene_path);
      spec = scene.cochlea;
    } catch (const cisim::SceneError& e) {
      spdlog::error("{}", e.what());
      return kExitBadInput;
    }
  }
  const std::string out = !out_given.empty()        ? out_given
                          : scene_path.empty()      ? std::string("cochlea.obj")
                                                    : std::filesystem::path(scene_path).stem().string() + "_cochlea.obj";
  const std::string extension = std::filesystem::path(out).extension().string();
  if (extension != ".stl" && extension != ".obj" && extension != ".ply" && extension != ".STL" &&
      extension != ".OBJ" && extension != ".PLY") {
    spdlog::error("{}: unknown mesh format '{}' (expected .stl, .obj or .ply)", out, extension);
    return kExitBadInput;
  }
  cisim::CochleaModel cochlea;
  try {
    cochlea = cisim::build_cochlea(spec);
  } catch (const cisim::CochleaError& e) {
    spdlog::error("{}: {}", scene_path.empty() ? "<built-in>" : scene_path, e.what());
    return kExitBadInput;
  } catch (const cisim::MeshError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  if (spec.source != "mesh") log_dimensions(cochlea.dimensions);
  spdlog::info("{}", cisim::describe_mesh(cochlea.wall));
  if (cochlea.membrane.triangle_count() > 0) spdlog::info("{}", cisim::describe_mesh(cochlea.membrane));
  const auto& e = cochlea.entry_point_mm;
  const auto& t = cochlea.entry_tangent;
  spdlog::info("entry point [{:.4f}, {:.4f}, {:.4f}] mm, entry tangent [{:.4f}, {:.4f}, {:.4f}]", e.x(), e.y(),
               e.z(), t.x(), t.y(), t.z());
  std::vector<const cisim::TriangleMesh*> meshes{&cochlea.wall};
  if (cochlea.membrane.triangle_count() > 0) meshes.push_back(&cochlea.membrane);
  try {
    cisim::save_mesh(out, meshes);
  } catch (const cisim::MeshError& err) {
    spdlog::error("{}", err.what());
    return kExitOutputError;
  }
  spdlog::info("wrote {}", out);
  return 0;
}

}  // namespace cisim::cli
