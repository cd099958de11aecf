#pragma once
/// @file fuzz_entry.hpp
/// @brief The inputs the fuzz targets feed, as functions: the libFuzzer targets call them, and so
/// does the test suite on every input that ever crashed (tests/fuzz/regressions), so that a
/// crash found once stays fixed in a build without sanitizers too.

#include "engine/geometry/mesh_io.hpp"
#include "engine/scene/scene.hpp"
#include "studies/design/study.hpp"
#include "studies/runner/journal.hpp"

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace cisim::fuzz {

/// How an input ended: accepted, or refused with the reader's own error. Anything else (another
/// exception, a crash, a hang) is a bug.
enum class Outcome { accepted, refused };

/// `read()`'s outcome: accepted, or refused by a SceneError (the scene and study readers').
template <class Read>
Outcome outcome_of_reading(Read read) {
  try {
    read();
    return Outcome::accepted;
  } catch (const SceneError&) {
    return Outcome::refused;
  }
}

/// The scene reader on `text`.
inline Outcome feed_scene(const std::string& text) {
  return outcome_of_reading([&] { (void)parse_scene_text(text, "fuzz.toml"); });
}

/// The study reader on `text` (a study without `scene` uses the built-in insertion).
inline Outcome feed_study(const std::string& text) {
  return outcome_of_reading([&] { (void)parse_study_text(text, "fuzz_study.toml"); });
}

/// The mesh loader on `bytes`: the first byte picks the format (STL, OBJ, PLY), the rest is the
/// file, written to a file of this process's own under /tmp.
inline Outcome feed_mesh(const std::uint8_t* bytes, std::size_t size) {
  if (size == 0) return Outcome::refused;
  static const char* const kExtensions[] = {".stl", ".obj", ".ply"};
  const std::string path = "/tmp/cisim_fuzz_mesh_" + std::to_string(::getpid()) + kExtensions[bytes[0] % 3];
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    (void)load_mesh(path);
    return Outcome::accepted;
  } catch (const MeshError&) {
    return Outcome::refused;
  }
}

/// The journal reader used on resume on `bytes` as one run's record: framed with a valid header,
/// size and checksum (so that the payload reaches the decoder, which random bytes would not get
/// past the checksum), followed by the same bytes again as a torn tail, and every record the open
/// indexes read back. Refused means the journal's own std::runtime_error.
inline Outcome feed_journal(const std::uint8_t* bytes, std::size_t size) {
  constexpr std::uint64_t kStudyHash = 0x5eed, kRuns = 4;
  const std::string payload(reinterpret_cast<const char*>(bytes), size);
  const std::string path = "/tmp/cisim_fuzz_journal_" + std::to_string(::getpid());
  {
    // The header as journal.cpp writes it: magic, study hash, runs, checksum of those 24 bytes.
    std::string file("CISIMJ03", 8);
    file.append(reinterpret_cast<const char*>(&kStudyHash), 8);
    file.append(reinterpret_cast<const char*>(&kRuns), 8);
    const std::uint64_t header_check = fnv1a64(file);
    file.append(reinterpret_cast<const char*>(&header_check), 8);
    const std::uint64_t id = 0, payload_size = payload.size(), check = fnv1a64(payload);
    file.append("CRUN\0\0\0\0", 8);
    file.append(reinterpret_cast<const char*>(&id), 8);
    file.append(reinterpret_cast<const char*>(&payload_size), 8);
    file += payload;
    file.append(reinterpret_cast<const char*>(&check), 8);
    file += payload;  // a torn tail: cut off by the open
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(file.data(), static_cast<std::streamsize>(file.size()));
  }
  try {
    const Journal journal(path, kStudyHash, kRuns);
    for (const cisim::JournalEntry& entry : journal.entries()) (void)journal.read(entry);
    return Outcome::accepted;
  } catch (const std::runtime_error&) {
    return Outcome::refused;
  }
}

}  // namespace cisim::fuzz
