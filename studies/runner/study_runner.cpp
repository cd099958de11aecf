/// @file study_runner.cpp
/// @brief The study runner: the pending runs, the journal, progress, snapshots and the output; the
/// runs themselves go to an executor (this process's oneTBB tasks by default).

#include "studies/runner/study_runner.hpp"

#include "engine/insertion/insertion.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/io/study_output.hpp"
#include "studies/runner/journal.hpp"
#include "studies/runner/run_context.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

namespace cisim {
namespace {

using Clock = std::chrono::steady_clock;

/// Now, as ISO 8601 UTC.
std::string utc_now() {
  return fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", fmt::gmtime(std::time(nullptr)));
}

/// The CPU's model name, from /proc/cpuinfo.
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

/// "1 h 02 min", "3 min 05 s", "12 s".
std::string duration_text(double seconds) {
  if (!(seconds >= 0.0) || seconds > 1e8) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{} h {:02} min", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{} min {:02} s", s / 60, s % 60);
  return fmt::format("{} s", s);
}

/// Whether `output_path` already holds this study (or shard), complete.
bool output_is_complete(const std::string& output_path, const StudySpec& study, const StudyShard& shard) {
  std::error_code ec;
  if (!std::filesystem::exists(output_path, ec)) return false;
  try {
    const h5::Reader in(output_path);
    return in.has_attribute("/", "study_hash") && in.read_string_attribute("/", "status") == complete_status(shard) &&
           in.read_string_attribute("/", "study_hash") == fmt::format("{:016x}", study_hash(study));
  } catch (const h5::Error&) {
    return false;
  }
}

}  // namespace

StudyShard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [&](const std::string& part, const char* what) {
    std::size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (part.empty() || used != part.size())
      throw std::invalid_argument(fmt::format("'{}' is not i/n: its {} '{}' is not a whole number", text, what, part));
    return v;
  };
  if (slash == std::string::npos) throw std::invalid_argument(fmt::format("'{}' is not i/n (for example 0/4)", text));
  const long long i = number(text.substr(0, slash), "index");
  const long long n = number(text.substr(slash + 1), "count");
  if (n < 1 || n > 1000000) throw std::invalid_argument(fmt::format("'{}': the count must be 1 to 1000000", text));
  if (i < 0 || i >= n) throw std::invalid_argument(fmt::format("'{}': the index must be 0 to {} (n - 1)", text, n - 1));
  return StudyShard{static_cast<int>(i), static_cast<int>(n)};
}

std::uint64_t study_hash(const StudySpec& study) {
  StudySpec anonymous = study;
  anonymous.source_name.clear();
  anonymous.scene_source.clear();
  anonymous.output.clear();
  return fnv1a64(study_json(anonymous));
}

std::string complete_status(const StudyShard& shard) {
  return shard.whole() ? std::string("complete") : fmt::format("complete shard {}/{}", shard.index, shard.count);
}

void run_locally(StudyRunContext& context, const PendingRuns& pending, int threads, const RecordSink& finished,
                 const StopQuery& stop) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::info::default_concurrency());
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pending.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i) {
                          if (stop()) return;
                          finished(context.run(pending[i]));
                        }
                      },
                      tbb::simple_partitioner());
  });
}

StudyRunSummary run_study(const StudySpec& study, const std::string& output_path, const StudyRunOptions& options) {
  StudyRunContext context(study);
  return run_study(study, output_path, options,
                   [&](const PendingRuns& pending, const RecordSink& finished, const StopQuery& stop) {
                     run_locally(context, pending, options.threads, finished, stop);
                   });
}

