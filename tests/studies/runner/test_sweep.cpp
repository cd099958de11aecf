/// @file test_sweep.cpp
/// @brief `cisim sweep` the way a user runs it: the same data for 1 and 2 threads, a study killed
/// part-way (kill -9 and SIGTERM) that continues to the same data, failed runs recorded while the
/// study goes on, and bad study files refused with nothing written.

#include "studies/io/h5_file.hpp"
#include "tests/support/cli_runner.hpp"
#include "tests/support/python_modules.hpp"
#include "tests/support/sweep_checks.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>

using cisim::test::TempDir;

namespace {

using cisim::test::cisim_in;
using cisim::test::kStudy;
using cisim::test::require_same_data;
using cisim::test::wait_for_journal;

/// Starts `cisim sweep` in the background; returns its pid.
pid_t start_sweep(const TempDir& dir, const std::string& study, const std::string& out, const char* threads = "1") {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.path.c_str()) != 0) ::_exit(127);
    const std::string log = dir.file("background.log");
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    ::execl(CISIM_EXE, CISIM_EXE, "sweep", study.c_str(), "-o", out.c_str(), "-j", threads, static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

/// The comma-separated cells of one line (the plot scripts write no quoted commas; Python's csv
/// module ends its lines with \r\n).
std::vector<std::string> csv_cells(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> cells;
  for (std::size_t at = 0, next; at <= line.size(); at = next + 1) {
    next = std::min(line.find(',', at), line.size());
    cells.push_back(line.substr(at, next - at));
  }
  return cells;
}

/// A CSV file as rows of column name -> cell.
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  REQUIRE(std::getline(in, line));
  const std::vector<std::string> names = csv_cells(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = csv_cells(line);
    REQUIRE(cells.size() == names.size());
    std::map<std::string, std::string>& row = rows.emplace_back();
    for (std::size_t i = 0; i < names.size(); ++i) row[names[i]] = cells[i];
  }
  return rows;
}

/// Runs a plot script with its arguments; returns what it printed, after requiring exit 0.
std::string run_script(const TempDir& dir, const std::string& script, const std::string& arguments) {
  const std::string cmd = "cd '" + dir.path.string() + "' && /usr/bin/python3 '" CISIM_SOURCE_DIR "/studies/plots/" +
                          script + "' " + arguments + " > script.log 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(dir.file("script.log"));
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(log);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  return log;
}

}  // namespace

TEST_CASE("a study's data are the same bit for bit on 1 and 2 threads", "[studies][sweep]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  std::string log;
  REQUIRE(cisim_in(dir, "sweep study.toml -o one.h5 -j 1 -q", &log) == 0);
  REQUIRE(cisim_in(dir, "sweep study.toml -o two.h5 -j 2", &log) == 0);
  INFO(log);
  CHECK_THAT(log, Catch::Contains("12 of 12 runs done"));
  require_same_data(dir.file("one.h5"), dir.file("two.h5"));
  const cisim::h5::Reader r(dir.file("two.h5"));
  CHECK(r.read_string_attribute("/", "status") == "complete");
  CHECK(r.read_int64_attribute("/", "runs_done") == 12);
  CHECK_FALSE(std::filesystem::exists(dir.file("two.h5.journal")));  // removed once complete
  // Run again: the file already holds the complete study, nothing runs.
  REQUIRE(cisim_in(dir, "sweep study.toml -o two.h5", &log) == 0);
  CHECK_THAT(log, Catch::Contains("already holds this study, complete"));
}

