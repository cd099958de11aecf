// A study run's scene from the base scene (studies/design/scene_patch.hpp), two values and a tool
// tilt set: in the parsed scene, as a study makes it, against printing the scene and parsing the
// text again, as a study made it until issue 16 (the same values set after the print, so both
// give the same scene). Reported: microseconds per run's scene.
#include "engine/scene/scene.hpp"
#include "engine/scene/scene_paths.hpp"
#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

namespace {

std::vector<cisim::ParameterSpec> parameters() {
  std::vector<cisim::ParameterSpec> p(2);
  p[0].path = "contact.friction";
  p[1].path = "insertion.angle_deg";
  return p;
}

void BM_RunSceneParsed(benchmark::State& state) {
  const cisim::ScenePatcher patcher(cisim::default_insertion_toml(), "<built-in insertion>");
  const std::vector<cisim::ParameterSpec> p = parameters();
  const std::vector<double> values{0.3, 20.0};
  for (auto _ : state) benchmark::DoNotOptimize(patcher.scene(p, values, 1.5, 40.0, "run"));
}

void BM_RunSceneReparsed(benchmark::State& state) {
  const cisim::BeamScene base = cisim::parse_scene_text(cisim::default_insertion_toml(), "<built-in insertion>");
  for (auto _ : state) {
    cisim::BeamScene scene = base;
    cisim::set_scene_number(scene, "contact.friction", 0.3, "run");
    cisim::set_scene_number(scene, "insertion.angle_deg", 21.5, "run");
    benchmark::DoNotOptimize(cisim::parse_scene_text(cisim::to_toml(scene), "run"));
  }
}

}  // namespace

BENCHMARK(BM_RunSceneParsed)->Name("study/run_scene_parsed")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RunSceneReparsed)->Name("study/run_scene_reparsed_text")->Unit(benchmark::kMicrosecond);
