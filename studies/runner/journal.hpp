#pragma once
/// @file journal.hpp
/// @brief The study's journal, `<output>.journal`: an append-only file of finished runs, each
/// record length-prefixed and checksummed, written as soon as a run ends and synced to disk in
/// batches. A study killed at any moment (even by kill -9) keeps every record written before;
/// a torn last record is detected and dropped when the journal is opened again. The HDF5 output
/// is made from the journal (studies/io/study_output.hpp).

#include "studies/runner/run_record.hpp"

#include <cstdint>
#include <vector>
#include <mutex>
#include <string>

namespace cisim {

/// Where a run's record lies in the journal.
struct JournalEntry {
  std::int64_t run_id = 0;
  std::uint64_t offset = 0;     ///< of the record's payload
  std::uint32_t size = 0;       ///< payload bytes (a record is at most 2 GiB: one MPI message)
  std::uint32_t increments = 0;
};

/// An open journal: appends from any thread, reads by run id.
class Journal {
 public:
  /// Opens `path`, creating it, or, if it exists and belongs to the same study (`study_hash`,
  /// `runs_total`), continuing it: its good records are indexed, a torn tail is cut off.
  /// Throws std::runtime_error naming the file if it belongs to another study or cannot be used.
  Journal(const std::string& path, std::uint64_t study_hash, std::uint64_t runs_total);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Appends a record and hands it to the OS at once, so that a killed process keeps it.
  /// Thread-safe. A run already recorded is ignored.
  void append(const RunRecord& record);
  /// Forces the appended records to disk (fdatasync). Thread-safe.
  void sync();
  /// The records so far, in run id order (a copy: safe to use while others append).
  std::vector<JournalEntry> entries() const;
  /// Whether run `run_id` is recorded.
  bool has(std::int64_t run_id) const;
  /// Runs recorded so far.
  std::size_t size() const;
  /// Reads one record back. Thread-safe.
  RunRecord read(const JournalEntry& entry) const;
  /// The journal's path.
  const std::string& path() const { return path_; }
  /// Records the open dropped because they were torn (a kill during a write).
  int dropped_torn_records() const { return dropped_; }

 private:
  std::string path_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::vector<JournalEntry> entries_;  // in the journal's order: 24 bytes a run
  std::vector<bool> recorded_;         // by run id: a bit a run of the study
  std::uint64_t end_ = 0;
  int dropped_ = 0;
};

/// FNV-1a 64-bit hash of bytes (the journal's checksum and the study's identity).
std::uint64_t fnv1a64(std::string_view bytes);

}  // namespace cisim