TEST_CASE("a study killed part-way continues where it stopped and ends with the same data", "[studies][sweep]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  REQUIRE(cisim_in(dir, "sweep study.toml -o reference.h5 -j 1 -q") == 0);

  SECTION("kill -9") {
    const pid_t pid = start_sweep(dir, "study.toml", "killed.h5");
    REQUIRE(wait_for_journal(dir.file("killed.h5.journal")));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    // The crash leaves a readable file (the snapshot written at the start) and the journal.
    {
      const cisim::h5::Reader partial(dir.file("killed.h5"));
      CHECK_THAT(partial.read_string_attribute("/", "status"), Catch::StartsWith("partial"));
    }
    REQUIRE(std::filesystem::exists(dir.file("killed.h5.journal")));
    std::string log;
    REQUIRE(cisim_in(dir, "sweep study.toml -o killed.h5 -j 2", &log) == 0);
    INFO(log);
    CHECK_THAT(log, Catch::Contains("continuing"));
    require_same_data(dir.file("reference.h5"), dir.file("killed.h5"));
  }
  SECTION("SIGTERM: the runs under way finish, the file says partial, the exit code says why") {
    const pid_t pid = start_sweep(dir, "study.toml", "stopped.h5");
    REQUIRE(wait_for_journal(dir.file("stopped.h5.journal")));
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    REQUIRE(WIFEXITED(status));
    const int code = WEXITSTATUS(status);
    const cisim::h5::Reader partial(dir.file("stopped.h5"));
    const std::int64_t done = partial.read_int64_attribute("/", "runs_done");
    if (done < 12) {  // it may have finished before the signal arrived
      CHECK(code == 128 + SIGTERM);
      CHECK_THAT(partial.read_string_attribute("/", "status"), Catch::Contains("run the same command to continue"));
    }
    REQUIRE(cisim_in(dir, "sweep study.toml -o stopped.h5 -j 1 -q") == 0);
    require_same_data(dir.file("reference.h5"), dir.file("stopped.h5"));
  }
  // No run twice, none lost: run_id is 0..11 once each.
  const cisim::h5::Reader r(dir.file("reference.h5"));
  const auto ids = r.read_int64("/runs/summary/run_id");
  CHECK(std::set<std::int64_t>(ids.begin(), ids.end()).size() == 12u);
}

TEST_CASE("a 300-run study killed by kill -9 at 20 random moments, resumed each time, ends with one run's data",
          "[studies][sweep]") {
  // 300 short insertions (8 mm, 20 elements: about 4 s on 2 threads), so that the kills land in
  // every phase of a sitting: starting, reading the journal, running, appending, snapshotting.
  constexpr const char* kManyRuns = R"(title = "300 short runs"
seed = 5
[repetitions]
count = 150
tool_tilt_sd_deg = 0.5
[[parameter]]
path = "contact.friction"
values = [0.1, 0.3]
[[parameter]]
path = "implant.elements"
values = [20]
[[parameter]]
path = "insertion.target_depth_mm"
values = [8.0]
)";
  TempDir dir;
  std::ofstream(dir.file("many.toml")) << kManyRuns;
  REQUIRE(cisim_in(dir, "sweep many.toml -o reference.h5 -j 2 -q") == 0);
  std::mt19937 random(20261218);  // random moments, the same ones every time
  std::uniform_int_distribution<int> delay_ms(10, 400);
  // Whole records in the journal (a 32-byte header; each record a 24-byte head whose last 8 bytes
  // are the payload size, the payload, an 8-byte checksum): a torn tail is not one.
  auto journal_records = [&] {
    std::ifstream in(dir.file("killed.h5.journal"), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t at = 32, records = 0;
    while (at + 24 <= bytes.size()) {
      std::uint64_t payload = 0;
      std::memcpy(&payload, bytes.data() + at + 16, 8);
      if (at + 24 + payload + 8 > bytes.size()) break;
      at += 24 + payload + 8;
      ++records;
    }
    return records;
  };
  int interrupted = 0;  // kills that found the study unfinished
  std::size_t last_records = 0;
  for (int k = 0; k < 20; ++k) {
    const pid_t pid = start_sweep(dir, "many.toml", "killed.h5", "2");
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(random)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (std::filesystem::exists(dir.file("killed.h5.journal")) && WIFSIGNALED(status)) {
      ++interrupted;
      // A sitting never loses a whole record the ones before wrote (a torn last one is cut off).
      const std::size_t records = journal_records();
      CHECK(records >= last_records);
      last_records = records;
    }
    // Whatever the moment, a readable file is there.
    if (std::filesystem::exists(dir.file("killed.h5"))) {
      const cisim::h5::Reader r(dir.file("killed.h5"));
      CHECK(r.read_int64_attribute("/", "runs_done") <= 300);
    }
  }
  INFO("kills that found the study unfinished: " << interrupted);
  CHECK(interrupted >= 10);
  std::string log;
  REQUIRE(cisim_in(dir, "sweep many.toml -o killed.h5 -j 2", &log) == 0);
  require_same_data(dir.file("reference.h5"), dir.file("killed.h5"));
  const cisim::h5::Reader r(dir.file("killed.h5"));
  const auto ids = r.read_int64("/runs/summary/run_id");
  CHECK(ids.size() == 300u);                                                    // none lost
  CHECK(std::set<std::int64_t>(ids.begin(), ids.end()).size() == 300u);        // none twice
  for (const auto& entry : std::filesystem::directory_iterator(dir.path))
    CHECK(entry.path().string().find(".tmp-") == std::string::npos);            // no temporary left
}

