#pragma once
// The telemetry thread: drains the real-time thread's ring, encodes each record
// as an LCM message (backdrive_lcm::lcmt_*), publishes it on the LCM bus and
// writes it to an LCM event log. LCM stays out of this header (pimpl), so an
// application that includes it needs no LCM headers.
//
// Channels: PREFIX + BD_STATE (every tick), BD_LOOP_STATS (1 Hz), BD_EVENT,
// BD_GAME (a therapy game's result), BD_CONFIG (once, first in the log).
// Log timestamps are the records' utime: simulated time in --fast mode (so the
// log is byte-identical for the same config and seed), wall clock otherwise.

#include "backdrive/telemetry/record.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::telemetry {

struct PublisherOptions {
  /// LCM provider URL; std::nullopt: LCM's own default (lcm_create(NULL)).
  std::optional<std::string> lcm_url;
  /// false: no bus at all, only the log (if any).
  bool publish_to_bus = true;
  /// LCM event log to write ("" = none). Opened (and truncated) by the constructor.
  std::string log_path;
  std::string channel_prefix;
  std::size_t ring_capacity = 8192;
};

struct ConfigMessage {
  std::int64_t utime = 0;
  std::string version;
  std::string config_file;
  std::string config_text;
  std::string options_json;
  /// Every other file the robot file reads (robots::RobotInfo::files), relative
  /// to its folder, and their texts: with config_text, a log rebuilds the robot.
  std::vector<std::string> file_names;
  std::vector<std::string> file_texts;
};

class Publisher {
 public:
  /// Creates the LCM instance and opens the log. Throws std::runtime_error with
  /// a message naming the URL or the file when either fails.
  explicit Publisher(PublisherOptions options);
  ~Publisher();  // stop(): drains, flushes and closes
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// The ring the real-time thread pushes into (single producer).
  TelemetryRing& ring() noexcept;

  /// Publish and log the configuration now (call before start(), so it is first).
  void publish_config(const ConfigMessage& config);

  /// Encode, publish and log one record on the caller's thread, now (for
  /// programs that publish without the thread: benchmarks, replays). Only while
  /// the thread is not running; throws std::logic_error otherwise.
  void publish_now(const Record& record);

  /// Start the telemetry thread ("bd-telemetry").
  void start();
  /// Drain what is left in the ring, flush the log, join the thread. Idempotent.
  void stop();

  std::string channel(const char* base) const;
  /// A bus or a log to send to (without either, records are taken and dropped unencoded).
  bool has_sink() const noexcept;
  std::uint64_t messages_published() const noexcept;  // encoded and sent/logged
  std::uint64_t log_errors() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace backdrive::telemetry
