#pragma once
/// @file shared_data.hpp
/// @brief Finds test data under ../shared/data beside the clone: a missing file skips the test
/// with a warning, or fails it when CI=true.

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace cisim::test {

/// Path of a file under ../shared/data; nullopt (after a WARN) if absent, a failure if CI=true.
inline std::optional<std::string> shared_data_file(const std::string& relative) {
  const std::string path = std::string(CISIM_SHARED_DIR) + "/data/" + relative;
  if (std::filesystem::exists(path)) return path;
  const char* ci = std::getenv("CI");
  if (ci != nullptr && std::string(ci) == "true") FAIL("shared test data missing: " << path);
  WARN("shared test data missing, test skipped: " << path);
  return std::nullopt;
}

}  // namespace cisim::test
