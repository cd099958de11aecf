// Every input that ever crashed, hung or broke a sanitizer in a fuzz target
// (tests/fuzz/regressions/<reader>/), fed again: each must end accepted or refused by the
// reader's own error, here in the ordinary build as in the sanitised one.
#include "tests/fuzz/fuzz_entry.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::filesystem::path> inputs(const std::string& reader) {
  std::vector<std::filesystem::path> out;
  const std::filesystem::path dir = std::filesystem::path(CISIM_SOURCE_DIR) / "tests/fuzz/regressions" / reader;
  if (std::filesystem::is_directory(dir))
    for (const auto& entry : std::filesystem::directory_iterator(dir)) out.push_back(entry.path());
  return out;
}

}  // namespace

TEST_CASE("every input that crashed a fuzz target ends accepted or refused", "[fuzz]") {
  int fed = 0;
  for (const auto& path : inputs("scene")) {
    INFO(path);
    (void)cisim::fuzz::feed_scene(read_bytes(path));
    ++fed;
  }
  for (const auto& path : inputs("study")) {
    INFO(path);
    (void)cisim::fuzz::feed_study(read_bytes(path));
    ++fed;
  }
  for (const auto& path : inputs("mesh")) {
    INFO(path);
    const std::string bytes = read_bytes(path);
    (void)cisim::fuzz::feed_mesh(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++fed;
  }
  for (const auto& path : inputs("journal")) {
    INFO(path);
    const std::string bytes = read_bytes(path);
    (void)cisim::fuzz::feed_journal(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++fed;
  }
  CHECK(fed >= 3);
}
