/// @file main.cpp
/// @brief The `cisim` command line: parses the subcommand and its options, and runs it
/// (`scene_commands.cpp`: run, geometry; `study_commands.cpp`: sweep, design, merge).

#include "studies/cli/commands.hpp"

#include "engine/insertion/insertion.hpp"
#include "engine/scene/scene.hpp"
#include "kernels/beam_element.hpp"
#include "studies/design/study.hpp"
#include "studies/runner/mpi_launch.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

/// Version, compiler, flags and SIMD width, stored with every output.
std::string cisim::cli::output_beside(const std::string& given, const std::string& input_path, const char* fallback) {
  if (!given.empty()) return given;
  if (input_path.empty()) return fallback;
  return std::filesystem::path(input_path).stem().string() + ".h5";
}

std::string cisim::cli::build_info() {
  return fmt::format("cisim {} (g++ {}.{}, {}, SIMD {} x {} doubles)", CISIM_VERSION, __GNUC__, __GNUC_MINOR__,
                     CISIM_ISA_FLAGS, cisim::kernels::simd_arch_name(), cisim::kernels::simd_lane_count());
}

/// The command line: one subcommand, its exit code.
int dispatch(int argc, char** argv) {
  using namespace cisim::cli;
  CLI::App app{"cisim: cochlear-implant insertion simulator"};
  app.set_version_flag("--version", build_info());
  app.require_subcommand(1);

  std::string scene_path, out_path;
  bool quiet = false, verbose = false;
  auto* run = app.add_subcommand("run", "Solve a scene and write the results as HDF5 (no scene: the built-in insertion)");
  run->add_option("scene", scene_path, "scene file (TOML)");
  run->add_option("-o,--output", out_path, "output HDF5 file (default: the scene's name with .h5)");
  run->add_flag("-q,--quiet", quiet, "print only warnings and errors");
  run->add_flag("-v,--verbose", verbose, "also print every Newton and contact iteration (debug; with CISIM_TRACE=1 in the environment, every contact of every iterate too)");
  bool frames = false;
  run->add_flag("--frames", frames, "an insertion also writes every increment's centreline, the walls and the deflected "
                                    "membrane (/frames) and an XDMF sidecar <out>.xmf for ParaView");
  std::string png;
  run->add_option("--png", png, "an insertion also draws its final configuration to this PNG: walls, membrane, the "
                                "array, its contacts coloured by force (implies --frames; python3-matplotlib)");

  std::string preset;
  std::vector<std::string> preset_names;
  std::string preset_help = "an insertion at a named resolution, whatever the scene says:";
  for (const cisim::ResolutionPreset& p : cisim::resolution_presets()) {
    preset_names.emplace_back(p.name);
    preset_help += fmt::format(" {} ({})", p.name, p.summary);
  }
  run->add_option("--preset", preset, preset_help + " (README, \"Presets\")")->check(CLI::IsMember(preset_names));

  std::string geometry_scene, geometry_out;
  auto* geometry = app.add_subcommand("geometry", "Build the scene's cochlea and export its walls and membrane (no scene: the built-in cochlea)");
  geometry->add_option("scene", geometry_scene, "scene file (TOML)");
  geometry->add_option("-o,--output", geometry_out, "mesh file: .stl, .obj or .ply (default: cochlea.obj, or <scene>_cochlea.obj)");
  geometry->add_flag("-q,--quiet", quiet, "print only warnings and errors");

  auto* example = app.add_subcommand("example-scene", "Print the built-in insertion scene, to start a scene file from");
  bool static_example = false;
  example->add_flag("--static", static_example, "print the static beam example (a tip load, no walls) instead");

  SweepRequest sweep_request;
  auto* sweep = app.add_subcommand("sweep", "Run a sensitivity study of many insertions in parallel (no study: the built-in study); "
                                            "under mpirun (a build with -DCISIM_MPI=ON), on every rank");
  sweep->add_option("study", sweep_request.study_path, "study file (TOML)");
  sweep->add_option("-o,--output", sweep_request.output, "output HDF5 file (default: the study's 'output', or its name with .h5; "
                                                         "a shard: <name>.shard<i>of<n>.h5)");
  sweep->add_option("-j,--threads", sweep_request.threads, "worker threads (default: one per core; under MPI, per rank: "
                                                           "the node's cores shared between its ranks)")
      ->check(CLI::NonNegativeNumber);
  sweep->add_option("--shard", sweep_request.shard, "run only the i-th of n interleaved slices of the runs (run_id % n == i, "
                                                    "0 <= i < n), as a job array's task would; cisim merge combines them");
  sweep->add_flag("--fresh", sweep_request.fresh, "start again: discard the journal of an unfinished run of this study");
  sweep->add_option("--snapshot-s", sweep_request.snapshot_s, "rewrite the HDF5 file from the journal this often, in s (default 60)")
      ->check(CLI::PositiveNumber);
  sweep->add_flag("-q,--quiet", sweep_request.quiet, "print only warnings, errors and no progress");
  sweep->add_flag("--print-output", sweep_request.print_output, "print the output file's path and exit (for scripts)");

  std::string design_study;
  int design_saltelli = 0, design_dimensions = 0;
  auto* design = app.add_subcommand("design", "Print a study's planned runs as CSV (run_id, cell, repetition, tilt, then "
                                              "each parameter's value), without running them");
  design->add_option("study", design_study, "study file (TOML; default: the built-in study)");
  design->add_option("--unit-saltelli", design_saltelli, "instead, the Saltelli design of N base samples in the unit cube "
                                                         "(N (2D + 2) rows; for model-function checks)")
      ->check(CLI::Range(1, 10'000'000));
  design->add_option("--dimensions", design_dimensions, "D, with --unit-saltelli")->check(CLI::Range(1, 1000));
  long long design_run_scene = -1;
  design->add_option("--run-scene", design_run_scene, "instead, the resolved scene of run ID (cisim run repeats it)")
      ->check(CLI::NonNegativeNumber);

  auto* sensitivity = app.add_subcommand("sensitivity", "Sobol indices of a saltelli study's outputs, written into its "
                                                        "file (runs studies/plots/sensitivity.py: OpenTURNS; --help for its options)");
  sensitivity->allow_extras();
  sensitivity->prefix_command();

  std::string merge_study, merge_out;
  std::vector<std::string> merge_inputs;
  auto* merge = app.add_subcommand("merge", "Combine the files of a study's shards (cisim sweep --shard) into the file one sweep would write");
  merge->add_option("inputs", merge_inputs, "the shards' study files (HDF5)")->required()->check(CLI::ExistingFile);
  merge->add_option("--study", merge_study, "the study file the shards ran (default: the built-in study)");
  merge->add_option("-o,--output", merge_out, "output HDF5 file")->required();

  auto* example_study = app.add_subcommand("example-study", "Print the built-in study, to start a study file from");

  CLI11_PARSE(app, argc, argv);
  spdlog::set_pattern("%^[%l]%$ %v");
  if (quiet || sweep_request.quiet) spdlog::set_level(spdlog::level::warn);
  if (verbose) spdlog::set_level(std::getenv("CISIM_TRACE") ? spdlog::level::trace : spdlog::level::debug);
  if (*example) {
    std::cout << (static_example ? cisim::default_scene_toml() : cisim::default_insertion_toml());
    return 0;
  }
  if (*example_study) {
    std::cout << cisim::default_study_toml();
    return 0;
  }
  if (*geometry) return run_geometry(geometry_scene, geometry_out);
  // Under an MPI launcher only a sweep shares its work between the ranks; anything else would run
  // once per rank into the same file.
  const int launched_ranks = cisim::launcher_world_size();
  if (launched_ranks > 1 && !*sweep) {
    spdlog::error("started by mpirun with {} ranks: only 'cisim sweep' divides its work between ranks; run this "
                  "command without mpirun", launched_ranks);
    return kExitBadInput;
  }
  if (*sweep && launched_ranks > 0) {
#if CISIM_WITH_MPI
    const cisim::MpiSession mpi(&argc, &argv);
    if (mpi.rank() != 0) spdlog::set_level(spdlog::level::err);  // rank 0 reports
    return run_sweep(sweep_request, &mpi);
#else
    if (launched_ranks > 1) {
      spdlog::error("started by mpirun with {} ranks, but this cisim was built without MPI: every rank would run the "
                    "whole study into the same file. Build with -DCISIM_MPI=ON (README, \"On a cluster\"), or run "
                    "shards instead: cisim sweep --shard i/n, then cisim merge", launched_ranks);
      return kExitBadInput;
    }
#endif
  }
  if (*sweep) return run_sweep(sweep_request, nullptr);
  if (*merge) return run_merge(merge_study, merge_inputs, merge_out);
  if (*sensitivity) {
    // The estimators are OpenTURNS' (Python); the script sits in the source tree this was built from.
    const std::string script = CISIM_SOURCE_DIR "/studies/plots/sensitivity.py";
    std::vector<std::string> args{"/usr/bin/python3", script};
    for (const std::string& extra : sensitivity->remaining()) args.push_back(extra);
    std::vector<char*> argv_out;
    for (std::string& a : args) argv_out.push_back(a.data());
    argv_out.push_back(nullptr);
    ::execv(argv_out[0], argv_out.data());
    spdlog::error("cannot start {} {}: {}", args[0], script, std::strerror(errno));
    return kExitBadInput;
  }
  if (*design) {
    if (design_saltelli > 0 && design_dimensions < 1) {
      spdlog::error("--unit-saltelli needs --dimensions D");
      return kExitBadInput;
    }
    return run_design(design_study, design_saltelli, design_dimensions, design_run_scene);
  }
  return run_scene(scene_path, out_path, frames, png, preset);
}

int main(int argc, char** argv) {
  const int code = dispatch(argc, argv);
  if (code == cisim::cli::kExitOutputError) {
    // HDF5 1.10 keeps a file whose write failed (a full disk) open, and its exit handler then
    // crashes closing it: leave without exit handlers, once the messages are out. What was
    // written stays as it was (the journal and any earlier file).
    spdlog::shutdown();
    std::fflush(nullptr);
    std::_Exit(code);
  }
  return code;
}