TEST_CASE("a full disk stops a study with a clean error, and the same command continues to the same data",
          "[studies][sweep]") {
  // A file size limit (ulimit -f, with SIGXFSZ ignored) makes writes fail as a full disk does:
  // EFBIG for ENOSPC. At 64 KB the study file's first snapshot fails; at 768 KB the journal does,
  // part way (800 runs; at run 245 of the 400-run study). Before, HDF5's exit handler then crashed
  // closing the file whose flush had failed.
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << cisim::test::study_with_repetitions(200);
  REQUIRE(cisim_in(dir, "sweep study.toml -o reference.h5 -j 1 -q") == 0);
  for (const int limit_kb : {64, 768}) {
    const std::string out = fmt::format("full{}.h5", limit_kb);
    const std::string log = dir.file("full.log");
    const std::string cmd = fmt::format("cd '{}' && bash -c \"ulimit -f {}; trap '' XFSZ; exec '{}' sweep study.toml -o {} -j 1 -q\" > '{}' 2>&1",
                                        dir.path.string(), limit_kb, CISIM_EXE, out, log);
    const int status = std::system(cmd.c_str());
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(limit_kb << " KB: " << text);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 4);  // the output could not be written
    CHECK_THAT(text, Catch::Contains("File too large"));
    CHECK_THAT(text, Catch::Contains(out));
    for (const auto& entry : std::filesystem::directory_iterator(dir.path))
      CHECK(entry.path().string().find(".tmp-") == std::string::npos);  // no half-written file left
    REQUIRE(std::filesystem::exists(dir.file(out + ".journal")));
    std::string resumed;
    REQUIRE(cisim_in(dir, "sweep study.toml -o " + out + " -j 2", &resumed) == 0);
    // Some runs were journaled before the limit, not all (how many depends on their traces' length).
    if (limit_kb == 768) {
      const std::size_t at = resumed.find(" of 800 runs already done");
      REQUIRE(at != std::string::npos);
      const std::size_t from = resumed.find_last_not_of("0123456789", at - 1) + 1;
      const int done = std::stoi(resumed.substr(from, at - from));
      CHECK(done >= 1);
      CHECK(done < 800);
    }
    require_same_data(dir.file("reference.h5"), dir.file(out));
  }
}

TEST_CASE("a read-only output folder is a clean error before any run, naming the file, with nothing written",
          "[studies][sweep]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  namespace fs = std::filesystem;
  const fs::perms read_exec = fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                              fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec;
  fs::permissions(dir.path, read_exec | fs::perms::owner_write);
  fs::permissions(dir.file("study.toml"), fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::create_directory(dir.path / "read_only");
  fs::permissions(dir.path / "read_only", read_exec);
  // Root writes into any folder: as root (CI), the command runs as nobody, for whom it is read-only.
  const std::string as_user = ::geteuid() == 0 ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
  const std::string log = dir.file("read_only.log");
  const std::string cmd = fmt::format("cd '{}' && {}'{}' sweep study.toml -o read_only/out.h5 -j 1 -q > '{}' 2>&1",
                                      dir.path.string(), as_user, CISIM_EXE, log);
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(text);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 4);  // the output could not be written
  CHECK_THAT(text, Catch::Contains("read_only/out.h5"));
  CHECK_THAT(text, Catch::Contains("Permission denied"));
  CHECK(fs::is_empty(dir.path / "read_only"));
  fs::permissions(dir.path / "read_only", read_exec | fs::perms::owner_write);  // for the clean-up
}

