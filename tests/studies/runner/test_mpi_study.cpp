/// @file test_mpi_study.cpp
/// @brief `mpirun -np N cisim sweep` as a cluster user runs it (a build with -DCISIM_MPI=ON): the
/// data of `-j 1` bit for bit on 2 and 3 ranks, a job whose worker rank is killed (or all of whose
/// ranks are) continued by the same command to the same data, and a build without MPI refusing
/// to run a study once per rank.

#include "tests/support/sweep_checks.hpp"

#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using cisim::test::cisim_in;
using cisim::test::kStudy;
using cisim::test::require_same_data;
using cisim::test::TempDir;
using cisim::test::wait_for_journal;

namespace {

/// mpirun with what this machine needs: more ranks than cores, and root in CI's container.
std::string mpirun(int ranks) {
  return std::string(CISIM_MPIEXEC) + " -np " + std::to_string(ranks) + " --oversubscribe" +
         (::geteuid() == 0 ? " --allow-run-as-root" : "") + " ";
}

/// Runs `mpirun -np ranks <exe> <args>` in `dir`; the exit code, the log in `log`.
int mpi_in(const TempDir& dir, int ranks, const std::string& exe, const std::string& args, std::string* log = nullptr) {
  const std::string log_path = dir.file("mpi.log");
  const std::string cmd = "cd '" + dir.path.string() + "' && " + mpirun(ranks) + "'" + exe + "' " + args + " > '" +
                          log_path + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (log != nullptr) {
    std::ifstream in(log_path);
    log->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Starts `mpirun -np ranks cisim sweep study -o out` in the background (its own process group).
pid_t start_mpi_sweep(const TempDir& dir, int ranks, const std::string& out) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    if (::chdir(dir.path.c_str()) != 0) ::_exit(127);
    const std::string cmd = "exec " + mpirun(ranks) + "'" + CISIM_EXE + "' sweep study.toml -o " + out +
                            " -j 1 > background.log 2>&1";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

/// The pid of the process started by `parent` whose environment says it is MPI rank `rank`.
pid_t rank_pid(pid_t parent, int rank) {
  for (int attempt = 0; attempt < 2000; ++attempt) {
    for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
      const std::string name = entry.path().filename().string();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      std::ifstream stat(entry.path() / "stat");
      std::string line;
      std::getline(stat, line);
      const auto close = line.rfind(')');
      if (close == std::string::npos) continue;
      std::istringstream rest(line.substr(close + 2));
      char state = 0;
      int ppid = 0;
      rest >> state >> ppid;
      if (ppid != parent) continue;
      std::ifstream environ(entry.path() / "environ", std::ios::binary);
      const std::string env((std::istreambuf_iterator<char>(environ)), std::istreambuf_iterator<char>());
      if (env.find(std::string("OMPI_COMM_WORLD_RANK=") + std::to_string(rank) + '\0') != std::string::npos)
        return static_cast<pid_t>(std::stoi(name));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return -1;
}

}  // namespace

TEST_CASE("mpirun with 2 and 3 ranks gives the data of -j 1, bit for bit", "[studies][mpi]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  REQUIRE(cisim_in(dir, "sweep study.toml -o one.h5 -j 1 -q") == 0);
  for (int ranks : {2, 3}) {
    INFO(ranks << " ranks");
    const std::string out = "ranks" + std::to_string(ranks) + ".h5";
    std::string log;
    REQUIRE(mpi_in(dir, ranks, CISIM_EXE, "sweep study.toml -o " + out, &log) == 0);
    INFO(log);
    CHECK_THAT(log, Catch::Contains(std::to_string(ranks) + " MPI ranks; rank 0 writes the output"));
    CHECK_THAT(log, Catch::Contains("12 of 12 runs done"));
    require_same_data(dir.file("one.h5"), dir.file(out));
    const cisim::h5::Reader r(dir.file(out));
    CHECK(r.read_int64_attribute("/", "ranks") == ranks);
    CHECK(r.read_string_attribute("/", "status") == "complete");
    CHECK_FALSE(std::filesystem::exists(dir.file(out + ".journal")));
  }
}

TEST_CASE("a job that loses a rank, or all of them, continues with the same command to the same data",
          "[studies][mpi]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << cisim::test::study_with_repetitions(200);  // 800 runs: killed part way
  REQUIRE(cisim_in(dir, "sweep study.toml -o reference.h5 -j 1 -q") == 0);
  for (const bool whole_job : {false, true}) {
    INFO((whole_job ? "every process of the job killed" : "worker rank 1 killed"));
    const std::string out = whole_job ? "all.h5" : "one_rank.h5";
    const pid_t job = start_mpi_sweep(dir, 2, out);
    REQUIRE(wait_for_journal(dir.file(out + ".journal")));
    if (whole_job) {
      ::kill(-job, SIGKILL);  // mpirun and its ranks, at once
    } else {
      const pid_t worker = rank_pid(job, 1);
      REQUIRE(worker > 0);
      ::kill(worker, SIGKILL);  // Open MPI then ends the job
    }
    int status = 0;
    ::waitpid(job, &status, 0);
    CHECK_FALSE((WIFEXITED(status) && WEXITSTATUS(status) == 0));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // ranks of a killed mpirun go too
    // Every run rank 0 had counted is in the journal.
    REQUIRE(std::filesystem::exists(dir.file(out + ".journal")));
    std::string log;
    REQUIRE(mpi_in(dir, 2, CISIM_EXE, "sweep study.toml -o " + out, &log) == 0);
    INFO(log);
    CHECK_THAT(log, Catch::Contains("continuing"));
    require_same_data(dir.file("reference.h5"), dir.file(out));
    const cisim::h5::Reader r(dir.file(out));
    const auto ids = r.read_int64("/runs/summary/run_id");
    CHECK(ids.size() == 800u);
    CHECK(std::set<std::int64_t>(ids.begin(), ids.end()).size() == 800u);  // none lost, none twice
  }
}

TEST_CASE("under mpirun, a build without MPI and commands other than sweep refuse to run once per rank",
          "[studies][mpi]") {
  TempDir dir;
  std::ofstream(dir.file("study.toml")) << kStudy;
  std::string log;
  CHECK(mpi_in(dir, 2, CISIM_EXE_WITHOUT_MPI, "sweep study.toml -o x.h5", &log) != 0);
  CHECK_THAT(log, Catch::Contains("this cisim was built without MPI") && Catch::Contains("--shard i/n"));
  CHECK_FALSE(std::filesystem::exists(dir.file("x.h5")));
  CHECK(mpi_in(dir, 2, CISIM_EXE, "run -o y.h5", &log) != 0);
  CHECK_THAT(log, Catch::Contains("only 'cisim sweep' divides its work between ranks"));
  CHECK_FALSE(std::filesystem::exists(dir.file("y.h5")));
}
