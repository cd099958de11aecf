/// @file journal.cpp
/// @brief The append-only, checksummed journal of finished runs.
///
/// Layout: a 32-byte header ("CISIMJ03" since the solve's failure kind joined the records, study hash, runs in the study, checksum of those 24
/// bytes), then records: magic "CRUN", 4 zero bytes, run id, payload size, payload (serialise),
/// checksum of the payload. Integers are native (little-endian on every machine cisim builds on).

#include "studies/runner/journal.hpp"

#include <fmt/format.h>

#include <algorithm>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace cisim {

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

namespace {

constexpr char kMagic[8] = {'C', 'I', 'S', 'I', 'M', 'J', '0', '3'};
constexpr char kRecordMagic[4] = {'C', 'R', 'U', 'N'};
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kRecordHead = 24;  // magic, zeros, run id, payload size
constexpr std::uint64_t kMaxRecordBytes = 0x7fffffffu;  // one MPI message; JournalEntry keeps 32 bits

/// The header for a study.
std::string header(std::uint64_t study_hash, std::uint64_t runs_total) {
  std::string h(kMagic, sizeof kMagic);
  h.append(reinterpret_cast<const char*>(&study_hash), 8);
  h.append(reinterpret_cast<const char*>(&runs_total), 8);
  const std::uint64_t check = fnv1a64(h);
  h.append(reinterpret_cast<const char*>(&check), 8);
  return h;
}

/// Reads exactly `n` bytes at `offset`; false at the end of the file.
bool read_at(int fd, std::uint64_t offset, char* out, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd, out + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    done += static_cast<std::size_t>(got);
  }
  return true;
}

/// A uint64 from 8 bytes.
std::uint64_t u64(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(fmt::format("journal {}: {}", path, what));
}

}  // namespace

Journal::Journal(const std::string& path, std::uint64_t study_hash, std::uint64_t runs_total)
    : path_(path), recorded_(runs_total, false) {
  const std::string expected = header(study_hash, runs_total);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  ::fstat(fd, &st);
  const auto file_size = static_cast<std::uint64_t>(st.st_size);
  std::uint64_t good_end = kHeaderBytes;
  if (file_size < kHeaderBytes) {
    // New (or torn before its header was complete): start it afresh.
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, expected.data(), kHeaderBytes, 0) != static_cast<ssize_t>(kHeaderBytes)) {
      ::close(fd);
      fail(path, fmt::format("cannot write the header: {}", std::strerror(errno)));
    }
  } else {
    std::string found(kHeaderBytes, '\0');
    read_at(fd, 0, found.data(), kHeaderBytes);
    if (found != expected) {
      ::close(fd);
      fail(path, "belongs to another study (or another version of this one): remove it, or run with --fresh, "
                 "to start the study again");
    }
    // Index every intact record; the first torn or corrupt one ends the journal.
    std::vector<char> head(kRecordHead);
    std::string payload;
    while (good_end + kRecordHead + 8 <= file_size) {
      read_at(fd, good_end, head.data(), kRecordHead);
      const std::uint64_t size = u64(head.data() + 16);
      if (std::memcmp(head.data(), kRecordMagic, 4) != 0 || size > file_size - good_end - kRecordHead - 8 ||
          size > kMaxRecordBytes)
        break;
      payload.resize(size);
      char check[8];
      if (!read_at(fd, good_end + kRecordHead, payload.data(), size) ||
          !read_at(fd, good_end + kRecordHead + size, check, 8) || u64(check) != fnv1a64(payload)) {
        break;
      }
      try {
        const RunRecord r = deserialise(payload);
        // A run the study does not have is corruption: the journal ends there. A run read
        // before keeps its first record, as append does.
        if (r.run_id < 0 || static_cast<std::uint64_t>(r.run_id) >= runs_total) break;
        if (!recorded_[static_cast<std::size_t>(r.run_id)]) {
          recorded_[static_cast<std::size_t>(r.run_id)] = true;
          entries_.push_back(JournalEntry{r.run_id, good_end + kRecordHead, static_cast<std::uint32_t>(size),
                                          static_cast<std::uint32_t>(r.trace.size())});
        }
      } catch (const std::runtime_error&) {
        break;
      }
      good_end += kRecordHead + size + 8;
    }
    if (good_end < file_size) {
      dropped_ = 1;
      if (::ftruncate(fd, static_cast<off_t>(good_end)) != 0) {
        ::close(fd);
        fail(path, fmt::format("cannot cut off a torn record: {}", std::strerror(errno)));
      }
    }
  }
  fd_ = fd;
  end_ = good_end;
}

Journal::~Journal() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
}

void Journal::append(const RunRecord& record) {
  const std::string payload = serialise(record);
  std::string bytes(kRecordMagic, 4);
  bytes.append(4, '\0');
  const std::uint64_t id = static_cast<std::uint64_t>(record.run_id), size = payload.size();
  bytes.append(reinterpret_cast<const char*>(&id), 8);
  bytes.append(reinterpret_cast<const char*>(&size), 8);
  bytes += payload;
  const std::uint64_t check = fnv1a64(payload);
  bytes.append(reinterpret_cast<const char*>(&check), 8);

  if (size > kMaxRecordBytes)
    fail(path_, fmt::format("run {}'s record is {} bytes, more than a record may hold (2 GiB)", record.run_id, size));
  const std::lock_guard lock(mutex_);
  if (record.run_id < 0 || static_cast<std::size_t>(record.run_id) >= recorded_.size())
    fail(path_, fmt::format("run {} is not a run of this study (0 to {})", record.run_id, recorded_.size() - 1));
  if (recorded_[static_cast<std::size_t>(record.run_id)]) return;
  // One write(2) per record, at the known end: a killed process leaves whole records, or a torn
  // last one that the next open cuts off.
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(end_ + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(path_, fmt::format("cannot append run {}: {}", record.run_id, std::strerror(errno)));
    done += static_cast<std::size_t>(n);
  }
  recorded_[static_cast<std::size_t>(record.run_id)] = true;
  entries_.push_back(JournalEntry{record.run_id, end_ + kRecordHead, static_cast<std::uint32_t>(size),
                                  static_cast<std::uint32_t>(record.trace.size())});
  end_ += bytes.size();
}

void Journal::sync() {
  const std::lock_guard lock(mutex_);
  if (::fdatasync(fd_) != 0) fail(path_, fmt::format("cannot sync: {}", std::strerror(errno)));
}

std::vector<JournalEntry> Journal::entries() const {
  std::vector<JournalEntry> sorted;
  {
    const std::lock_guard lock(mutex_);
    sorted = entries_;
  }
  std::sort(sorted.begin(), sorted.end(), [](const JournalEntry& a, const JournalEntry& b) { return a.run_id < b.run_id; });
  return sorted;
}

bool Journal::has(std::int64_t run_id) const {
  const std::lock_guard lock(mutex_);
  return run_id >= 0 && static_cast<std::size_t>(run_id) < recorded_.size() && recorded_[static_cast<std::size_t>(run_id)];
}

std::size_t Journal::size() const {
  const std::lock_guard lock(mutex_);
  return entries_.size();
}

RunRecord Journal::read(const JournalEntry& entry) const {
  std::string payload(entry.size, '\0');
  if (!read_at(fd_, entry.offset, payload.data(), entry.size)) fail(path_, "cannot read a record back");
  return deserialise(payload);
}

}  // namespace cisim
