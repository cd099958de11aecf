/// @file static_output.cpp
/// @brief Layout of the static-solve HDF5 file: one group per concern, every dataset with
/// `units` and a one-line `description`.

#include "studies/io/static_output.hpp"

#include "studies/io/h5_file.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace cisim {
namespace {

/// Writes a 1-D float64 dataset with its units and description.
void put(h5::Writer& out, const std::string& path, const std::vector<double>& values,
         const std::string& units, const std::string& description) {
  out.write(path, values, units);
  out.write_attribute(path, "description", description);
}

/// Writes a 1-D int32 dataset with its units and description.
void put(h5::Writer& out, const std::string& path, const std::vector<int>& values,
         const std::string& units, const std::string& description) {
  out.write(path, values, units);
  out.write_attribute(path, "description", description);
}

/// Writes a rows x cols float64 dataset (row-major `values`) with its units and description.
void put_rows(h5::Writer& out, const std::string& path, const std::vector<double>& values,
              std::size_t cols, const std::string& units, const std::string& description) {
  out.write_matrix(path, values.data(), values.size() / cols, cols, units);
  out.write_attribute(path, "description", description);
}

/// Appends the three components of a vector to a row-major buffer.
void append(std::vector<double>& rows, const Eigen::Vector3d& v) {
  rows.insert(rows.end(), {v.x(), v.y(), v.z()});
}

/// "converged", or "failed: <reason>".
std::string status_text(const StaticResult& result) {
  if (result.converged) return "converged";
  return "failed: " + (result.failure_reason.empty() ? std::string("unspecified") : result.failure_reason);
}

/// Root attributes: the resolved scene, the build, where the scene came from, and the outcome.
void write_root_attributes(h5::Writer& out, const BeamScene& scene, const StaticResult& result,
                           const std::string& resolved_scene_toml, const std::string& build_info) {
  out.write_attribute("/", "scene", resolved_scene_toml);
  out.write_attribute("/", "cisim_build", build_info);
  out.write_attribute("/", "source", scene.source_name);
  out.write_attribute("/", "title", scene.title);
  out.write_attribute("/", "status", status_text(result));
}

/// /centreline: final node positions, orientations and the deformed arc length.
void write_centreline(h5::Writer& out, const BeamState& state) {
  std::vector<double> position;
  std::vector<double> arc_length;
  double s = 0.0;
  for (std::size_t i = 0; i < state.position_mm.size(); ++i) {
    append(position, state.position_mm[i]);
    // The rest lengths live in the model, which is not passed here; the deformed length
    // is what a reader of the final shape needs anyway.
    if (i > 0) s += (state.position_mm[i] - state.position_mm[i - 1]).norm();
    arc_length.push_back(s);
  }
  std::vector<double> orientation;
  for (const Eigen::Quaterniond& q : state.orientation) {
    orientation.insert(orientation.end(), {q.w(), q.x(), q.y(), q.z()});
  }
  put_rows(out, "/centreline/position", position, 3, "mm",
           "final node positions, base (node 0) to tip, x y z");
  put_rows(out, "/centreline/orientation", orientation, 4, "1",
           "final node orientations as unit quaternions w x y z, material frame to space");
  put(out, "/centreline/deformed_arc_length", arc_length, "mm",
      "cumulative distance between consecutive final node positions, from the base");
}

/// /load_history: one row per accepted load step.
void write_load_history(h5::Writer& out, const LoadSpec& load,
                        const std::vector<LoadStepRecord>& steps) {
  std::vector<double> load_factor, tip_position, tip_force, tip_moment, residual;
  std::vector<int> iterations, cuts;
  for (const LoadStepRecord& step : steps) {
    load_factor.push_back(step.load_factor);
    append(tip_position, step.tip_position_mm);
    append(tip_force, step.load_factor * load.tip_force_N);
    append(tip_moment, step.load_factor * load.tip_moment_N_mm);
    iterations.push_back(step.newton_iterations);
    residual.push_back(step.final_residual);
    cuts.push_back(step.cuts_before);
  }
  put(out, "/load_history/load_factor", load_factor, "1",
      "fraction of the scene's tip loads applied at each accepted step");
  put_rows(out, "/load_history/tip_position", tip_position, 3, "mm",
           "tip node position at each accepted step, x y z");
  put_rows(out, "/load_history/tip_force", tip_force, 3, "N",
           "dead tip force applied at each accepted step, x y z");
  put_rows(out, "/load_history/tip_moment", tip_moment, 3, "N*mm",
           "dead tip moment applied at each accepted step, x y z");
  put(out, "/load_history/newton_iterations", iterations, "1",
      "Newton iterations the accepted step took");
  put(out, "/load_history/residual", residual, "1",
      "relative residual at which each step was accepted");
  put(out, "/load_history/step_cuts", cuts, "1",
      "load-increment halvings before each step converged");
}

/// /solver: the residual after every Newton iteration, and the solve time.
void write_solver(h5::Writer& out, const StaticResult& result) {
  put(out, "/solver/residual_history", result.residual_history, "1",
      "relative residual after every Newton iteration, in order, cut attempts included");
  put(out, "/solver/residual_history_step", result.residual_history_step, "1",
      "accepted-step index of each residual_history entry, -1 for an attempt that was cut");
  out.write_attribute("/solver", "solve_time_ms", result.solve_time_ms);
}

/// /reaction: force and moment the clamp exerts on the beam.
void write_reaction(h5::Writer& out, const StaticResult& result) {
  const Eigen::Vector3d& f = result.base_reaction_force_N;
  const Eigen::Vector3d& m = result.base_reaction_moment_N_mm;
  put(out, "/reaction/base_force", std::vector<double>{f.x(), f.y(), f.z()}, "N",
      "reaction force at the clamped base, x y z");
  put(out, "/reaction/base_moment", std::vector<double>{m.x(), m.y(), m.z()}, "N*mm",
      "reaction moment at the clamped base about the base node, x y z");
}

}  // namespace

void write_static_result(const std::string& path, const BeamScene& scene, const StaticResult& result,
                         const std::string& resolved_scene_toml, const std::string& build_info) {
  h5::Writer out = h5::Writer::create(path);
  write_root_attributes(out, scene, result, resolved_scene_toml, build_info);
  write_centreline(out, result.final_state);
  write_load_history(out, scene.load, result.steps);
  write_solver(out, result);
  write_reaction(out, result);
  out.commit();
}

}  // namespace cisim
