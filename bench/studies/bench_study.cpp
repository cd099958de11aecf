// A short study through run_study (what `cisim sweep` calls) on 1 and 2 worker threads: 24
// insertions of the built-in array to 7.5 mm with 20 elements (free push, then the wall contacts
// of the first turn), written to a journal and an HDF5 file in /tmp.
// Reported: runs per second. The default study's own throughput is measured with the command
// line in results/study.md.
#include "studies/design/study.hpp"
#include "studies/runner/study_runner.hpp"

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace {

const char* kStudy = R"(title = "bench study"
seed = 1
[repetitions]
count = 3
tool_tilt_sd_deg = 0.5
[[parameter]]
path = "contact.friction"
values = [0.05, 0.2, 0.4, 0.6]
[[parameter]]
path = "insertion.angle_deg"
values = [0.0, 20.0]
[[parameter]]
path = "insertion.target_depth_mm"
values = [7.5]
[[parameter]]
path = "implant.elements"
values = [20]
)";

void BM_ShortStudy(benchmark::State& state) {
  const cisim::StudySpec study = cisim::parse_study_text(kStudy, "bench-study.toml");
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("cisim-bench-study-" + std::to_string(::getpid()) + ".h5")).string();
  cisim::StudyRunOptions options;
  options.threads = static_cast<int>(state.range(0));
  options.quiet = true;
  options.fresh = true;
  double runs = 0;
  for (auto _ : state) {
    const cisim::StudyRunSummary s = cisim::run_study(study, out, options);
    runs += static_cast<double>(s.runs_done);
  }
  std::filesystem::remove(out);
  state.counters["runs_per_s"] = benchmark::Counter(runs, benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

}  // namespace

BENCHMARK(BM_ShortStudy)->Name("study/short_24_runs")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
