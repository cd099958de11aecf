// libFuzzer target: the study journal's reader, as a resumed study opens it (fuzz_entry.hpp).
#include "tests/fuzz/fuzz_entry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)cisim::fuzz::feed_journal(data, size);
  return 0;
}
