#pragma once
/// @file study_output.hpp
/// @brief The study's HDF5 file, made from its journal: root attributes, /runs/params,
/// /runs/summary, /runs/traces (packed, with offsets) and /aggregate (per design cell). The
/// layout is documented in the README ("Study output"). Runs appear in run_id order, whatever
/// order they finished in, so the data are the same for any number of threads. Written
/// atomically (a temporary file renamed over the old one): a reader never sees half a file.

#include "studies/design/design.hpp"
#include "studies/runner/journal.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cisim {

/// What the root attributes say besides the study itself.
struct StudyOutputInfo {
  std::string status;        ///< "complete", or "partial: N of M runs (...)"
  std::string build_info;    ///< version, compiler, flags, SIMD width
  std::string git_commit;    ///< of the build, or "unknown"
  std::string cpu;           ///< the CPU model
  std::string started_utc, finished_utc;  ///< ISO 8601 (finished: empty while running)
  std::uint64_t study_hash = 0;  ///< the study's identity, stored as `study_hash`
  std::string shard;   ///< "i/n" for a shard's file (stored as `shard`), empty for the whole study
  int ranks = 1;       ///< MPI ranks of the sitting that wrote it (stored as `ranks`)
};

/// Finished runs per InsertionStatus, as the file written holds them.
using OutcomeCounts = std::array<std::size_t, 6>;

/// The schema version stored in the root attribute `schema`.
inline constexpr const char* kStudySchema = "cisim-study/1";

/// Writes `path` from every run `journal` holds; returns the outcome counts of those runs.
/// Its memory stays bounded by a block of rows and one cell's runs, whatever the study's size.
OutcomeCounts write_study_output(const std::string& path, const StudySpec& study, const StudyPlan& plan,
                                 const Journal& journal, const StudyOutputInfo& info);

}  // namespace cisim
