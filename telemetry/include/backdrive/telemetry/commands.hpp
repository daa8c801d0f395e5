#pragma once
// The operator's command path (docs/telemetry.md, "Commands"): an opt-in LCM
// channel (PREFIX + BD_COMMAND, message backdrive_lcm::lcmt_command) on which a
// therapist's panel may ask a running loop to pause, resume or stop. Nothing
// on it sets a gain or a torque, and a stop is the safety supervisor's safe
// mode (kFaultOperatorStop): a command can take the robot towards rest, never
// remove a limit.
//
// LCM has no authentication, so every message is judged before it reaches the
// loop (CommandGate): at most kMaxCommandBytes, a whole lcmt_command, a
// command in 1..3, the session's token (compared in constant time), and for
// pause and resume a sequence above the last accepted one (no replay) and a
// token-bucket rate limit. A stop with the token is always taken: it can only
// bring the robot to rest, so a repeat does no harm, and neither a used-up
// bucket nor a sequence pushed up by another sender may hold it back.
// Every verdict goes to the loop through one of two lock-free rings and the
// loop logs each one as a BD_EVENT "command": accepted commands through a ring
// of their own that only the token's holder can fill (and only at the rate
// limit), so a flood of bad messages cannot delay or drop a stop; rejections
// through a second ring, drained a few per tick, and those that find it full
// are counted (CommandListener::rejections_dropped()).
//
// CommandListener owns the LCM subscription on a thread of its own
// ("bd-commands"); LCM stays out of this header.

#include "backdrive/telemetry/spsc_ring.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::telemetry {

inline constexpr std::size_t kMaxCommandBytes = 256;
inline constexpr std::size_t kCommandTokenChars = 32;
inline constexpr std::size_t kMaxIssuerChars = 32;

/// lcmt_command.command
enum class Command : std::int8_t { kNone = 0, kPause = 1, kResume = 2, kStop = 3 };
const char* to_string(Command c) noexcept;

enum class CommandVerdict : std::int8_t {
  kAccepted = 0,
  kOversized = 1,    // more than kMaxCommandBytes
  kMalformed = 2,    // not a whole lcmt_command
  kOutOfRange = 3,   // command outside 1..3, an issuer longer than kMaxIssuerChars
  kBadToken = 4,     // not this session's token
  kReplayed = 5,     // pause or resume: sequence not above the last accepted one
  kRateLimited = 6,  // pause or resume: faster than the rate limit
};
const char* to_string(CommandVerdict v) noexcept;

/// One judged message, as the loop receives it. Trivially copyable.
struct CommandRecord {
  Command command = Command::kNone;  // as sent (kNone when it did not decode)
  CommandVerdict verdict = CommandVerdict::kMalformed;
  std::int64_t sequence = 0;
  std::int64_t size_bytes = 0;
  char issuer[kMaxIssuerChars + 1] = {};  // printable ASCII only, others become '?'
};

using CommandRing = SpscRing<CommandRecord>;

struct CommandPolicy {
  std::string token;                // the session token (kCommandTokenChars hex digits)
  double rate_per_s = 5.0;          // sustained commands per second
  double burst = 5.0;               // commands at once after a quiet period
};

/// 128 random bits from the kernel (getrandom), as kCommandTokenChars lowercase
/// hex digits. Throws std::runtime_error when the kernel gives none.
std::string make_command_token();

/// The session token kept in `path` (its text, surrounding white space left
/// out): what backdrive-run --command-token-file and backdrive-view
/// --command-token-file read. Throws ConfigError(path, "token", ...) when the
/// file cannot be read or does not hold kCommandTokenChars lowercase hex digits.
std::string read_command_token_file(const std::string& path);

/// One lcmt_command, encoded: what a panel or a script publishes on
/// PREFIX+BD_COMMAND. Throws std::invalid_argument for a token that is not
/// kCommandTokenChars hex digits, an issuer that is empty or longer than
/// kMaxIssuerChars, or a command outside pause, resume, stop.
std::vector<std::uint8_t> encode_command(Command command, std::int64_t sequence, const std::string& token,
                                         const std::string& issuer, std::int64_t utime_us);

struct CommandSenderOptions {
  std::optional<std::string> lcm_url;  // std::nullopt: LCM's default
  std::string channel_prefix;
  std::string token;                   // the session token backdrive-run printed
  std::string issuer = "operator";     // for the run's log
};

/// Publishes commands on PREFIX+BD_COMMAND with rising sequences: the first is
/// the wall clock in microseconds when the sender was made, so a sender started
/// again (the view restarted) is still above what the run took before.
class CommandSender {
 public:
  /// Throws std::invalid_argument for a bad token or issuer, std::runtime_error
  /// naming the URL when LCM cannot be created on it.
  explicit CommandSender(CommandSenderOptions options);
  ~CommandSender();
  CommandSender(const CommandSender&) = delete;
  CommandSender& operator=(const CommandSender&) = delete;

  /// Encode and publish; false when LCM did not take it (the message is not sent).
  bool send(Command command);
  std::int64_t last_sequence() const noexcept { return sequence_; }
  std::string channel() const { return options_.channel_prefix + "BD_COMMAND"; }

 private:
  CommandSenderOptions options_;
  std::int64_t sequence_;
  void* lcm_ = nullptr;  // lcm_t, kept out of this header
};

/// Judges messages: the checks in the order above. Not thread-safe (one
/// listener thread calls it). `now_ns` is CLOCK_MONOTONIC.
class CommandGate {
 public:
  /// Throws std::invalid_argument for a token that is not kCommandTokenChars
  /// hex digits or a rate or burst that is not finite and > 0.
  explicit CommandGate(CommandPolicy policy);
  CommandRecord judge(const void* data, std::size_t size, std::int64_t now_ns);
  std::int64_t last_sequence() const noexcept { return last_sequence_; }

 private:
  CommandPolicy policy_;
  std::int64_t last_sequence_ = 0;
  double tokens_;
  std::int64_t refilled_ns_ = -1;
};

struct CommandListenerOptions {
  std::optional<std::string> lcm_url;  // std::nullopt: LCM's default
  std::string channel_prefix;
  CommandPolicy policy;
  std::size_t accepted_capacity = 16;
  std::size_t rejected_capacity = 64;
};

/// Subscribes PREFIX + BD_COMMAND and judges every message into accepted() or rejected().
class CommandListener {
 public:
  /// Creates the LCM instance (throws std::runtime_error naming the URL when it
  /// cannot) and starts the thread.
  explicit CommandListener(CommandListenerOptions options);
  ~CommandListener();  // stops and joins
  CommandListener(const CommandListener&) = delete;
  CommandListener& operator=(const CommandListener&) = delete;

  CommandRing& accepted() noexcept;  // the loop's end (single consumer)
  CommandRing& rejected() noexcept;  // the loop's end (single consumer)
  std::string channel() const;
  const std::string& token() const noexcept;
  std::uint64_t received() const noexcept;            // messages judged
  std::uint64_t rejections_dropped() const noexcept;  // rejections that found their ring full (not logged)
  std::uint64_t accepted_dropped() const noexcept;    // accepted commands that found theirs full (0 unless the loop stalls)
  /// True once the provider has nothing more to deliver (a file:// provider at its end).
  bool finished() const noexcept;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace backdrive::telemetry
