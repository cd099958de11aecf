#pragma once
/// @file cli_runner.hpp
/// @brief Runs the `cisim` executable the way a user does: a scene file in, an HDF5 file out.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace cisim::test {

/// A fresh directory under the system temp dir, removed when the object goes. Made by mkdtemp, so
/// that it is new even where a killed test left its own behind: a name from the process id was
/// reused (pid_max is 32768 in CI's container) and a test found the old one's files.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string name = (std::filesystem::temp_directory_path() / "cisim-test-XXXXXX").string();
    if (::mkdtemp(name.data()) == nullptr) throw std::runtime_error("cannot make a temporary directory: " + name);
    path = name;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

/// Result of one `cisim` invocation.
struct CliRun {
  int exit_code = -1;
  std::string output_path;  ///< the HDF5 file it was asked to write
  std::string log;          ///< what it printed (stdout and stderr)
};

/// Writes `scene_text` to dir/name and runs `cisim run` on it with `-o dir/<stem>.h5`.
inline CliRun run_scene(const TempDir& dir, const std::string& scene_text, const std::string& name = "scene.toml",
                        const std::string& extra_args = "") {
  const std::string scene = dir.file(name);
  std::ofstream(scene) << scene_text;
  CliRun run;
  run.output_path = dir.file(std::filesystem::path(name).stem().string() + ".h5");
  const std::string log = dir.file(name + ".log");
  const std::string cmd = std::string("'") + CISIM_EXE + "' run '" + scene + "' -o '" + run.output_path + "' " +
                          extra_args + " > '" + log + "' 2>&1";
  const int status = std::system(cmd.c_str());
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  run.log.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return run;
}

}  // namespace cisim::test
