/// @file study_merge.cpp
/// @brief Reads every input's runs, checks that they belong to the study and agree, and writes
/// the output from a temporary journal as a sweep writes it.

#include "studies/runner/study_merge.hpp"

#include "studies/io/h5_file.hpp"
#include "studies/io/study_input.hpp"
#include "studies/runner/journal.hpp"
#include "studies/runner/study_runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <stdexcept>

namespace cisim {
namespace {

/// A record's bytes without its wall time, the one value that differs between reruns.
std::string comparable_bytes(RunRecord record) {
  record.summary[summary_wall_time_s] = 0.0;
  return serialise(record);
}

/// Removes the file when it goes out of scope (the merge's temporary journal).
struct RemoveOnExit {
  std::string path;
  ~RemoveOnExit() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

}  // namespace

StudyMergeSummary merge_study_files(const StudySpec& study, const std::vector<std::string>& inputs,
                                    const std::string& output, StudyOutputInfo info) {
  if (inputs.empty()) throw std::runtime_error("nothing to merge: name the shards' study files");
  const StudyPlan plan(study);
  const std::string identity = fmt::format("{:016x}", study_hash(study));
  std::map<std::int64_t, std::pair<RunRecord, std::string>> runs;  // run_id -> record, the file it came from
  StudyMergeSummary summary;
  summary.runs_total = plan.size();
  std::string started, finished;
  int ranks = 1;
  for (const std::string& path : inputs) {
    std::error_code same_ec;
    if (std::filesystem::equivalent(path, output, same_ec))
      throw std::runtime_error(fmt::format("{}: the output cannot also be an input", path));
    StudyFileInfo file;
    std::vector<RunRecord> records;
    try {
      file = read_study_info(path);
      if (file.schema != kStudySchema) {
        throw std::runtime_error(fmt::format("{}: not a cisim study file (schema '{}', expected '{}')", path,
                                             file.schema, kStudySchema));
      }
      if (file.study_hash != identity) {
        throw std::runtime_error(fmt::format("{}: holds another study (study_hash {}; this study's is {}): merge "
                                             "only the files of one study, run from the same study file",
                                             path, file.study_hash, identity));
      }
      records = read_study_runs(path);
    } catch (const h5::Error& e) {
      throw std::runtime_error(fmt::format("cannot read {}: {}", path, e.what()));
    }
    if (file.git_commit != info.git_commit)
      spdlog::warn("{} was written by commit {}, this merge is {}: their runs may differ in the last bits", path,
                   file.git_commit, info.git_commit);
    if (started.empty() || (!file.started_utc.empty() && file.started_utc < started)) started = file.started_utc;
    finished = std::max(finished, file.finished_utc);
    ranks = std::max(ranks, static_cast<int>(file.ranks));
    for (RunRecord& r : records) {
      if (r.run_id < 0 || static_cast<std::size_t>(r.run_id) >= plan.size())
        throw std::runtime_error(fmt::format("{}: run {} is not in the study's plan of {} runs", path, r.run_id,
                                             plan.size()));
      auto [it, inserted] = runs.try_emplace(r.run_id, r, path);
      if (inserted) continue;
      ++summary.duplicates;
      if (comparable_bytes(it->second.first) != comparable_bytes(r)) {
        throw std::runtime_error(fmt::format("run {} differs between {} and {}: they were not made by the same "
                                             "build of the same study, so they cannot be merged",
                                             r.run_id, it->second.second, path));
      }
    }
  }
  summary.runs_merged = runs.size();

  // The output is written from a journal, exactly as a sweep writes it.
  const std::string journal_path = output + ".merge-journal";
  std::error_code ec;
  std::filesystem::remove(journal_path, ec);
  const RemoveOnExit cleanup{journal_path};
  {
    Journal journal(journal_path, study_hash(study), plan.size());
    for (const auto& [id, entry] : runs) journal.append(entry.first);
    info.study_hash = study_hash(study);
    info.shard.clear();
    info.ranks = ranks;
    info.started_utc = started;
    info.finished_utc = finished;
    info.status = summary.complete()
                      ? complete_status(StudyShard{})
                      : fmt::format("partial: {} of {} runs (merged from {} files; merge the missing shards too)",
                                    summary.runs_merged, summary.runs_total, inputs.size());
    summary.outcomes = write_study_output(output, study, plan, journal, info);
  }
  return summary;
}

}  // namespace cisim
