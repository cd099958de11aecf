#pragma once
/// @file study.hpp
/// @brief A sensitivity study: a base scene, the scene values to vary, a design that picks
/// their values, and repetitions that perturb the tool's pose. Read from a TOML study file
/// (studies/design/study_toml.cpp); planned into runs by studies/design/design.hpp.

#include "engine/scene/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace cisim {

/// How the varied values are chosen.
enum class DesignKind { grid, monte_carlo, latin_hypercube, sobol, saltelli };

/// "grid", "monte_carlo", "latin_hypercube", "sobol" or "saltelli".
const char* design_name(DesignKind kind);

/// The distribution of a parameter in a random (non-grid) design.
enum class Distribution { uniform, normal, log_normal, log_uniform };

/// "uniform", "normal", "log_normal" or "log_uniform".
const char* distribution_name(Distribution distribution);

/// One varied scene value.
struct ParameterSpec {
  std::string path;              ///< the scene key, e.g. "insertion.angle_deg" or
                                 ///< "implant.sections[0].youngs_modulus_MPa"
  bool integer = false;          ///< the scene key holds an integer (values are rounded)
  std::vector<double> values;    ///< grid: the values, in the key's own unit
  Distribution distribution = Distribution::uniform;  ///< random designs
  double min = 0.0, max = 0.0;   ///< uniform; log_uniform (both > 0: uniform in the logarithm)
  double mean = 0.0, sd = 0.0;   ///< normal
  double median = 0.0, sigma = 0.0;  ///< log_normal: median and the sd of its logarithm
};

/// Per-run perturbations of the tool's pose, the same for every design.
struct RepetitionSpec {
  int count = 1;                 ///< runs per design point
  /// Each run tilts the insertion axis by an angle ~ |N(0, sd)| in a random direction about
  /// it, so that a cell's repetitions sample a surgeon's aim; 0: no perturbation.
  double tool_tilt_sd_deg = 0.0;
};

/// A whole study, validated: every path names a number in the base scene, every grid value
/// gives a valid scene.
struct StudySpec {
  std::string source_name;       ///< the study file, or "<built-in study>"
  std::string title;
  std::string scene_source;      ///< the base scene's file (absolute), or "<built-in insertion>"
  std::string base_scene_toml;   ///< the base scene, resolved (every key explicit)
  std::uint64_t seed = 1;        ///< the study seed: every random number derives from it
  DesignKind design = DesignKind::grid;
  int samples = 0;               ///< design points of a random design (grid: the product;
                                 ///< saltelli: base_samples (2D + 2))
  int base_samples = 0;          ///< saltelli: N, the base samples (SALib's N)
  RepetitionSpec repetitions;
  std::vector<ParameterSpec> parameters;
  std::string output;            ///< the HDF5 file named in the study (may be empty)
};

/// Reads and validates a study file; throws SceneError naming the file, line and key.
StudySpec parse_study_file(const std::string& path);
/// Reads and validates study text; relative scene paths start at the current directory.
StudySpec parse_study_text(const std::string& text, const std::string& source_name);
/// The resolved study as JSON (stored with the output; two studies with the same JSON give the
/// same runs).
std::string study_json(const StudySpec& study);
/// The unit a scene key's name spells ("insertion.angle_deg" -> "deg", "contact.friction" -> "1").
std::string units_of_key(const std::string& path);
/// The built-in study (what `cisim sweep` runs with no file), as TOML text: angles 0 to 85 deg
/// in steps of 5, friction 0.05 to 0.6, on the built-in insertion, 3 repetitions.
const std::string& default_study_toml();

}  // namespace cisim