TEST_CASE("failed runs are recorded with their reason and the study goes on", "[studies][sweep]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  std::string log;
  REQUIRE(cisim_in(dir, "sweep study.toml -o out.h5 -q", &log) == 0);  // exit 0: the study ran
  const cisim::h5::Reader r(dir.file("out.h5"));
  const auto status = r.read_int("/runs/summary/status");
  const auto reason = r.read_strings("/runs/summary/reason");
  const auto iterations = r.read("/runs/params/solver.max_iterations");
  const auto kind = r.read_int("/runs/summary/failure_kind");
  const std::string kind_names = r.read_string_attribute("/runs/summary/failure_kind", "names");
  CHECK(kind_names == "none,newton_failed,no_equilibrium,no_dynamic_step,dynamic_budget,creep,implausible_state,work_budget");
  REQUIRE(status.size() == 12u);
  REQUIRE(kind.size() == 12u);
  const int failed = 5;  // InsertionStatus::failed
  int failures = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    INFO(reason[i]);
    CHECK(!reason[i].empty());
    if (iterations[i] == 30.0) CHECK(status[i] != failed);
    if (status[i] == 0) CHECK(kind[i] == 0);  // a complete run's solve did not fail
    if (status[i] == failed) {
      ++failures;
      // One Newton iteration per increment: no equilibrium, a push the solver cannot follow, or
      // (creep now goes on in time) no time step short enough.
      // The work budget (code 7) counts every attempt's iterations, one each here. The dynamic
      // budget (code 4): 6000 time steps spent (since the guide tube's penalty was made
      // continuous these runs reach it before the work budget).
      CHECK_THAT(reason[i], Catch::Contains("no equilibrium") || Catch::Contains("the solver cannot follow") ||
                                Catch::Contains("no dynamic step") || Catch::Contains("time steps this small"));
      // ... and its kind says which, as the words do: no_equilibrium, no_dynamic_step,
      // dynamic_budget, creep (codes 2 to 5) or work_budget (7).
      CHECK(kind[i] >= 2);
      CHECK((kind[i] <= 5 || kind[i] == 7));
      if (kind[i] == 7) CHECK_THAT(reason[i], Catch::Contains("work budget spent"));
      if (kind[i] == 3) CHECK_THAT(reason[i], Catch::Contains("no dynamic step"));
      if (kind[i] == 4) CHECK_THAT(reason[i], Catch::Contains("time steps this small"));
      if (kind[i] == 5) CHECK_THAT(reason[i], Catch::Contains("creep at load factor"));
    }
  }
  CHECK(failures >= 3);
  // The aggregate leaves failed runs out of the force statistics, and counts them in the rates.
  const auto rate = r.read("/aggregate/outcome_rate/failed");
  const auto count = r.read_int64("/aggregate/peak_wall_force_mN/count");
  const auto runs = r.read_int64("/aggregate/runs");
  for (std::size_t c = 0; c < rate.size(); ++c) {
    CHECK(runs[c] == 3);
    CHECK(static_cast<double>(count[c]) == Approx(3.0 * (1.0 - rate[c])));
  }
}

TEST_CASE("a run whose sampled scene is refused fails alone, the others run", "[studies][sweep]") {
  TempDir dir;
  // Friction ~ N(0.02, 0.05): about a third of the draws are negative, which the scene refuses.
  std::ofstream(dir.file("study.toml")) << R"(design = "monte_carlo"
samples = 8
seed = 4
[[parameter]]
path = "contact.friction"
distribution = "normal"
mean = 0.02
sd = 0.05
[[parameter]]
path = "insertion.target_depth_mm"
distribution = "uniform"
min = 2.0
max = 3.0
)";
  std::string log;
  REQUIRE(cisim_in(dir, "sweep study.toml -q", &log) == 0);
  const cisim::h5::Reader r(dir.file("study.h5"));
  const auto friction = r.read("/runs/params/contact.friction");
  const auto status = r.read_int("/runs/summary/status");
  const auto reason = r.read_strings("/runs/summary/reason");
  int refused = 0;
  for (std::size_t i = 0; i < friction.size(); ++i) {
    INFO(reason[i]);
    if (friction[i] < 0.0) {
      ++refused;
      CHECK(status[i] == 5);
      CHECK_THAT(reason[i], Catch::Contains("contact.friction"));
    } else {
      CHECK(status[i] == 0);  // complete: 2-3 mm is a free push
    }
  }
  CHECK(refused >= 1);
  CHECK(refused < 8);
}

