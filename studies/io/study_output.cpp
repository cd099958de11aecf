/// @file study_output.cpp
/// @brief Writes the study's HDF5 file from its journal in one pass, a block of rows at a time.

#include "studies/io/study_output.hpp"

#include "studies/io/h5_file.hpp"
#include "studies/stats/statistics.hpp"

#include <H5version.h>
#include <fmt/format.h>
#include <tbb/version.h>

#include <limits>

namespace cisim {
namespace {

constexpr int kStatuses = static_cast<int>(InsertionStatus::failed) + 1;

/// "complete,blocked,...": the names of the status codes, in code order.
std::string status_names() {
  std::string out;
  for (int s = 0; s < kStatuses; ++s) {
    if (s > 0) out += ',';
    out += status_name(static_cast<InsertionStatus>(s));
  }
  return out;
}

/// "none,newton_failed,...": the names of the failure kinds, in code order.
std::string failure_kind_names() {
  std::string out;
  for (int k = 0; k <= static_cast<int>(kLastSolveFailureKind); ++k) {
    if (k > 0) out += ",";
    out += failure_kind_name(static_cast<SolveFailureKind>(k));
  }
  return out;
}

/// Sets the description attribute.
void describe_as(h5::Writer& out, const std::string& path, const std::string& description) {
  out.write_attribute(path, "description", description);
}

/// Rows written a block at a time: a write of a few rows into a compressed chunk inflates and
/// deflates the whole chunk (about 3 ms a run for the 16 traces, which made the file of a million
/// runs take hours to write), and a block bounds the memory (issue 17: a million runs in 200 MB).
constexpr std::size_t kTraceBlockRows = 65536;  // 8 chunks of the traces (8192 rows each)
constexpr std::size_t kSummaryBlockRows = 16384;
constexpr std::size_t kCellBlockRows = 8192;

/// The per-run columns of /runs/summary and /runs/params, a block of runs at a time.
struct SummaryBlock {
  std::vector<std::int64_t> run_id, cell;
  std::vector<int> repetition, status, failure_kind, increments;
  std::vector<std::uint64_t> seed;
  std::vector<std::string> reason;
  std::array<std::vector<double>, kSummaryFields> scalar;
  std::vector<std::vector<double>> params;
};

/// The per-cell columns of /aggregate, a block of cells at a time (in the order of the names in
/// the file: runs, then the outcome rates, then each result field's count and statistics).
struct CellBlock {
  std::vector<std::int64_t> runs;
  std::array<std::vector<double>, kStatuses> rate;
  std::array<std::vector<std::int64_t>, kSummaryFields> count;
  std::array<std::array<std::vector<double>, 7>, kSummaryFields> stat;
  std::vector<std::vector<double>> values;  // each parameter's value in the cell
};

constexpr const char* kStatNames[7] = {"mean", "std", "min", "max", "p05", "p50", "p95"};

/// Whether an /aggregate statistic is made of a summary field (the tool's pose is an input).
bool aggregated(int f) { return f != summary_tool_angle_deg && f != summary_tool_azimuth_deg; }

/// Creates /runs/summary, /runs/params and /runs/traces for `runs` runs of `rows` increments.
void create_run_datasets(h5::Writer& out, const StudySpec& study, std::size_t runs, std::size_t rows) {
  using h5::Element;
  for (const FieldInfo& f : trace_fields()) {
    const std::string path = fmt::format("/runs/traces/{}", f.name);
    out.create_rows(path, rows, 0, std::string(f.units));
    describe_as(out, path, std::string(f.description) + ", per increment");
  }
  out.create_rows("/runs/traces/contacts", rows, 0, "1", Element::i32);
  describe_as(out, "/runs/traces/contacts", "active wall contacts, per increment");
  out.create_rows("/runs/traces/newton_iterations", rows, 0, "1", Element::i32);
  describe_as(out, "/runs/traces/newton_iterations", "Newton iterations of the increment");
  out.create_rows("/runs/traces/tip_position_mm", rows, 3, "mm");
  describe_as(out, "/runs/traces/tip_position_mm", "tip position x y z, per increment");
  out.create_rows("/runs/traces/offsets", runs + 1, 0, "1", Element::i64);
  describe_as(out, "/runs/traces/offsets", "run i's increments are rows offsets[i] to offsets[i+1] - 1 of every trace");

  auto column = [&](const char* name, Element e, const char* description) {
    const std::string path = fmt::format("/runs/summary/{}", name);
    out.create_rows(path, runs, 0, "1", e);
    describe_as(out, path, description);
  };
  column("run_id", Element::i64, "the run's index in the study's plan (cell * repetitions + repetition)");
  column("cell", Element::i64, "the run's design point: its row in /aggregate");
  column("repetition", Element::i32, "the run's repetition within its cell");
  column("seed", Element::u64, "the run's random stream, from the study seed and run_id");
  column("status", Element::i32, "outcome code; attribute 'names' maps code to name");
  out.write_attribute("/runs/summary/status", "names", status_names());
  column("failure_kind", Element::i32, "how the run's solve failed, whatever its outcome (0: it did not); "
                                       "attribute 'names' maps code to name");
  out.write_attribute("/runs/summary/failure_kind", "names", failure_kind_names());
  column("reason", Element::text, "why the run ended, in words with numbers and units");
  column("increments", Element::i32, "accepted push increments of the run");
  for (const FieldInfo& info : summary_fields()) {
    const std::string path = fmt::format("/runs/summary/{}", info.name);
    out.create_rows(path, runs, 0, std::string(info.units));
    describe_as(out, path, std::string(info.description));
  }
  for (const ParameterSpec& p : study.parameters) {
    const std::string path = fmt::format("/runs/params/{}", p.path);
    out.create_rows(path, runs, 0, units_of_key(p.path));
    describe_as(out, path, "the design value of the scene key " + p.path);
  }
}

/// Creates /aggregate for the study's cells.
void create_cell_datasets(h5::Writer& out, const StudySpec& study, std::size_t cells) {
  for (const ParameterSpec& p : study.parameters) {
    const std::string path = fmt::format("/aggregate/cell/{}", p.path);
    out.create_rows(path, cells, 0, units_of_key(p.path));
    describe_as(out, path, "the cell's value of the scene key " + p.path);
  }
  out.create_rows("/aggregate/runs", cells, 0, "1", h5::Element::i64);
  describe_as(out, "/aggregate/runs", "finished runs in the cell");
  for (int st = 0; st < kStatuses; ++st) {
    const std::string path = fmt::format("/aggregate/outcome_rate/{}", status_name(static_cast<InsertionStatus>(st)));
    out.create_rows(path, cells, 0, "1");
    describe_as(out, path, "fraction of the cell's finished runs with this outcome (NaN: none finished)");
  }
  for (int f = 0; f < kSummaryFields; ++f) {
    if (!aggregated(f)) continue;
    const FieldInfo& info = summary_fields()[f];
    const std::string group = fmt::format("/aggregate/{}", info.name);
    out.create_rows(group + "/count", cells, 0, "1", h5::Element::i64);
    describe_as(out, group + "/count", "finite values in the cell's runs that did not fail");
    for (int k = 0; k < 7; ++k) {
      out.create_rows(group + "/" + kStatNames[k], cells, 0, std::string(info.units));
      describe_as(out, group + "/" + kStatNames[k],
                  fmt::format("{} of {} over the cell's runs that did not fail{}", kStatNames[k], info.description,
                              k == 1 ? " (sample standard deviation, n - 1)" : k >= 4 ? " (linear between order statistics)" : ""));
    }
  }
}

/// Writes the rows a block holds at `first`, and empties it.
void flush_summary(h5::Writer& out, const StudySpec& study, SummaryBlock& b, std::size_t& first) {
  const std::size_t n = b.run_id.size();
  if (n == 0) return;
  out.write_rows("/runs/summary/run_id", first, n, b.run_id.data());
  out.write_rows("/runs/summary/cell", first, n, b.cell.data());
  out.write_rows("/runs/summary/repetition", first, n, b.repetition.data());
  out.write_rows("/runs/summary/seed", first, n, b.seed.data());
  out.write_rows("/runs/summary/status", first, n, b.status.data());
  out.write_rows("/runs/summary/failure_kind", first, n, b.failure_kind.data());
  out.write_rows("/runs/summary/reason", first, n, b.reason.data());
  out.write_rows("/runs/summary/increments", first, n, b.increments.data());
  for (int f = 0; f < kSummaryFields; ++f)
    out.write_rows(fmt::format("/runs/summary/{}", summary_fields()[f].name), first, n, b.scalar[f].data());
  for (std::size_t j = 0; j < study.parameters.size(); ++j)
    out.write_rows(fmt::format("/runs/params/{}", study.parameters[j].path), first, n, b.params[j].data());
  const std::size_t params = b.params.size();
  b = SummaryBlock{};
  b.params.resize(params);
  first += n;
}

/// Writes the cells a block holds at `first`, and empties it.
void flush_cells(h5::Writer& out, const StudySpec& study, CellBlock& b, std::size_t& first) {
  const std::size_t n = b.runs.size();
  if (n == 0) return;
  for (std::size_t j = 0; j < study.parameters.size(); ++j)
    out.write_rows(fmt::format("/aggregate/cell/{}", study.parameters[j].path), first, n, b.values[j].data());
  out.write_rows("/aggregate/runs", first, n, b.runs.data());
  for (int st = 0; st < kStatuses; ++st)
    out.write_rows(fmt::format("/aggregate/outcome_rate/{}", status_name(static_cast<InsertionStatus>(st))), first, n,
                   b.rate[st].data());
  for (int f = 0; f < kSummaryFields; ++f) {
    if (!aggregated(f)) continue;
    const std::string group = fmt::format("/aggregate/{}", summary_fields()[f].name);
    out.write_rows(group + "/count", first, n, b.count[f].data());
    for (int k = 0; k < 7; ++k) out.write_rows(group + "/" + kStatNames[k], first, n, b.stat[f][k].data());
  }
  const std::size_t params = b.values.size();
  b = CellBlock{};
  b.values.resize(params);
  first += n;
}

/// The runs of a cell held for its statistics: their outcomes, and their summaries up to
/// kHeldCellRuns runs (160 bytes a run). A bigger cell (a study of many repetitions) is read back
/// from the journal once per field instead, so that a million repetitions of one cell stay within
/// the memory a million cells take.
constexpr std::size_t kHeldCellRuns = 65536;

struct CellRuns {
  std::vector<int> status;
  std::vector<std::array<double, kSummaryFields>> summary;  // empty once the cell outgrew it
  std::size_t first_entry = 0;                              // of the cell's runs in the entries
  bool read_back = false;

