/// @file static_output.cpp
/// @brief Layout of the static-solve HDF5 file: one group per concern, every dataset with
/// `units` and a one-line `description`.

#include "studies/io/static_output.hpp"

#include "studies/io/h5_file.hpp"
#include "studies/io/h5_layout.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace cisim {
namespace {

using h5_layout::append;
using h5_layout::put;
using h5_layout::put_rows;

/// /load_history: one row per accepted load step.
void write_load_history(h5::Writer& out, const LoadSpec& load,
                        const std::vector<LoadStepRecord>& steps) {
  h5_layout::LoadHistory history;
  for (const LoadStepRecord& step : steps)
    history.add(step.load_factor, step.tip_position_mm, load, step.newton_iterations, step.final_residual,
                step.cuts_before);
  history.write(out, "tip loads", "relative residual at which each step was accepted");
}

/// /solver: the residual after every Newton iteration, and the solve time.
void write_solver(h5::Writer& out, const StaticResult& result) {
  put(out, "/solver/residual_history", result.residual_history, "1",
      "relative residual after every Newton iteration, in order, cut attempts included");
  put(out, "/solver/residual_history_step", result.residual_history_step, "1",
      "accepted-step index of each residual_history entry, -1 for an attempt that was cut");
  out.write_attribute("/solver", "solve_time_ms", result.solve_time_ms);
  // Why it failed, by kind (SolveFailureKind; "none" when it converged), for scripts to count.
  out.write_attribute("/solver", "failure_kind", std::string(failure_kind_name(result.failure.kind)));
}

/// /reaction: force and moment the clamp exerts on the beam.
void write_reaction(h5::Writer& out, const StaticResult& result) {
  const Eigen::Vector3d f = 1e3 * result.base_reaction_force_N;  // mN, as every force the files hold
  const Eigen::Vector3d m = 1e3 * result.base_reaction_moment_N_mm;
  put(out, "/reaction/base_force", std::vector<double>{f.x(), f.y(), f.z()}, "mN",
      "reaction force at the clamped base, x y z");
  put(out, "/reaction/base_moment", std::vector<double>{m.x(), m.y(), m.z()}, "mN*mm",
      "reaction moment at the clamped base about the base node, x y z");
}

}  // namespace

void write_static_result(const std::string& path, const BeamScene& scene, const StaticResult& result,
                         const std::string& resolved_scene_toml, const std::string& build_info) {
  h5::Writer out = h5::Writer::create(path);
  h5_layout::write_root_attributes(out, scene, h5_layout::status_text(result.converged, describe(result.failure)),
                                   resolved_scene_toml, build_info);
  h5_layout::write_centreline(out, result.final_state);
  write_load_history(out, scene.load, result.steps);
  write_solver(out, result);
  write_reaction(out, result);
  out.commit();
}

}  // namespace cisim