TEST_CASE("a bad study file is refused with its line and key, and nothing is written", "[studies][sweep]") {
  TempDir dir;
  std::ofstream(dir.file("bad.toml")) << "[[parameter]]\npath = \"contact.fricton\"\nvalues = [0.1]\n";
  std::string log;
  CHECK(cisim_in(dir, "sweep bad.toml", &log) == 2);
  CHECK_THAT(log, Catch::Contains("bad.toml:2:8: parameter[0].path"));
  CHECK_THAT(log, Catch::Contains("did you mean 'contact.friction'"));
  CHECK_FALSE(std::filesystem::exists(dir.file("bad.h5")));
  CHECK(cisim_in(dir, "sweep missing.toml", &log) == 2);
  CHECK_THAT(log, Catch::Contains("missing.toml: file not found"));
}

TEST_CASE("example-study prints the built-in study, which parses", "[studies][sweep]") {
  TempDir dir;
  std::string text;
  REQUIRE(cisim_in(dir, "example-study", &text) == 0);
  CHECK_THAT(text, Catch::Contains("range = [0.0, 80.0, 10.0]"));
}

TEST_CASE("the plot script draws a study's four figures", "[studies][sweep][plots]") {
  if (!cisim::test::have_python_modules("matplotlib, h5py, numpy")) return;
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  REQUIRE(cisim_in(dir, "sweep study.toml -o s.h5 -q") == 0);
  const std::string log = run_script(dir, "plot_study.py", "s.h5 -o plots");
  INFO(log);
  for (const char* png : {"peak_wall_force.png", "peak_membrane_force.png", "outcome_rates.png",
                          "insertion_force_vs_depth.png"}) {
    INFO(png);
    CHECK(std::filesystem::file_size(dir.file(std::string("plots/") + png)) > 10000u);
  }
}

TEST_CASE("path_noise.py gives each resolution's runs, mean and spread, as the study's file holds them", "[studies][sweep][plots]") {
  if (!cisim::test::have_python_modules("h5py, numpy")) return;
  TempDir dir;
  // Two resolutions, three runs each at tilts of |N(0, 0.5 deg)|, pushed 8 mm (into the wall).
  std::ofstream(dir.file("noise.toml")) << "seed = 5\n[repetitions]\ncount = 3\ntool_tilt_sd_deg = 0.5\n"
                                           "[[parameter]]\npath = \"implant.elements\"\nvalues = [20, 30]\n"
                                           "[[parameter]]\npath = \"insertion.target_depth_mm\"\nvalues = [8.0]\n";
  REQUIRE(cisim_in(dir, "sweep noise.toml -o n.h5 -q") == 0);
  const std::string log = run_script(dir, "path_noise.py", "n.h5 --csv n.csv");
  CHECK_THAT(log, Catch::Contains("| implant.elements | runs |"));
  // The file's own numbers, grouped by elements.
  cisim::h5::Reader r(dir.file("n.h5"));
  const auto elements = r.read("/runs/params/implant.elements");
  const auto peak = r.read("/runs/summary/peak_insertion_force_mN");
  REQUIRE(elements.size() == 6u);
  std::map<int, std::vector<double>> by_elements;
  for (std::size_t i = 0; i < elements.size(); ++i) by_elements[static_cast<int>(elements[i])].push_back(peak[i]);
  // The CSV: one row per resolution with its runs, mean and sample sd.
  const auto rows = read_csv(dir.file("n.csv"));
  for (const auto& row : rows) {
    const int n_elements = static_cast<int>(std::stod(row.at("implant.elements")));
    const std::vector<double>& v = by_elements.at(n_elements);
    double mean = 0.0, ss = 0.0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double x : v) ss += (x - mean) * (x - mean);
    INFO(n_elements << " elements");
    CHECK(std::stoi(row.at("runs")) == 3);
    CHECK(std::stod(row.at("peak_insertion_mN_mean")) == Approx(mean).epsilon(1e-12));
    CHECK(std::stod(row.at("peak_insertion_mN_sd")) == Approx(std::sqrt(ss / 2.0)).epsilon(1e-9).margin(1e-12));
    CHECK(mean > 0.0);  // 8 mm reach the wall
  }
  CHECK(rows.size() == 2u);
}