  void clear(std::size_t next_entry) {
    status.clear();
    summary.clear();
    first_entry = next_entry;
    read_back = false;
  }
  void add(const RunRecord& r) {
    status.push_back(static_cast<int>(r.status));
    if (read_back) return;
    if (summary.size() < kHeldCellRuns) {
      summary.push_back(r.summary);
    } else {
      read_back = true;
      decltype(summary)().swap(summary);
    }
  }
};

/// One cell's statistics from its finished runs, into the block.
void add_cell(CellBlock& b, const StudyPlan& plan, std::int64_t cell, const CellRuns& runs,
              const std::vector<JournalEntry>& entries, const Journal& journal) {
  for (std::size_t j = 0; j < b.values.size(); ++j) b.values[j].push_back(plan.value(cell, j));
  const auto count = static_cast<std::int64_t>(runs.status.size());
  b.runs.push_back(count);
  for (int st = 0; st < kStatuses; ++st) {
    std::int64_t hits = 0;
    for (const int s : runs.status) hits += s == st;
    b.rate[st].push_back(count == 0 ? std::numeric_limits<double>::quiet_NaN()
                                    : static_cast<double>(hits) / static_cast<double>(count));
  }
  const int failed = static_cast<int>(InsertionStatus::failed);
  std::vector<double> sample;
  for (int f = 0; f < kSummaryFields; ++f) {
    if (!aggregated(f)) continue;
    sample.clear();
    for (std::size_t i = 0; i < runs.status.size(); ++i) {
      if (runs.status[i] == failed) continue;
      sample.push_back(runs.read_back ? journal.read(entries[runs.first_entry + i]).summary[f] : runs.summary[i][f]);
    }
    const SampleStatistics d = describe(sample);
    b.count[f].push_back(d.count);
    const double values[7] = {d.mean, d.std, d.min, d.max, d.p05, d.p50, d.p95};
    for (int k = 0; k < 7; ++k) b.stat[f][k].push_back(values[k]);
  }
}

/// /runs and /aggregate in one pass over the journal in run_id order: runs of a cell are
/// neighbours (run_id = cell * repetitions + repetition), so a cell's statistics are made when
/// its last run has passed, and only one cell's runs are held at a time (CellRuns).
OutcomeCounts write_runs_and_cells(h5::Writer& out, const StudySpec& study, const StudyPlan& plan,
                                   const std::vector<JournalEntry>& entries, const Journal& journal) {
  std::size_t rows = 0;
  for (const JournalEntry& e : entries) rows += e.increments;
  create_run_datasets(out, study, entries.size(), rows);
  create_cell_datasets(out, study, static_cast<std::size_t>(plan.cells()));

  std::array<std::vector<double>, kTraceFields> values;
  std::vector<int> contacts, newton;
  std::vector<double> tip;
  std::vector<std::int64_t> offsets{0};
  std::size_t trace_row = 0, offset_row = 0, summary_row = 0, cell_row = 0;
  auto flush_traces = [&] {
    const std::size_t n = contacts.size();
    for (int f = 0; f < kTraceFields; ++f) {
      out.write_rows(fmt::format("/runs/traces/{}", trace_fields()[f].name), trace_row, n, values[f].data());
      values[f].clear();
    }
    out.write_rows("/runs/traces/contacts", trace_row, n, contacts.data());
    out.write_rows("/runs/traces/newton_iterations", trace_row, n, newton.data());
    out.write_rows("/runs/traces/tip_position_mm", trace_row, n, tip.data());
    contacts.clear();
    newton.clear();
    tip.clear();
    trace_row += n;
    out.write_rows("/runs/traces/offsets", offset_row, offsets.size(), offsets.data());
    offset_row += offsets.size();
    offsets.clear();
  };

  SummaryBlock runs;
  runs.params.resize(study.parameters.size());
  CellBlock cells;
  cells.values.resize(study.parameters.size());
  std::int64_t cell = 0;  // the cell whose runs are gathered
  CellRuns cell_runs;
  std::size_t entry_index = 0;
  auto close_cells_before = [&](std::int64_t next) {
    for (; cell < next; ++cell) {
      add_cell(cells, plan, cell, cell_runs, entries, journal);
      cell_runs.clear(entry_index);
      if (cells.runs.size() >= kCellBlockRows) flush_cells(out, study, cells, cell_row);
    }
  };
  OutcomeCounts counts{};
  std::int64_t offset = 0;
  for (const JournalEntry& entry : entries) {
    const RunRecord r = journal.read(entry);
    for (int f = 0; f < kTraceFields; ++f)
      values[f].insert(values[f].end(), r.trace.values[f].begin(), r.trace.values[f].end());
    contacts.insert(contacts.end(), r.trace.contacts.begin(), r.trace.contacts.end());
    newton.insert(newton.end(), r.trace.newton_iterations.begin(), r.trace.newton_iterations.end());
    tip.insert(tip.end(), r.trace.tip_position_mm.begin(), r.trace.tip_position_mm.end());
    offset += static_cast<std::int64_t>(entry.increments);
    offsets.push_back(offset);
    if (contacts.size() >= kTraceBlockRows) flush_traces();

    const RunPlan p = plan.run(r.run_id);
    runs.run_id.push_back(r.run_id);
    runs.cell.push_back(p.cell);
    runs.repetition.push_back(p.repetition);
    runs.seed.push_back(r.seed);
    runs.status.push_back(static_cast<int>(r.status));
    runs.failure_kind.push_back(static_cast<int>(r.failure_kind));
    runs.reason.push_back(r.reason);
    runs.increments.push_back(static_cast<int>(r.trace.size()));
    for (int f = 0; f < kSummaryFields; ++f) runs.scalar[f].push_back(r.summary[f]);
    for (std::size_t j = 0; j < p.values.size(); ++j) runs.params[j].push_back(p.values[j]);
    if (runs.run_id.size() >= kSummaryBlockRows) flush_summary(out, study, runs, summary_row);
    ++counts[static_cast<std::size_t>(r.status)];

    close_cells_before(p.cell);
    cell_runs.add(r);
    ++entry_index;
  }
  flush_traces();
  flush_summary(out, study, runs, summary_row);
  close_cells_before(plan.cells());
  flush_cells(out, study, cells, cell_row);
  return counts;
}

}  // namespace

OutcomeCounts write_study_output(const std::string& path, const StudySpec& study, const StudyPlan& plan,
                                 const Journal& journal, const StudyOutputInfo& info) {
  h5::Writer out = h5::Writer::create(path);
  const std::vector<JournalEntry> entries = journal.entries();
  const OutcomeCounts counts = write_runs_and_cells(out, study, plan, entries, journal);

  out.write_attribute("/", "schema", std::string(kStudySchema));
  out.write_attribute("/", "title", study.title);
  out.write_attribute("/", "status", info.status);
  out.write_attribute("/", "runs_total", static_cast<std::int64_t>(plan.size()));
  out.write_attribute("/", "runs_done", static_cast<std::int64_t>(entries.size()));
  out.write_attribute("/", "cells", static_cast<std::int64_t>(study.samples));
  out.write_attribute("/", "study_json", study_json(study));
  out.write_attribute("/", "study_hash", fmt::format("{:016x}", info.study_hash));
  if (!info.shard.empty()) out.write_attribute("/", "shard", info.shard);
  out.write_attribute("/", "ranks", static_cast<std::int64_t>(info.ranks));
  out.write_attribute("/", "cisim_build", info.build_info);
  out.write_attribute("/", "git_commit", info.git_commit);
  out.write_attribute("/", "libraries",
                      fmt::format("HDF5 {}.{}.{}, oneTBB {}.{}", H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE,
                                  TBB_VERSION_MAJOR, TBB_VERSION_MINOR));
  out.write_attribute("/", "cpu", info.cpu);
  out.write_attribute("/", "started_utc", info.started_utc);
  out.write_attribute("/", "finished_utc", info.finished_utc);
  out.commit();
  return counts;
}

}  // namespace cisim
