#pragma once
// Reading an LCM event log, whole or damaged: the one reader of the log tools
// (backdrive-replay, backdrive-sysid) and the tests.
//
// The format is LCM's (lcm/eventlog.c): each event is
//   magic 0xEDA1DA01 | eventnum i64 | timestamp µs i64 | channel length i32 |
//   data length i32 | channel bytes | data bytes        (big-endian integers)
// LCM's own reader (lcm_eventlog_read_next_event) skips garbage silently and
// gives up at the first implausible length, so a log with one damaged event
// loses everything after it and nobody learns where. This reader reports every
// damage with its byte offset and carries on at the next event's magic; a
// killed run's truncated last event is reported and the events before it are
// read. It never allocates more than the bytes the file has left.
//
// Not for the real-time thread (it does file I/O and allocates).

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace backdrive::telemetry {

/// The file is missing, unreadable or not an LCM log. what(): "FILE: problem".
class LogError : public std::runtime_error {
 public:
  LogError(const std::string& file, const std::string& problem) : std::runtime_error(file + ": " + problem) {}
};

struct LogEvent {
  std::int64_t offset = 0;        // byte offset of the event's magic in the file
  std::int64_t eventnum = 0;
  std::int64_t timestamp_us = 0;  // the log's timestamp (µs)
  std::string channel;
  std::vector<std::uint8_t> data;
};

/// A stretch of the file that is not a whole event.
struct LogDamage {
  std::int64_t offset = 0;  // where it starts
  std::int64_t bytes = 0;   // how long it is (to the next event's magic, or to the end)
  std::string what;         // "truncated event (...)", "N bytes that are not an event", ...
};

class LogReader {
 public:
  inline static constexpr std::uint32_t kMagic = 0xEDA1DA01U;
  inline static constexpr std::int64_t kHeaderBytes = 28;
  inline static constexpr std::int32_t kMaxChannelLength = 1000;  // LCM's own sanity bound

  /// Opens `path`. Throws LogError when it does not exist, cannot be read, is
  /// empty, or does not begin with an LCM event (not an LCM log).
  explicit LogReader(const std::filesystem::path& path);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// The next whole event; false at the end of the file. Damage on the way is
  /// appended to damage() and skipped.
  bool next(LogEvent& event);
  /// Back to the first event (damage() is cleared).
  void rewind();

  const std::vector<LogDamage>& damage() const noexcept { return damage_; }
  std::int64_t size_bytes() const noexcept { return size_; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  bool read_exact(void* dst, std::int64_t n);
  /// From `from`, find the next magic; records [from, magic) as damage. false at the end.
  bool resync(std::int64_t from, const std::string& why);

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::int64_t size_ = 0;
  std::int64_t pos_ = 0;
  std::vector<LogDamage> damage_;
};

/// Every whole event of a log on `channel` (empty: every channel), in order.
std::vector<LogEvent> read_events(const std::filesystem::path& path, const std::string& channel = {},
                                  std::vector<LogDamage>* damage = nullptr);

}  // namespace backdrive::telemetry