TEST_CASE("slice_error.py gives a study's outcome and cell errors against a reference study, as the files hold them",
          "[studies][sweep][plots]") {
  if (!cisim::test::have_python_modules("matplotlib, h5py, numpy")) return;
  TempDir dir;
  // The same 8 runs (2 angles x 2 frictions x 2 tilts of |N(0, 1 deg)|, pushed 8 mm) at 20 and at
  // 40 elements, the finer one the reference.
  for (const int elements : {20, 40})
    std::ofstream(dir.file(fmt::format("e{}.toml", elements)))
        << "seed = 5\n[repetitions]\ncount = 2\ntool_tilt_sd_deg = 1.0\n"
           "[[parameter]]\npath = \"insertion.angle_deg\"\nvalues = [0.0, 40.0]\n"
           "[[parameter]]\npath = \"contact.friction\"\nvalues = [0.1, 0.45]\n"
           "[[parameter]]\npath = \"insertion.target_depth_mm\"\nvalues = [8.0]\n"
           "[[parameter]]\npath = \"implant.elements\"\nvalues = ["
        << elements << "]\n";
  REQUIRE(cisim_in(dir, "sweep e20.toml -o e20.h5 -q") == 0);
  REQUIRE(cisim_in(dir, "sweep e40.toml -o e40.h5 -q") == 0);
  const std::string log = run_script(dir, "slice_error.py", "e40.h5 e20.h5 -o slice --label e20.h5=coarse");
  CHECK_THAT(log, Catch::Contains("| coarse |"));
  CHECK(std::filesystem::file_size(dir.file("slice/slice.png")) > 10000u);
  // The files' own numbers: outcomes run by run, the cells' mean peak push and wall force.
  cisim::h5::Reader ref(dir.file("e40.h5")), coarse(dir.file("e20.h5"));
  const auto status_ref = ref.read("/runs/summary/status"), status = coarse.read("/runs/summary/status");
  REQUIRE(status.size() == 8u);
  double differ = 0.0;
  for (std::size_t i = 0; i < status.size(); ++i) differ += status[i] != status_ref[i] ? 1.0 / 8.0 : 0.0;
  const auto worst_cell = [&](const std::string& scalar) {
    const auto m_ref = ref.read("/aggregate/" + scalar + "/mean"), m = coarse.read("/aggregate/" + scalar + "/mean");
    REQUIRE(m.size() == 4u);
    double worst = 0.0;
    for (std::size_t c = 0; c < m.size(); ++c)
      if (m_ref[c] > 0.0) worst = std::max(worst, std::abs(m[c] - m_ref[c]) / m_ref[c]);
    return worst;
  };
  const auto rows = read_csv(dir.file("slice/slice.csv"));
  REQUIRE(rows.size() == 2u);  // the reference, then the coarse file
  CHECK(rows[0].at("name") == "e40");
  CHECK(std::stod(rows[0].at("worst")) == 0.0);
  const auto& row = rows[1];
  CHECK(row.at("name") == "coarse");
  CHECK(std::stod(row.at("outcome_runs")) == Approx(differ).margin(1e-9));
  const double push = worst_cell("peak_insertion_force_mN"), wall = worst_cell("peak_wall_force_mN");
  CHECK(std::stod(row.at("peak_insertion_force_mN_max")) == Approx(push).epsilon(1e-5));
  CHECK(std::stod(row.at("peak_wall_force_mN_max")) == Approx(wall).epsilon(1e-5));
  CHECK(push > 1e-4);  // 20 elements are not 40: the measure sees the difference
  CHECK(std::stod(row.at("worst")) == Approx(std::max({differ, push, wall})).epsilon(1e-5));
  // Run by run: 8 rows, each with the reference's status beside its own.
  const auto runs = read_csv(dir.file("slice/slice_runs.csv"));
  CHECK(runs.size() == 8u);
}