StudyRunSummary run_study(const StudySpec& study, const std::string& output_path, const StudyRunOptions& options,
                          const RunExecutor& executor) {
  const auto start = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  const StudyPlan plan(study);
  const StudyShard& shard = options.shard;
  std::size_t in_scope = 0;
  for (std::size_t id = 0; id < plan.size(); ++id) in_scope += shard.contains(static_cast<std::int64_t>(id));
  StudyRunSummary summary;
  summary.runs_total = in_scope;
  const std::string journal_path = output_path + ".journal";
  std::error_code ec;
  if (options.fresh) std::filesystem::remove(journal_path, ec);
  if (!options.fresh && !std::filesystem::exists(journal_path, ec) && output_is_complete(output_path, study, shard)) {
    summary.already_complete = true;
    summary.runs_done = in_scope;
    return summary;
  }

  // A shard's journal is its own: continuing it as another shard (or as the whole study) is refused.
  const std::uint64_t identity = study_hash(study);
  const std::uint64_t journal_identity =
      shard.whole() ? identity : fnv1a64(fmt::format("{:016x} shard {}/{}", identity, shard.index, shard.count));
  Journal journal(journal_path, journal_identity, plan.size());
  summary.runs_resumed = journal.size();
  summary.torn_records = static_cast<std::size_t>(journal.dropped_torn_records());
  if (summary.runs_resumed > 0) {
    spdlog::info("continuing {}: {} of {} runs already done{}", journal_path, summary.runs_resumed, in_scope,
                 summary.torn_records ? " (a torn last record was dropped)" : "");
  }
  PendingRuns pending{plan, {}};
  for (std::int64_t id = 0; id < static_cast<std::int64_t>(plan.size()); ++id)
    if (shard.contains(id) && !journal.has(id)) pending.ids.push_back(id);

  StudyOutputInfo info{.status = "", .build_info = options.build_info, .git_commit = options.git_commit,
                       .cpu = cpu_model(), .started_utc = utc_now(), .finished_utc = "",
                       .study_hash = identity,
                       .shard = shard.whole() ? std::string() : fmt::format("{}/{}", shard.index, shard.count),
                       .ranks = options.ranks};
  const std::string scope = shard.whole() ? std::string() : fmt::format(" of shard {}/{}", shard.index, shard.count);
  auto partial_status = [&](std::size_t done, const char* why) {
    return fmt::format("partial: {} of {} runs{} ({})", done, in_scope, scope, why);
  };
  // A readable file from the start, whatever happens next. A study that continues already has
  // one (its last snapshot), and rewriting it from a long journal would hold back the first new
  // run for seconds: the reporter writes it at once, beside the workers.
  info.status = partial_status(journal.size(), "running");
  const bool first_write_now = summary.runs_resumed == 0;
  if (first_write_now) write_study_output(output_path, study, plan, journal, info);

  std::atomic<std::size_t> finished{0}, failed{0};

  // Progress, journal syncs and snapshots, on their own thread.
  std::mutex wake_mutex;
  std::condition_variable wake;
  bool workers_done = false;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::thread reporter([&] {
    double last_line = 0.0, last_sync = 0.0;
    double last_snapshot = first_write_now ? 0.0 : -std::numeric_limits<double>::infinity();
    // A snapshot rewrites the whole file; for a big study that takes long, so snapshots keep to
    // at most a tenth of the time (the journal keeps every run between them).
    double snapshot_interval_s = options.snapshot_interval_s;
    std::unique_lock lock(wake_mutex);
    while (!workers_done) {
      wake.wait_for(lock, std::chrono::milliseconds(tty ? 250 : 1000));
      const double t = elapsed();
      const std::size_t now = finished.load();
      if (t - last_sync >= options.sync_interval_s) {
        journal.sync();
        last_sync = t;
      }
      if (t - last_snapshot >= snapshot_interval_s && !workers_done) {
        try {
          info.status = partial_status(journal.size(), "running");
          write_study_output(output_path, study, plan, journal, info);
        } catch (const std::exception& e) {
          spdlog::warn("snapshot of {} failed (the journal keeps every run): {}", output_path, e.what());
        }
        last_snapshot = elapsed();
        snapshot_interval_s = std::max(options.snapshot_interval_s, 10.0 * (last_snapshot - t));
      }
      if (options.quiet || (!tty && t - last_line < 10.0)) continue;
      last_line = t;
      const double rate = t > 0.0 ? static_cast<double>(now) / t : 0.0;
      const std::size_t done = summary.runs_resumed + now;
      const std::string line =
          fmt::format("runs {}/{}{} ({:.1f} %), {:.2f} runs/s, ETA {}, failed {}", done, in_scope, scope,
                      100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::size_t>(in_scope, 1)),
                      rate, rate > 0.0 ? duration_text(static_cast<double>(pending.size() - now) / rate) : "?",
                      failed.load());
      if (tty) fmt::print(stderr, "\r{:<78}", line);
      else fmt::print(stderr, "{}\n", line);
      std::fflush(stderr);
    }
    if (tty && !options.quiet) fmt::print(stderr, "\n");
  });

  // The runs: a record is counted once the journal holds it. After a journal error no record is
  // counted; the executor is told to stop through the same flag a signal sets.
  std::exception_ptr journal_error;
  std::mutex journal_error_mutex;
  std::atomic<bool> journal_failed{false};
  const RecordSink record = [&](const RunRecord& r) {
    if (journal_failed.load()) return;
    try {
      journal.append(r);
    } catch (...) {
      const std::lock_guard lock(journal_error_mutex);
      if (!journal_error) journal_error = std::current_exception();
      journal_failed.store(true);
      return;
    }
    if (r.status == InsertionStatus::failed) ++failed;
    ++finished;
  };
  std::exception_ptr executor_error;
  try {
    executor(pending, record,
             [&] { return journal_failed.load() || (options.stop != nullptr && options.stop->load()); });
  } catch (...) {
    executor_error = std::current_exception();
  }
  {
    const std::lock_guard lock(wake_mutex);
    workers_done = true;
  }
  wake.notify_all();
  reporter.join();
  std::vector<std::int64_t>().swap(pending.ids);  // 8 bytes a run that the last write does without
  if (journal_error) std::rethrow_exception(journal_error);
  if (executor_error) std::rethrow_exception(executor_error);

  journal.sync();
  summary.runs_done = journal.size();
  summary.interrupted = summary.runs_done < in_scope;
  info.finished_utc = utc_now();
  info.status = summary.interrupted ? partial_status(summary.runs_done, "stopped; run the same command to continue")
                                    : complete_status(shard);
  summary.outcomes = write_study_output(output_path, study, plan, journal, info);
  if (!summary.interrupted) std::filesystem::remove(journal_path, ec);
  summary.wall_time_s = elapsed();
  return summary;
}

}  // namespace cisim
