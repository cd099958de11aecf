#pragma once
/// @file h5_layout.hpp
/// @brief Internal to studies/io: the pieces every output file shares (datasets with `units` and
/// a `description`, the root attributes, the final centreline), so that the static and the
/// contact files lay them out identically.

#include "engine/beam/beam_model.hpp"
#include "engine/scene/scene.hpp"
#include "studies/io/h5_file.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace cisim::h5_layout {

/// Writes a 1-D float64 dataset with its units and description.
inline void put(h5::Writer& out, const std::string& path, const std::vector<double>& values,
                const std::string& units, const std::string& description) {
  out.write(path, values, units);
  out.write_attribute(path, "description", description);
}

/// Writes a 1-D int32 dataset with its units and description.
inline void put(h5::Writer& out, const std::string& path, const std::vector<int>& values,
                const std::string& units, const std::string& description) {
  out.write(path, values, units);
  out.write_attribute(path, "description", description);
}

/// Writes a rows x cols float64 dataset (row-major `values`) with its units and description.
inline void put_rows(h5::Writer& out, const std::string& path, const std::vector<double>& values,
                     std::size_t cols, const std::string& units, const std::string& description) {
  out.write_matrix(path, values.data(), values.size() / cols, cols, units);
  out.write_attribute(path, "description", description);
}

/// Appends the three components of a vector to a row-major buffer.
inline void append(std::vector<double>& rows, const Eigen::Vector3d& v) {
  rows.insert(rows.end(), {v.x(), v.y(), v.z()});
}

/// The /load_history columns the static and the contact files share, one row per accepted step.
struct LoadHistory {
  std::vector<double> load_factor, tip_position, tip_force, tip_moment, residual;
  std::vector<int> iterations, cuts;

  /// Adds an accepted step at `factor` of `load`.
  void add(double factor, const Eigen::Vector3d& tip_mm, const LoadSpec& load, int newton_iterations,
           double final_residual, int cuts_before) {
    load_factor.push_back(factor);
    append(tip_position, tip_mm);
    append(tip_force, 1e3 * factor * load.tip_force_N);
    append(tip_moment, 1e3 * factor * load.tip_moment_N_mm);
    iterations.push_back(newton_iterations);
    residual.push_back(final_residual);
    cuts.push_back(cuts_before);
  }

  /// Writes them; `loaded` says what the load factor scales, `residual_meaning` what the residual is.
  void write(h5::Writer& out, const std::string& loaded, const std::string& residual_meaning) const {
    put(out, "/load_history/load_factor", load_factor, "1",
        "fraction of the scene's " + loaded + " applied at each accepted step");
    put_rows(out, "/load_history/tip_position", tip_position, 3, "mm", "tip node position at each accepted step, x y z");
    put_rows(out, "/load_history/tip_force", tip_force, 3, "mN", "dead tip force applied at each accepted step, x y z");
    put_rows(out, "/load_history/tip_moment", tip_moment, 3, "mN*mm",
             "dead tip moment applied at each accepted step, x y z");
    put(out, "/load_history/newton_iterations", iterations, "1", "Newton iterations the accepted step took");
    put(out, "/load_history/residual", residual, "1", residual_meaning);
    put(out, "/load_history/step_cuts", cuts, "1", "load-increment halvings before each step converged");
  }
};

/// "converged", or "failed: <reason>".
inline std::string status_text(bool converged, const std::string& failure_reason) {
  if (converged) return "converged";
  return "failed: " + (failure_reason.empty() ? std::string("unspecified") : failure_reason);
}

/// Root attributes: the resolved scene, the build, where the scene came from, and the outcome.
inline void write_root_attributes(h5::Writer& out, const BeamScene& scene, const std::string& status,
                                  const std::string& resolved_scene_toml, const std::string& build_info) {
  out.write_attribute("/", "scene", resolved_scene_toml);
  out.write_attribute("/", "cisim_build", build_info);
  out.write_attribute("/", "source", scene.source_name);
  out.write_attribute("/", "title", scene.title);
  out.write_attribute("/", "status", status);
}

/// /centreline: final node positions, orientations and the deformed arc length.
inline void write_centreline(h5::Writer& out, const BeamState& state) {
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

}  // namespace cisim::h5_layout
