#pragma once
/// @file study_runner.hpp
/// @brief Runs a study: every planned run as a oneTBB task on one shared, read-only geometry per
/// distinct cochlea, each finished run appended to the journal at once, the HDF5 file written
/// from the journal at the end (and as a snapshot every so often, so that a file is always
/// there to read). A stopped study, started again with the same command, runs only what is
/// missing; a run that fails or throws is recorded as failed and the study goes on.

#include "studies/design/design.hpp"
#include "studies/design/study.hpp"

#include <array>
#include <atomic>
#include <cstddef>
#include <string>

namespace cisim {

/// How to run a study.
struct StudyRunOptions {
  int threads = 0;                  ///< worker threads; 0: one per core
  bool quiet = false;               ///< no progress lines
  bool fresh = false;               ///< discard an existing journal instead of continuing it
  double snapshot_interval_s = 60;  ///< rewrite the HDF5 file from the journal this often
  double sync_interval_s = 1;       ///< fdatasync the journal this often (records are flushed at once)
  const std::atomic<bool>* stop = nullptr;  ///< once true, no new run starts (Ctrl-C, SIGTERM)
  std::string build_info;           ///< stored with the output
  std::string git_commit;           ///< stored with the output
};

/// How a study ended.
struct StudyRunSummary {
  std::size_t runs_total = 0;
  std::size_t runs_done = 0;        ///< in the output, including those of earlier sittings
  std::size_t runs_resumed = 0;     ///< already in the journal when this sitting started
  std::size_t torn_records = 0;     ///< cut off the journal (a kill during a write)
  std::array<std::size_t, 6> outcomes{};  ///< runs per InsertionStatus
  bool interrupted = false;         ///< stopped before every run was done
  bool already_complete = false;    ///< the output already held this complete study
  double wall_time_s = 0.0;         ///< of this sitting
};

/// Runs (or continues) `study`, writing `output_path` and, while running, `output_path.journal`
/// (removed once the output is complete). Throws std::runtime_error if the study itself cannot
/// run (the journal belongs to another study, the output cannot be written).
StudyRunSummary run_study(const StudySpec& study, const std::string& output_path, const StudyRunOptions& options);

}  // namespace cisim
