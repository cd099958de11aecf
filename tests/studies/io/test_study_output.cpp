/// @file test_study_output.cpp
/// @brief The study file written from a journal (studies/io/study_output.hpp): in one pass, a
/// block of rows at a time, with each cell's statistics those of its runs, whether the cell's
/// runs were held or read back from the journal (a cell of many repetitions).

#include "studies/io/study_output.hpp"

#include "studies/design/design.hpp"
#include "studies/design/study.hpp"
#include "studies/io/h5_file.hpp"
#include "studies/stats/statistics.hpp"
#include "tests/support/cli_runner.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

using namespace cisim;

namespace {

/// A run's record with a summary that varies from run to run, and a failure now and then; runs
/// of odd ids have one increment.
RunRecord synthetic_record(std::int64_t id) {
  RunRecord r;
  r.run_id = id;
  r.seed = stream_seed(0, static_cast<std::uint64_t>(id));
  r.status = id % 7 == 3 ? InsertionStatus::failed : id % 3 == 0 ? InsertionStatus::complete : InsertionStatus::blocked;
  r.reason = "run " + std::to_string(id);
  for (int f = 0; f < kSummaryFields; ++f) r.summary[f] = std::sin(0.001 * static_cast<double>(id) * (f + 1)) * (f + 1);
  if (id % 11 == 0) r.summary[summary_peak_wall_force_mN] = std::nan("");
  if (id % 2 == 1) {
    for (auto& v : r.trace.values) v.push_back(static_cast<double>(id));
    r.trace.contacts.push_back(1);
    r.trace.newton_iterations.push_back(2);
    r.trace.tip_position_mm.insert(r.trace.tip_position_mm.end(), {0.0, 0.0, static_cast<double>(id)});
  }
  return r;
}

/// The bits of a double, so that NaN equals NaN.
std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

}  // namespace

TEST_CASE("A cell's statistics are its runs', held or read back from the journal", "[studies][study_output]") {
  // Two cells of 70,000 repetitions, more than the writer holds (65,536): both are read back.
  // Cell 1 has every other run only, as a study stopped part-way leaves it; a third cell of the
  // same study (none here) would be all NaN.
  const StudySpec study = parse_study_text(R"(
[repetitions]
count = 70000
[[parameter]]
path = "contact.friction"
values = [0.1, 0.3]
)", "cells.toml");
  const StudyPlan plan(study);
  REQUIRE(plan.size() == 140000u);
  test::TempDir dir;
  std::vector<RunRecord> kept;
  {
    Journal journal(dir.file("out.h5.journal"), 1, plan.size());
    for (std::int64_t id = 0; id < static_cast<std::int64_t>(plan.size()); ++id) {
      if (id >= 70000 && id % 2 == 1) continue;
      journal.append(synthetic_record(id));
    }
    StudyOutputInfo info;
    info.status = "partial";
    const OutcomeCounts counts = write_study_output(dir.file("out.h5"), study, plan, journal, info);
    CHECK(counts[static_cast<int>(InsertionStatus::failed)] > 10000u);
  }
  const h5::Reader r(dir.file("out.h5"));
  const auto runs = r.read_int64("/aggregate/runs");
  REQUIRE(runs == std::vector<std::int64_t>{70000, 35000});
  CHECK(r.read("/aggregate/cell/contact.friction") == std::vector<double>{0.1, 0.3});
  const auto run_id = r.read_int64("/runs/summary/run_id");
  REQUIRE(run_id.size() == 105000u);
  CHECK(r.read_strings("/runs/summary/reason")[104999] == "run " + std::to_string(run_id[104999]));
  const auto offsets = r.read_int64("/runs/traces/offsets");
  REQUIRE(offsets.size() == 105001u);
  CHECK(offsets.back() == static_cast<std::int64_t>(r.read("/runs/traces/insertion_force_mN").size()));

  for (const char* field : {"peak_wall_force_mN", "depth_mm"}) {
    INFO(field);
    const auto values = r.read(std::string("/runs/summary/") + field);
    const auto status = r.read_int("/runs/summary/status");
    const auto cell = r.read_int64("/runs/summary/cell");
    for (std::int64_t c = 0; c < 2; ++c) {
      std::vector<double> sample;
      for (std::size_t i = 0; i < values.size(); ++i)
        if (cell[i] == c && status[i] != static_cast<int>(InsertionStatus::failed)) sample.push_back(values[i]);
      const SampleStatistics d = describe(sample);
      const std::string group = std::string("/aggregate/") + field;
      CHECK(r.read_int64(group + "/count")[c] == d.count);
      CHECK(bits(r.read(group + "/mean")[c]) == bits(d.mean));
      CHECK(bits(r.read(group + "/std")[c]) == bits(d.std));
      CHECK(bits(r.read(group + "/p05")[c]) == bits(d.p05));
      CHECK(bits(r.read(group + "/p95")[c]) == bits(d.p95));
    }
  }
  const auto failed_rate = r.read("/aggregate/outcome_rate/failed");
  CHECK(failed_rate[0] == Approx(1.0 / 7.0).epsilon(1e-3));
}