TEST_CASE("a study's failed runs are drawn one picture a run, each repeated to the same outcome", "[studies][sweep][plots]") {
  if (!cisim::test::have_python_modules("matplotlib, h5py, numpy")) return;
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;  // its Newton limit of 1 fails runs by design
  REQUIRE(cisim_in(dir, "sweep study.toml -o s.h5 -q") == 0);
  const std::string log = run_script(dir, "plot_study_runs.py",
                                     "s.h5 --study study.toml -o runs --statuses failed --limit 2 --cisim '" CISIM_EXE "'");
  INFO(log);
  CHECK_THAT(log, Catch::Contains("failed in the study, failed repeated"));
  CHECK_THAT(log, Catch::Contains("wrote 2 pictures"));
  CHECK(std::filesystem::file_size(dir.file("runs/contact_sheet.png")) > 10000u);
}

/// The data hash of the built-in study's slice below (0, 20 and 80 deg, one repetition): its
/// numbers are engine commit 01816fe's. It changed twice since, as datasets joined the data, no
/// number moving: /runs/summary/failure_kind (0x93606b2d01e32e9b before, then 0x38edfe969730f5a3)
/// and membrane_beyond_linear_increments (summary and aggregate). Then the force limit's landing
/// (a step past it by more than 2 % is halved): of the 18 runs the two it blocked past that moved,
/// 0 deg mu 0.45 from 103.31 to 101.50 mN at 17.195 mm (17.250) and 20 deg mu 0.6 from 102.55 to
/// 100.50 mN at 15.250 mm (15.266); the other 16 runs' summaries kept every bit, every status stayed
/// (0xa12273985508aafb before). Then (0x5364a30028390f93 before) the guide tube's penalty made
/// continuous (a node passing the tube's end was held twice) and the least squeeze kept at points
/// between two walls (contact_squeeze.hpp), on a new machine (AMD family 26, AVX-512): every
/// status stayed; the 12 runs that reach the cochlea moved, peak push by at most 1.5 % (run 7:
/// 25.68 to 25.28 mN), peak wall force by at most 5.5 % (run 9, stick-slip at 20 deg: 309.2 to
/// 292.1 mN), the blocked runs' depths by at most 0.16 mm (run 5: 15.25 to 15.41 mm);
/// results/stability.md, "The guide tube's penalty". Then (0x0e2a840cdae04536 before) equilibrium
/// steps shortened so that no point is carried through a wall it has seen ahead, the start's walls
/// queried, and energy-excess steps halved (results/stability.md, "Tunnelling"): every status
/// stayed and 16 of the 18 runs kept every summary value; the two at 20 deg and mu 0.45 and 0.6,
/// in stick-slip, moved (3 steps shortened in the second): blocked at 16.945 mm (16.944) with
/// 100.00 mN (100.03) and at 15.247 mm (15.254) with 100.04 mN (101.02), peak wall force 201.8
/// (202.8) and 154.7 mN (155.3). Then (0xe8a3d2eef03e8b79 before) the contact Newton's own scales
/// per contact and its non-monotone line search (coulomb_newton.cpp), the residual's rounding floor
/// recognised (contact_newton.cpp) and Newton's banded step where it is cheaper than the dense LU
/// (coulomb_newton_banded.cpp; results/pareto.md, "A contact Newton that does not crawl" and
/// "Newton's step through W's structure"): every status stayed; the 12 runs that reach the
/// cochlea moved, peak push by at most 2.0 % (run 8, 20 deg mu 0.2: 62.32 to 61.06 mN), peak wall
/// force by at most 6.6 % (run 10, 20 deg mu 0.45, stick-slip into the force limit: 201.8 to 215.1
/// mN), the blocked runs' depths by at most 0.23 mm (run 10: 16.945 to 16.711 mm); the 6 runs at
/// 80 deg kept every bit. Then (0x93310668cc4754f2 before) an outer iterate far from balance
/// solves its contacts to 1e-2 of its residual, not to the scene's tolerance, and such forces end
/// no step (contact_newton.cpp; results/pareto.md, "Contact solves as loose as the iterate"):
/// every status stayed; the completed runs' peak push moved by at most 1.9 % (run 8, 20 deg mu
/// 0.2: 61.06 to 62.22 mN; run 1, 0 deg mu 0.1: 24.73 to 24.38), the peak wall force by at most
/// 5.8 % (run 10, 20 deg mu 0.45, stick-slip into the force limit: 215.1 to 202.6 mN), the
/// blocked runs' depths by at most 0.26 mm (run 11: 15.247 to 14.992 mm), all within the spread
/// of the stick-slip paths (results/pareto.md); the 6 runs at 80 deg kept every bit. Run time
/// 255.8 -> 161.8 s. Then (0x6bc52fc9c671b72c before) the built-in wall's 64 segments around its
/// cross-section instead of 24 (scene.hpp, CochleaSpec; results/pareto.md, "The wall's mesh and
/// the presets"): every status stayed; the completed runs' peak push moved by at most 3.5 % (run 8,
/// 20 deg mu 0.2: 62.22 to 60.02 mN), the peak wall force by at most 4.8 % (run 8: 251.9 to 239.8
/// mN), the blocked runs' depths by at most 0.30 mm (run 9: 19.46 to 19.16 mm); the 6 runs at 80
/// deg kept every bit. The runs' time 147.8 -> 48.4 s (the three stick-slip runs at 20 deg: 39.3,
/// 53.0, 35.3 s -> 5.6, 19.5, 12.6 s). Update it only on purpose, saying why.
constexpr std::uint64_t kBuiltinSliceHash = 0x3b9d372965ce2fc1ull;

