/// @file test_journal.cpp
/// @brief The study journal: records round-trip, a torn last record is dropped, another
/// study's journal is refused.

#include "studies/runner/journal.hpp"
#include "tests/support/cli_runner.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace cisim;

namespace {

/// A record with `n` increments whose values encode the run id.
RunRecord sample_record(std::int64_t id, std::size_t n) {
  RunRecord r;
  r.run_id = id;
  r.seed = 1000 + static_cast<std::uint64_t>(id);
  r.status = id % 2 ? InsertionStatus::blocked : InsertionStatus::complete;
  r.failure_kind = id % 2 ? SolveFailureKind::no_dynamic_step : SolveFailureKind::none;
  r.reason = "reason of run " + std::to_string(id);
  for (int f = 0; f < kSummaryFields; ++f) r.summary[f] = static_cast<double>(id) + 0.125 * f;
  r.summary[summary_peak_membrane_force_mN] = std::nan("");
  for (std::size_t i = 0; i < n; ++i) {
    for (auto& v : r.trace.values) v.push_back(static_cast<double>(id * 100 + static_cast<std::int64_t>(i)));
    r.trace.contacts.push_back(static_cast<int>(i));
    r.trace.newton_iterations.push_back(2);
    r.trace.tip_position_mm.insert(r.trace.tip_position_mm.end(), {1.0, 2.0, static_cast<double>(i)});
  }
  return r;
}

}  // namespace

TEST_CASE("journal records round-trip, and survive a reopen", "[studies][journal]") {
  test::TempDir dir;
  const std::string path = dir.file("s.h5.journal");
  {
    Journal j(path, 42, 10);
    j.append(sample_record(3, 5));
    j.append(sample_record(1, 0));
    j.append(sample_record(3, 5));  // a second record of a run is ignored
    CHECK(j.size() == 2u);
  }
  Journal j(path, 42, 10);
  REQUIRE(j.size() == 2u);
  CHECK(j.dropped_torn_records() == 0);
  const std::vector<JournalEntry> entries = j.entries();  // in run id order, whatever the order written
  REQUIRE(entries.size() == 2u);
  CHECK(entries[0].run_id == 1);
  REQUIRE(entries[1].run_id == 3);
  CHECK(j.has(3));
  CHECK_FALSE(j.has(2));
  CHECK_FALSE(j.has(10));  // beyond the study
  CHECK_FALSE(j.has(-1));
  const RunRecord r = j.read(entries[1]);
  CHECK(r.seed == 1003u);
  CHECK(r.status == InsertionStatus::blocked);
  CHECK(r.failure_kind == SolveFailureKind::no_dynamic_step);
  CHECK(r.reason == "reason of run 3");
  CHECK(std::isnan(r.summary[summary_peak_membrane_force_mN]));
  CHECK(r.summary[summary_wall_time_s] == 3.0 + 0.125 * static_cast<int>(summary_wall_time_s));
  REQUIRE(r.trace.size() == 5u);
  CHECK(r.trace.values[trace_insertion_force_mN][4] == 304.0);
  CHECK(r.trace.tip_position_mm[14] == 4.0);
  CHECK(entries[1].increments == 5u);
}

TEST_CASE("a torn last record is cut off, the records before it stay", "[studies][journal]") {
  test::TempDir dir;
  const std::string path = dir.file("s.h5.journal");
  {
    Journal j(path, 7, 4);
    j.append(sample_record(0, 3));
    j.append(sample_record(1, 3));
  }
  const auto full = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, full - 11);  // a kill in the middle of writing run 1
  {
    Journal j(path, 7, 4);
    CHECK(j.size() == 1u);
    CHECK(j.dropped_torn_records() == 1);
    j.append(sample_record(1, 3));  // run again, appended after the good part
  }
  Journal j(path, 7, 4);
  CHECK(j.size() == 2u);
  CHECK(j.dropped_torn_records() == 0);
  CHECK(std::filesystem::file_size(path) == full);
}

TEST_CASE("another study's journal is refused, naming the file", "[studies][journal]") {
  test::TempDir dir;
  const std::string path = dir.file("s.h5.journal");
  { Journal j(path, 7, 4); }
  CHECK_THROWS_WITH(Journal(path, 8, 4), Catch::Contains("s.h5.journal") && Catch::Contains("another study"));
  CHECK_THROWS_WITH(Journal(path, 7, 5), Catch::Contains("another study"));
}

TEST_CASE("a run the study does not have is refused", "[studies][journal]") {
  test::TempDir dir;
  const std::string path = dir.file("s.h5.journal");
  {
    Journal j(path, 7, 4);
    CHECK_THROWS_WITH(j.append(sample_record(4, 1)), Catch::Contains("run 4 is not a run of this study (0 to 3)"));
    CHECK_THROWS_WITH(j.append(sample_record(-1, 1)), Catch::Contains("not a run of this study"));
    j.append(sample_record(2, 1));
  }
  Journal j(path, 7, 4);
  CHECK(j.size() == 1u);
  CHECK(j.has(2));
}
