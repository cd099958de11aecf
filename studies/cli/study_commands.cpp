/// @file study_commands.cpp
/// @brief `cisim sweep`, `cisim design` and `cisim merge`: a study run, planned or merged.

#include "studies/cli/commands.hpp"

#include "engine/scene/scene.hpp"
#include "studies/design/design.hpp"
#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/runner/study_merge.hpp"
#include "studies/runner/study_runner.hpp"

#include "git_commit.hpp"  // generated: CISIM_GIT_COMMIT

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <optional>

namespace cisim::cli {
namespace {

/// Set by the first SIGINT or SIGTERM: the study starts no new run, finishes those under way,
/// writes its file and exits; a second signal kills it at once (the journal keeps every run).
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int signal) {
  g_signal = signal;
  g_stop.store(true);
  std::signal(signal, SIG_DFL);
}

/// The study's output path: -o, else the study's `output`, else its name with .h5.
std::string study_output_path(const std::string& given, const cisim::StudySpec& study, const std::string& study_path) {
  if (given.empty() && !study.output.empty()) return study.output;
  return output_beside(given, study_path, "cisim_study.h5");
}

/// Reads the study file (the built-in study when none is given); logs why on failure.
std::optional<cisim::StudySpec> load_study(const std::string& study_path) {
  return parsed_or_logged([&] {
    return study_path.empty() ? cisim::parse_study_text(cisim::default_study_toml(), "<built-in study>")
                              : cisim::parse_study_file(study_path);
  });
}

/// "12 complete, 3 blocked": the non-zero outcome counts.
std::string outcome_text(const std::array<std::size_t, 6>& outcomes) {
  std::string counts;
  for (std::size_t s = 0; s < outcomes.size(); ++s) {
    if (outcomes[s] == 0) continue;
    counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", outcomes[s],
                          cisim::status_name(static_cast<cisim::InsertionStatus>(s)));
  }
  return counts.empty() ? "none" : counts;
}

}  // namespace

/// `cisim sweep`: runs (or continues) a study, or one shard of it, and prints its outcome counts.
/// With `mpi`, on every rank of the job (rank 0 reports).
int run_sweep(const SweepRequest& request, const cisim::MpiSession* mpi) {
  const bool reporter = mpi == nullptr || mpi->rank() == 0;
  const std::optional<cisim::StudySpec> parsed = load_study(request.study_path);
  if (!parsed) return kExitBadInput;
  const cisim::StudySpec& study = *parsed;
  cisim::StudyShard shard;
  if (!request.shard.empty()) {
    try {
      shard = cisim::parse_shard(request.shard);
    } catch (const std::invalid_argument& e) {
      spdlog::error("--shard {}", e.what());
      return kExitBadInput;
    }
  }
  std::string out = study_output_path(request.output, study, request.study_path);
  if (request.output.empty() && !shard.whole()) {
    // Each shard its own file by default, so that a job array's tasks never share one.
    const std::filesystem::path p(out);
    out = (p.parent_path() / fmt::format("{}.shard{}of{}.h5", p.stem().string(), shard.index, shard.count)).string();
  }
  if (request.print_output) {
    if (reporter) std::cout << out << "\n";
    return 0;
  }
  spdlog::info("study {}: {}", study.source_name, study.title.empty() ? "(untitled)" : study.title);
  spdlog::info("{} design, {} cells x {} repetitions = {} runs of {}; output {}", cisim::design_name(study.design),
               study.samples, study.repetitions.count,
               static_cast<long long>(study.samples) * study.repetitions.count, study.scene_source, out);
  if (!shard.whole()) spdlog::info("shard {}/{}: the runs with run_id % {} == {}", shard.index, shard.count, shard.count, shard.index);
  if (mpi != nullptr) spdlog::info("{} MPI ranks; rank 0 writes the output", mpi->size());
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  cisim::StudyRunOptions options;
  options.threads = request.threads;
  options.quiet = request.quiet;
  options.fresh = request.fresh;
  options.snapshot_interval_s = request.snapshot_s;
  options.stop = &g_stop;
  options.shard = shard;
  options.build_info = build_info();
  options.git_commit = CISIM_GIT_COMMIT;
  cisim::StudyRunSummary summary;
  try {
#if CISIM_WITH_MPI
    summary = mpi != nullptr ? cisim::run_study_mpi(*mpi, study, out, options) : cisim::run_study(study, out, options);
#else
    summary = cisim::run_study(study, out, options);
#endif
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitOutputError;
  }
  if (!reporter) return 0;
  const std::string what = shard.whole() ? "study" : fmt::format("shard {}/{}", shard.index, shard.count);
  if (summary.already_complete) {
    spdlog::info("{} already holds this {}, complete: nothing to run (--fresh runs it again)", out, what);
    return 0;
  }
  const std::size_t ran = summary.runs_done - summary.runs_resumed;
  spdlog::info("{} of {} runs done ({} this time, in {:.1f} s: {:.3f} runs/s); outcomes: {}", summary.runs_done,
               summary.runs_total, ran, summary.wall_time_s,
               summary.wall_time_s > 0 ? static_cast<double>(ran) / summary.wall_time_s : 0.0,
               outcome_text(summary.outcomes));
  if (summary.interrupted) {
    spdlog::warn("stopped before the end; {} holds the {} finished runs; run the same command to continue", out,
                 summary.runs_done);
    return 128 + (g_signal != 0 ? static_cast<int>(g_signal) : SIGINT);
  }
  spdlog::info("wrote {}", out);
  if (!shard.whole()) spdlog::info("when every shard is done: cisim merge {} -o <study>.h5 <the shards' files>",
                                   request.study_path.empty() ? "" : "--study " + request.study_path);
  return 0;
}