TEST_CASE("every run of the built-in study ends by a physical rule, none failed", "[studies][sweep][builtin]") {
  // Issue 15: "Every run of the built-in study either completes or ends by a physical rule", and
  // its outcomes differ with friction as the seed's do. The built-in study as `cisim example-study`
  // prints it, on a coarser grid: 0, 20 and 80 deg and one repetition, 18 of its 108 runs (the
  // whole study takes tens of minutes here, its slowest runs stick and slip at 30-60 deg and high
  // friction: results/study.md; at 80 deg the tool cannot be placed, 60 deg took 700 s of CI).
  TempDir dir;
  std::string log;
  REQUIRE(cisim_in(dir, "example-study", &log) == 0);
  std::string text = log;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"range = [0.0, 80.0, 10.0]", "values = [0.0, 20.0, 80.0]"},
                                 {"count = 2 ", "count = 1 "}}) {
    const std::size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  }
  {
    std::ofstream out(dir.file("builtin.toml"));
    out << text;
  }
  REQUIRE(cisim_in(dir, "sweep builtin.toml -o builtin.h5 -q", &log) == 0);
  const cisim::h5::Reader r(dir.file("builtin.h5"));
  const auto status = r.read_int("/runs/summary/status");
  const auto reason = r.read_strings("/runs/summary/reason");
  const auto angle = r.read("/runs/params/insertion.angle_deg");
  const auto friction = r.read("/runs/params/contact.friction");
  REQUIRE(status.size() == 18u);
  const int complete = 0, failed = 5;  // InsertionStatus
  int aligned_low = 0, aligned_low_complete = 0, high_complete = 0;
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (status[i] == failed) UNSCOPED_INFO("run " << i << ": " << reason[i]);
    if (angle[i] == 0.0 && friction[i] <= 0.2) {
      ++aligned_low;
      aligned_low_complete += status[i] == complete ? 1 : 0;
    }
    if (friction[i] >= 0.45) high_complete += status[i] == complete ? 1 : 0;
  }
  CHECK(std::count(status.begin(), status.end(), failed) == 0);
  // Box2D's determinism check: a fixed hash of these 18 runs' data (wall times left out). A change
  // that moves any number of any run changes it; such a change updates it here on purpose and
  // says why in its commit. The portable build (no -m flags, -ffp-contract=off) on x86-64.
  const std::uint64_t hash = cisim::test::data_hash(dir.file("builtin.h5"));
  const std::string build = r.read_string_attribute("/", "cisim_build");
  INFO(fmt::format("data hash {:#018x}, {}", hash, build));
  if (build.find("portable") != std::string::npos)
    CHECK(hash == kBuiltinSliceHash);
  else  // -march=native rounds its wider SIMD sums differently: its own numbers, no fixed hash
    WARN("the data hash is fixed for the portable build only; this build: " << build);
  // Aligned at low friction the array goes all the way; at high friction no run does.
  CHECK(aligned_low == 3);
  CHECK(aligned_low_complete == 3);
  CHECK(high_complete == 0);
}
