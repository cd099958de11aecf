/// @file mpi_study.cpp
/// @brief Rank 0: a service thread that answers the ranks' requests for runs and takes their
/// records into the journal, beside its own oneTBB threads. Other ranks: oneTBB threads that
/// ask for a run, run it, and send its record back.
///
/// Messages (MPI_COMM_WORLD, to and from rank 0): request (empty), assign (one int64 run_id, or
/// -1: no run is left), result (a record's journal bytes), done (empty: the rank asks no more).

#include "studies/runner/mpi_study.hpp"

#include "studies/runner/run_context.hpp"

#include <mpi.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace cisim {
namespace {

constexpr int kTagRequest = 1, kTagAssign = 2, kTagResult = 3, kTagDone = 4;

/// Hands the pending runs out one at a time, to rank 0's threads and to the other ranks.
class Dispenser {
 public:
  /// Opens the pending runs; records that come back go to `finished`.
  void open(const PendingRuns& pending, const RecordSink& finished, const StopQuery& stop) {
    const std::lock_guard lock(mutex_);
    pending_ = &pending;
    finished_ = finished;
    stop_ = stop;
    state_ = State::open;
  }
  /// No run is handed out any more (requests are answered "none").
  void close() {
    const std::lock_guard lock(mutex_);
    state_ = State::closed;
  }
  /// Whether requests must wait (the study is not open yet).
  bool waiting() {
    const std::lock_guard lock(mutex_);
    return state_ == State::waiting;
  }
  /// The next run's id, or -1 when none is left (or the study stops).
  std::int64_t take(bool remote) {
    const std::lock_guard lock(mutex_);
    if (state_ != State::open || (stop_ && stop_()) || next_ >= pending_->size()) return -1;
    if (remote) ++remote_outstanding_;
    return pending_->ids[next_++];
  }
  /// A record from another rank; once closed, the study has ended and the record is dropped
  /// (not counted: the same command runs it again).
  void returned(const RunRecord& record) {
    const std::lock_guard lock(mutex_);
    if (state_ == State::open) finished_(record);
    --remote_outstanding_;
    returned_.notify_all();
  }
  /// Waits until no run handed to another rank is still out, and none will be handed out.
  void wait_until_all_returned() {
    std::unique_lock lock(mutex_);
    while (!(remote_outstanding_ == 0 && (next_ >= pending_->size() || stop_())))
      returned_.wait_for(lock, std::chrono::milliseconds(100));  // the stop flag is polled
  }

 private:
  enum class State { waiting, open, closed };
  std::mutex mutex_;
  std::condition_variable returned_;
  State state_ = State::waiting;
  const PendingRuns* pending_ = nullptr;
  RecordSink finished_;
  StopQuery stop_;
  std::size_t next_ = 0, remote_outstanding_ = 0;
};

/// Rank 0's service: answers requests, takes results in, until every other rank said done.
void serve_ranks(const MpiSession& mpi, Dispenser& dispenser) {
  std::deque<int> requesters;  // ranks waiting for an answer, in arrival order
  int done = 0;
  std::string bytes;
  while (done < mpi.size() - 1) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      const int from = status.MPI_SOURCE;
      if (status.MPI_TAG == kTagResult) {
        int size = 0;
        MPI_Get_count(&status, MPI_BYTE, &size);
        bytes.resize(static_cast<std::size_t>(size));
        MPI_Recv(bytes.data(), size, MPI_BYTE, from, kTagResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        RunRecord record;
        try {
          record = deserialise(bytes);
        } catch (const std::exception& e) {
          spdlog::error("rank {} sent a record that cannot be read ({}): stopping the job", from, e.what());
          mpi.abort(4);
        }
        dispenser.returned(record);
      } else {
        MPI_Recv(nullptr, 0, MPI_BYTE, from, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (status.MPI_TAG == kTagRequest) requesters.push_back(from);
        else if (status.MPI_TAG == kTagDone) ++done;
      }
    }
    while (!requesters.empty() && !dispenser.waiting()) {
      const std::int64_t run_id = dispenser.take(true);
      MPI_Send(&run_id, 1, MPI_INT64_T, requesters.front(), kTagAssign, MPI_COMM_WORLD);
      requesters.pop_front();
    }
    if (!flag) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
}

/// `threads` oneTBB slots, each running `slot` until it returns.
template <typename Slot>
void run_slots(int threads, const Slot& slot) {
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, threads, 1),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int i = r.begin(); i != r.end(); ++i) slot();
                      },
                      tbb::simple_partitioner());
  });
}