/// `cisim design`: the study's planned runs as CSV (run_id, then each parameter), or with
/// `unit_saltelli_samples` > 0 the Saltelli design in the unit cube (for the model-function mode
/// of studies/plots/sensitivity.py, which needs no simulator).
int run_design(const std::string& study_path, int unit_saltelli_samples, int unit_dimensions, long long run_scene_id) {
  if (unit_saltelli_samples > 0) {
    const std::vector<double> u = cisim::saltelli_unit_points(unit_saltelli_samples, unit_dimensions);
    std::string header;
    for (int j = 0; j < unit_dimensions; ++j) header += fmt::format("{}u{}", j ? "," : "", j);
    std::cout << header << "\n";
    for (std::size_t i = 0; i < u.size(); i += static_cast<std::size_t>(unit_dimensions)) {
      std::string line;
      for (int j = 0; j < unit_dimensions; ++j) line += fmt::format("{}{:.17g}", j ? "," : "", u[i + static_cast<std::size_t>(j)]);
      std::cout << line << "\n";
    }
    return 0;
  }
  const std::optional<cisim::StudySpec> study = load_study(study_path);
  if (!study) return kExitBadInput;
  if (run_scene_id >= 0) {
    // One run's scene, resolved: `cisim run` on it repeats the run, bit for bit.
    const cisim::StudyPlan plan(*study);
    if (static_cast<std::size_t>(run_scene_id) >= plan.size()) {
      spdlog::error("--run-scene {}: the study has runs 0 to {}", run_scene_id, plan.size() - 1);
      return kExitBadInput;
    }
    const cisim::RunPlan run = plan.run(run_scene_id);
    try {
      const cisim::ScenePatcher patcher(study->base_scene_toml, study->scene_source);
      cisim::BeamScene scene = patcher.scene(study->parameters, run.values, run.tilt_deg, run.tilt_direction_deg,
                                             fmt::format("{} run {}", study->source_name, run.run_id));
      std::cout << "# run " << run.run_id << " of " << study->source_name << "\n" << cisim::to_toml(scene);
    } catch (const cisim::SceneError& e) {
      spdlog::error("{}", e.what());
      return kExitBadInput;
    }
    return 0;
  }
  std::string header = "run_id,cell,repetition,tilt_deg,tilt_direction_deg";
  for (const cisim::ParameterSpec& p : study->parameters) header += "," + p.path;
  std::cout << header << "\n";
  const cisim::StudyPlan plan(*study);
  for (std::size_t id = 0; id < plan.size(); ++id) {
    const cisim::RunPlan run = plan.run(static_cast<std::int64_t>(id));
    std::string line = fmt::format("{},{},{},{:.17g},{:.17g}", run.run_id, run.cell, run.repetition, run.tilt_deg,
                                   run.tilt_direction_deg);
    for (double v : run.values) line += fmt::format(",{:.17g}", v);
    std::cout << line << "\n";
  }
  return 0;
}

/// `cisim merge`: the shards' files of a study combined into the file one sweep would write.
int run_merge(const std::string& study_path, const std::vector<std::string>& inputs, const std::string& out) {
  const std::optional<cisim::StudySpec> study = load_study(study_path);
  if (!study) return kExitBadInput;
  cisim::StudyOutputInfo info;
  info.build_info = build_info();
  info.git_commit = CISIM_GIT_COMMIT;
  cisim::StudyMergeSummary summary;
  try {
    summary = cisim::merge_study_files(*study, inputs, out, info);
  } catch (const cisim::h5::Error& e) {
    spdlog::error("{}", e.what());
    return kExitOutputError;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  spdlog::info("merged {} files: {} of {} runs{}; outcomes: {}", inputs.size(), summary.runs_merged,
               summary.runs_total, summary.duplicates ? fmt::format(" ({} found twice, identical)", summary.duplicates) : "",
               outcome_text(summary.outcomes));
  if (!summary.complete()) {
    spdlog::warn("{} is partial: {} runs are in none of the files (merge the missing shards too)", out,
                 summary.runs_total - summary.runs_merged);
  }
  spdlog::info("wrote {}", out);
  return 0;
}

}  // namespace cisim::cli
