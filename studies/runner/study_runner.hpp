#pragma once
/// @file study_runner.hpp
/// @brief Runs a study: every planned run as a oneTBB task on one shared, read-only geometry per
/// distinct cochlea, each finished run appended to the journal at once, the HDF5 file written
/// from the journal at the end (and as a snapshot every so often, so that a file is always
/// there to read). A stopped study, started again with the same command, runs only what is
/// missing; a run that fails or throws is recorded as failed and the study goes on.
///
/// Where the runs execute is the executor's business: oneTBB tasks in this process (the
/// default), or MPI ranks (studies/runner/mpi_study.hpp). The journal, the snapshots, the
/// progress and the output are the same whichever runs them, so the data are too.

#include "studies/design/design.hpp"
#include "studies/design/study.hpp"
#include "studies/runner/run_record.hpp"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cisim {

class StudyRunContext;

/// One of `count` disjoint slices of a study's runs: those with run_id % count == index
/// (interleaved, so that each slice gets every part of the design and about the same cost).
struct StudyShard {
  int index = 0;
  int count = 1;
  /// Whether this is the whole study.
  bool whole() const { return count == 1; }
  /// Whether run `run_id` belongs to the slice.
  bool contains(std::int64_t run_id) const { return run_id % count == index; }
};

/// Parses "i/n" (0 <= i < n); throws std::invalid_argument with the reason otherwise.
StudyShard parse_shard(const std::string& text);

/// How to run a study.
struct StudyRunOptions {
  int threads = 0;                  ///< worker threads; 0: one per core
  bool quiet = false;               ///< no progress lines
  bool fresh = false;               ///< discard an existing journal instead of continuing it
  double snapshot_interval_s = 60;  ///< rewrite the HDF5 file from the journal this often
  double sync_interval_s = 1;       ///< fdatasync the journal this often (records are flushed at once)
  const std::atomic<bool>* stop = nullptr;  ///< once true, no new run starts (Ctrl-C, SIGTERM)
  StudyShard shard;                 ///< the slice of the runs to do (default: all)
  int ranks = 1;                    ///< MPI ranks running the study (stored with the output)
  std::string build_info;           ///< stored with the output
  std::string git_commit;           ///< stored with the output
};

/// How a study ended.
struct StudyRunSummary {
  std::size_t runs_total = 0;       ///< in this sitting's scope: the study, or its shard
  std::size_t runs_done = 0;        ///< in the output, including those of earlier sittings
  std::size_t runs_resumed = 0;     ///< already in the journal when this sitting started
  std::size_t torn_records = 0;     ///< cut off the journal (a kill during a write)
  std::array<std::size_t, 6> outcomes{};  ///< runs per InsertionStatus
  bool interrupted = false;         ///< stopped before every run was done
  bool already_complete = false;    ///< the output already held this complete study (or shard)
  double wall_time_s = 0.0;         ///< of this sitting
};

/// Hands each finished run's record on; called from any thread.
using RecordSink = std::function<void(const RunRecord&)>;
/// Whether to start no new run (a signal, a journal that cannot be written); thread-safe.
using StopQuery = std::function<bool()>;
/// The runs a sitting still has to do: their ids, in run_id order, and the plan that makes each.
struct PendingRuns {
  const StudyPlan& plan;
  std::vector<std::int64_t> ids;
  std::size_t size() const { return ids.size(); }
  /// The plan of the i-th pending run.
  RunPlan operator[](std::size_t i) const { return plan.run(ids[i]); }
};

/// Carries out `pending`, passing every finished record to the sink as soon as it ends; starts
/// no new run once `stop` says so, and returns when no run is under way.
using RunExecutor =
    std::function<void(const PendingRuns& pending, const RecordSink& finished, const StopQuery& stop)>;

/// The default executor: the pending runs as oneTBB tasks on `threads` threads (0: one per core)
/// of this process, in run_id order as far as the scheduler keeps it.
void run_locally(StudyRunContext& context, const PendingRuns& pending, int threads, const RecordSink& finished,
                 const StopQuery& stop);

/// Runs (or continues) `study` (or its shard), writing `output_path` and, while running,
/// `output_path.journal` (removed once the output is complete). Throws std::runtime_error if the
/// study itself cannot run (the journal belongs to another study, the output cannot be written).
StudyRunSummary run_study(const StudySpec& study, const std::string& output_path, const StudyRunOptions& options);

/// The same, with the runs carried out by `executor` instead of this process's threads.
StudyRunSummary run_study(const StudySpec& study, const std::string& output_path, const StudyRunOptions& options,
                          const RunExecutor& executor);

/// The study's identity: a hash of the resolved study, without where its files were named.
std::uint64_t study_hash(const StudySpec& study);

/// The `status` attribute of a finished output: "complete", or "complete shard i/n".
std::string complete_status(const StudyShard& shard);

}  // namespace cisim
