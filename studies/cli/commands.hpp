/// @file commands.hpp
/// @brief The `cisim` subcommands, each a function that returns the command's exit code.
#pragma once

#include "engine/scene/scene.hpp"

#include <spdlog/spdlog.h>

#include <optional>
#include <string>
#include <vector>

#if CISIM_WITH_MPI
#include "studies/runner/mpi_study.hpp"
#else
namespace cisim {
/// Without MPI no session ever exists: run_sweep is only handed a null one.
struct MpiSession {
  int rank() const { return 0; }
  int size() const { return 1; }
};
}  // namespace cisim
#endif

namespace cisim::cli {

// Exit codes a script can tell apart.
constexpr int kExitBadInput = 2;     // the scene was refused; nothing written
constexpr int kExitNotConverged = 3; // the solve failed numerically; the output records why
constexpr int kExitOutputError = 4;  // the output could not be written

/// Version, compiler, flags and SIMD width, stored with every output.
std::string build_info();

/// The output path: as given, else `input_path`'s name with .h5 in the working directory, else
/// (no input: the built-in scene or study) `fallback`.
std::string output_beside(const std::string& given, const std::string& input_path, const char* fallback);

/// `parse()`'s result, or empty once the refusal it threw (a SceneError) is logged.
template <class Parse>
auto parsed_or_logged(Parse&& parse) -> std::optional<decltype(parse())> {
  try {
    return parse();
  } catch (const SceneError& e) {
    spdlog::error("{}", e.what());
    return std::nullopt;
  }
}

/// `cisim run`: solves a scene (none: the built-in insertion) into `out_given` (or its name with .h5).
int run_scene(const std::string& scene_path, const std::string& out_given, bool frames, const std::string& png,
              const std::string& preset);

/// `cisim geometry`: builds the scene's cochlea and writes its walls and membrane as one mesh file.
int run_geometry(const std::string& scene_path, const std::string& out_given);

/// What `cisim sweep` was asked.
struct SweepRequest {
  std::string study_path, output;
  int threads = 0;
  bool quiet = false, fresh = false, print_output = false;
  double snapshot_s = 60.0;
  std::string shard;  ///< "i/n", or empty: the whole study
};

/// `cisim sweep`: runs (or continues) a study, or one shard of it, and prints its outcome counts.
/// With `mpi`, on every rank of the job (rank 0 reports).
int run_sweep(const SweepRequest& request, const cisim::MpiSession* mpi);

/// `cisim design`: a study's planned runs as CSV, the unit Saltelli design, or one run's scene.
int run_design(const std::string& study_path, int unit_saltelli_samples, int unit_dimensions, long long run_scene_id);

/// `cisim merge`: the shards' files of a study combined into the file one sweep would write.
int run_merge(const std::string& study_path, const std::vector<std::string>& inputs, const std::string& out);

}  // namespace cisim::cli