/// A rank other than 0: asks for runs, runs them, sends their records, until none is left.
void serve_runs(const StudySpec& study, int threads, const std::atomic<bool>* stop) {
  const StudyPlan plan(study);
  StudyRunContext context(study);
  std::mutex mpi_mutex;  // MPI_THREAD_SERIALIZED: one thread at a time
  run_slots(threads, [&] {
    for (;;) {
      if (stop != nullptr && stop->load()) return;
      std::int64_t run_id = -1;
      {
        const std::lock_guard lock(mpi_mutex);
        MPI_Send(nullptr, 0, MPI_BYTE, 0, kTagRequest, MPI_COMM_WORLD);
        MPI_Recv(&run_id, 1, MPI_INT64_T, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      }
      if (run_id < 0 || static_cast<std::size_t>(run_id) >= plan.size()) return;
      const std::string bytes = serialise(context.run(plan.run(run_id)));
      if (bytes.size() > static_cast<std::size_t>(INT_MAX))
        throw std::runtime_error("a run's record is larger than one MPI message (2 GiB)");
      const std::lock_guard lock(mpi_mutex);
      MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD);
    }
  });
  MPI_Send(nullptr, 0, MPI_BYTE, 0, kTagDone, MPI_COMM_WORLD);
}

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error("this MPI library does not allow calls from more than one thread "
                             "(MPI_THREAD_SERIALIZED), which cisim sweep needs");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &node_size_);
  MPI_Comm_free(&node);
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);  // not reached: MPI_Abort ends the process
}

StudyRunSummary run_study_mpi(const MpiSession& mpi, const StudySpec& study, const std::string& output_path,
                              StudyRunOptions options) {
  const int threads =
      options.threads > 0 ? options.threads : std::max(1, tbb::info::default_concurrency() / mpi.ranks_on_node());
  cpu_set_t allowed;
  if (::sched_getaffinity(0, sizeof(allowed), &allowed) == 0 && CPU_COUNT(&allowed) < threads) {
    // Open MPI binds each rank to one core when it starts 2 ranks or fewer: its threads would
    // then share that core.
    spdlog::warn("rank {} may use {} cores but runs {} threads: start mpirun with --bind-to none, or give each "
                 "rank its cores (--map-by slot:PE={})",
                 mpi.rank(), CPU_COUNT(&allowed), threads, threads);
  }
  if (mpi.rank() != 0) {
    serve_runs(study, threads, options.stop);
    return {};
  }
  options.ranks = mpi.size();
  Dispenser dispenser;
  std::thread service([&] { serve_ranks(mpi, dispenser); });
  StudyRunContext context(study);
  StudyRunSummary summary;
  std::exception_ptr error;
  try {
    summary = run_study(study, output_path, options,
                        [&](const PendingRuns& pending, const RecordSink& finished, const StopQuery& stop) {
                          dispenser.open(pending, finished, stop);
                          struct CloseOnExit {
                            Dispenser& d;
                            ~CloseOnExit() { d.close(); }  // the sink dies with run_study's journal
                          } closer{dispenser};
                          run_slots(threads, [&] {
                            for (std::int64_t id; (id = dispenser.take(false)) >= 0;)
                              finished(context.run(pending.plan.run(id)));
                          });
                          dispenser.wait_until_all_returned();
                        });
  } catch (...) {
    error = std::current_exception();
  }
  dispenser.close();  // the other ranks are told "none left", say done, and the service ends
  service.join();
  if (error) std::rethrow_exception(error);
  return summary;
}

}  // namespace cisim
