#pragma once
/// @file sweep_checks.hpp
/// @brief `cisim sweep` as a user runs it, and what its files must agree on: a short test study,
/// the command in a directory, the data of two study files compared bit for bit, and a wait
/// for the journal's first whole record.

#include "studies/io/h5_file.hpp"
#include "tests/support/cli_runner.hpp"

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

namespace cisim::test {

/// Runs `cisim <args>` in `dir`; returns the exit code, the log in `log`.
inline int cisim_in(const TempDir& dir, const std::string& args, std::string* log = nullptr) {
  const std::string log_path = dir.file("sweep.log");
  const std::string cmd = "cd '" + dir.path.string() + "' && '" + CISIM_EXE + "' " + args + " > '" + log_path + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (log != nullptr) {
    std::ifstream in(log_path);
    log->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// 12 short insertions (to 6 mm, 20 elements): 2 frictions x 2 Newton limits x 3 tilted
/// repetitions; a Newton limit of 1 fails once the implant meets the wall, so failures are in it too.
/// The array is the seed's 250 MPa one these tests were written for (the built-in array has 10 MPa).
inline const char* kStudy = R"(title = "test study"
seed = 11
[repetitions]
count = 3
tool_tilt_sd_deg = 0.5
[[parameter]]
path = "contact.friction"
values = [0.1, 0.3]
[[parameter]]
path = "solver.max_iterations"
values = [1, 30]
[[parameter]]
path = "insertion.target_depth_mm"
values = [6.0]
[[parameter]]
path = "implant.elements"
values = [20]
[[parameter]]
path = "implant.sections[0].youngs_modulus_MPa"
values = [250.0]
)";

/// kStudy with `repetitions` tilted repetitions a cell instead of 3 (4 cells, 4 x repetitions
/// runs): a study long enough to be stopped part way, by a kill or a full disk. kStudy itself is
/// over in a fraction of a second: its one-iteration runs fail at their first contact, in 20-40
/// increments, since an iterate's contact forces solved loosely far from balance do not end a step
/// (contact_newton.cpp). Before that, one iteration could end a time step in contact, and each
/// of them crawled on for 6000 time steps.
inline std::string study_with_repetitions(int repetitions) {
  std::string text = kStudy;
  const std::string from = "count = 3\n";
  text.replace(text.find(from), from.size(), "count = " + std::to_string(repetitions) + "\n");
  return text;
}

/// Whether a dataset holds a wall-clock time (the one thing that differs between reruns).
inline bool is_timing(const std::string& path) { return path.find("wall_time_s") != std::string::npos; }

/// Every dataset of two study files is equal, bit for bit, except the run times.
inline void require_same_data(const std::string& a, const std::string& b) {
  const cisim::h5::Reader ra(a), rb(b);
  const auto datasets = ra.datasets();
  REQUIRE(datasets == rb.datasets());
  REQUIRE(datasets.size() > 40u);
  for (const std::string& d : datasets) {
    if (is_timing(d)) continue;
    INFO(d);
    if (d == "/runs/summary/reason") {
      CHECK(ra.read_strings(d) == rb.read_strings(d));
      continue;
    }
    const auto va = ra.read(d), vb = rb.read(d);
    REQUIRE(va.size() == vb.size());
    // Bitwise: NaN == NaN here (memcmp), and 0.1 + 1e-17 != 0.1.
    CHECK(std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)) == 0);
  }
  CHECK(ra.read_string_attribute("/", "study_json") == rb.read_string_attribute("/", "study_json"));
}

/// A 64-bit FNV-1a hash of a study file's data: every dataset's path and bytes, in the file's
/// order, except the run times. It changes when any number of any run changes, by one bit.
inline std::uint64_t data_hash(const std::string& path) {
  std::uint64_t h = 14695981039346656037ull;
  const auto mix = [&h](const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  };
  const cisim::h5::Reader r(path);
  for (const std::string& d : r.datasets()) {
    if (is_timing(d)) continue;
    mix(d.data(), d.size());
    if (d == "/runs/summary/reason") {
      for (const std::string& reason : r.read_strings(d)) mix(reason.data(), reason.size() + 1);
      continue;
    }
    const std::vector<double> values = r.read(d);
    mix(values.data(), values.size() * sizeof(double));
  }
  return h;
}

/// Waits until the journal holds at least one whole record: its 32-byte header, then a record
/// head (magic, zeros, run id, payload size), the payload and its checksum.
inline bool wait_for_journal(const std::string& journal) {
  for (int i = 0; i < 3000; ++i) {
    std::ifstream in(journal, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() >= 56) {
      std::uint64_t payload = 0;
      std::memcpy(&payload, bytes.data() + 48, 8);
      if (bytes.size() >= 56 + payload + 8) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

}  // namespace cisim::test
