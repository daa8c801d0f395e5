// The operator's command path: judging lcmt_command messages, and the LCM
// subscription that feeds the loop (backdrive/telemetry/commands.hpp).
#include "backdrive/telemetry/commands.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/telemetry/lcm_messages.hpp"


#include <lcm/lcm.h>

#include <pthread.h>
#include <sys/random.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace backdrive::telemetry {

const char* to_string(Command c) noexcept {
  switch (c) {
    case Command::kNone: return "none";
    case Command::kPause: return "pause";
    case Command::kResume: return "resume";
    case Command::kStop: return "stop";
  }
  return "unknown";
}

const char* to_string(CommandVerdict v) noexcept {
  switch (v) {
    case CommandVerdict::kAccepted: return "accepted";
    case CommandVerdict::kOversized: return "oversized";
    case CommandVerdict::kMalformed: return "malformed";
    case CommandVerdict::kOutOfRange: return "out of range";
    case CommandVerdict::kBadToken: return "bad token";
    case CommandVerdict::kReplayed: return "replayed sequence";
    case CommandVerdict::kRateLimited: return "rate limited";
  }
  return "unknown";
}

namespace {

bool is_token(const std::string& t) {
  if (t.size() != kCommandTokenChars) return false;
  return std::all_of(t.begin(), t.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

/// Equal strings, in a time that depends on the lengths only.
bool equal_constant_time(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff = static_cast<unsigned char>(diff | (static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i])));
  }
  return diff == 0;
}

std::int64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::string make_command_token() {
  unsigned char bytes[kCommandTokenChars / 2];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("cannot draw the command token: getrandom: ") + std::strerror(errno));
    }
    got += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string t;
  for (unsigned char b : bytes) {
    t.push_back(kHex[b >> 4U]);
    t.push_back(kHex[b & 0x0fU]);
  }
  return t;
}

std::string read_command_token_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "token", std::string("cannot read the token file: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string t = ss.str();
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!t.empty() && space(t.back())) t.pop_back();
  std::size_t lead = 0;
  while (lead < t.size() && space(t[lead])) ++lead;
  t.erase(0, lead);
  if (!is_token(t)) {
    throw ConfigError(path, "token", "expected " + std::to_string(kCommandTokenChars) + " lowercase hexadecimal digits");
  }
  return t;
}

std::vector<std::uint8_t> encode_command(Command command, std::int64_t sequence, const std::string& token,
                                         const std::string& issuer, std::int64_t utime_us) {
  if (!is_token(token)) {
    throw std::invalid_argument("command token: expected " + std::to_string(kCommandTokenChars) +
                                " lowercase hexadecimal digits");
  }
  if (issuer.empty() || issuer.size() > kMaxIssuerChars) {
    throw std::invalid_argument("command issuer: expected 1 to " + std::to_string(kMaxIssuerChars) + " characters");
  }
  if (command != Command::kPause && command != Command::kResume && command != Command::kStop) {
    throw std::invalid_argument("command: expected pause, resume or stop");
  }
  backdrive_lcm::lcmt_command m{};
  m.utime = utime_us;
  m.sequence = sequence;
  m.token = token;
  m.command = static_cast<std::int8_t>(command);
  m.issuer = issuer;
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

namespace {
std::int64_t wall_clock_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}
}  // namespace

CommandSender::CommandSender(CommandSenderOptions options) : options_(std::move(options)), sequence_(wall_clock_us()) {
  (void)encode_command(Command::kStop, 1, options_.token, options_.issuer, 0);  // the token and issuer checks
  lcm_t* lcm = lcm_create(options_.lcm_url ? options_.lcm_url->c_str() : nullptr);
  if (lcm == nullptr) {
    throw std::runtime_error("cannot create LCM on URL '" +
                             (options_.lcm_url ? *options_.lcm_url : std::string("(LCM default)")) +
                             "' to send commands");
  }
  lcm_ = lcm;
}

CommandSender::~CommandSender() {
  if (lcm_ != nullptr) lcm_destroy(static_cast<lcm_t*>(lcm_));
}

bool CommandSender::send(Command command) {
  const std::int64_t next = std::max(sequence_ + 1, wall_clock_us());
  const auto bytes = encode_command(command, next, options_.token, options_.issuer, wall_clock_us());
  if (lcm_publish(static_cast<lcm_t*>(lcm_), channel().c_str(), bytes.data(), static_cast<unsigned int>(bytes.size())) != 0) {
    return false;
  }
  sequence_ = next;
  return true;
}

CommandGate::CommandGate(CommandPolicy policy) : policy_(std::move(policy)), tokens_(policy_.burst) {
  if (!is_token(policy_.token)) {
    throw std::invalid_argument("command token: expected " + std::to_string(kCommandTokenChars) +
                                " lowercase hexadecimal digits");
  }
  if (!std::isfinite(policy_.rate_per_s) || policy_.rate_per_s <= 0.0) {
    throw std::invalid_argument("command rate limit: must be finite and > 0 per second");
  }
  if (!std::isfinite(policy_.burst) || policy_.burst < 1.0) {
    throw std::invalid_argument("command burst: must be finite and >= 1");
  }
}

CommandRecord CommandGate::judge(const void* data, std::size_t size, std::int64_t now_ns) {
  CommandRecord r;
  r.size_bytes = static_cast<std::int64_t>(size);
  if (size > kMaxCommandBytes) {
    r.verdict = CommandVerdict::kOversized;
    return r;
  }
  backdrive_lcm::lcmt_command msg;
  // (a string length outside 1..bytes left fails the decode: cmake/lcm_gen_harden.cmake)
  if (!decode_message(static_cast<const std::uint8_t*>(data), size, msg)) {
    r.verdict = CommandVerdict::kMalformed;
    return r;
  }
  r.sequence = msg.sequence;
  const std::size_t n = std::min(msg.issuer.size(), kMaxIssuerChars);
  for (std::size_t i = 0; i < n; ++i) {
    const char c = msg.issuer[i];
    r.issuer[i] = (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  r.issuer[n] = '\0';
  if (msg.command >= static_cast<std::int8_t>(Command::kPause) && msg.command <= static_cast<std::int8_t>(Command::kStop)) {
    r.command = static_cast<Command>(msg.command);
  }
  if (r.command == Command::kNone || msg.issuer.size() > kMaxIssuerChars) {
    r.verdict = CommandVerdict::kOutOfRange;
    return r;
  }
  if (!equal_constant_time(msg.token, policy_.token)) {
    r.verdict = CommandVerdict::kBadToken;
    return r;
  }
  // A stop is taken whatever its sequence and rate: it can only bring the
  // robot to rest, so neither a replayed nor a repeated one does harm, and
  // neither a used-up bucket nor a sequence pushed up by others may hold it back.
  if (r.command == Command::kStop) {
    r.verdict = CommandVerdict::kAccepted;
    last_sequence_ = std::max(last_sequence_, msg.sequence);
    return r;
  }
  if (msg.sequence <= last_sequence_) {
    r.verdict = CommandVerdict::kReplayed;
    return r;
  }
  // Token bucket: rate_per_s sustained, burst at once.
  if (refilled_ns_ >= 0 && now_ns > refilled_ns_) {
    tokens_ = std::min(policy_.burst, tokens_ + policy_.rate_per_s * static_cast<double>(now_ns - refilled_ns_) * 1e-9);
  }
  refilled_ns_ = std::max(refilled_ns_, now_ns);
  if (tokens_ < 1.0) {
    r.verdict = CommandVerdict::kRateLimited;
    return r;
  }
  tokens_ -= 1.0;
  last_sequence_ = msg.sequence;
  r.verdict = CommandVerdict::kAccepted;
  return r;
}

struct CommandListener::Impl {
  CommandListenerOptions options;
  CommandGate gate;
  CommandRing accepted;
  CommandRing rejected;
  std::string channel;
  lcm_t* lcm = nullptr;
  lcm_subscription_t* subscription = nullptr;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> finished{false};
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> rejections_dropped{0};
  std::atomic<std::uint64_t> accepted_dropped{0};

  explicit Impl(CommandListenerOptions o)
      : options(std::move(o)),
        gate(options.policy),
        accepted(options.accepted_capacity),
        rejected(options.rejected_capacity),
        channel(options.channel_prefix + "BD_COMMAND") {
    lcm = lcm_create(options.lcm_url ? options.lcm_url->c_str() : nullptr);
    if (lcm == nullptr) {
      throw std::runtime_error("cannot create LCM on URL '" +
                               (options.lcm_url ? *options.lcm_url : std::string("(LCM default)")) +
                               "' for the command channel");
    }
    subscription = lcm_subscribe(lcm, channel.c_str(), &Impl::on_message, this);
    if (subscription == nullptr) {
      lcm_destroy(lcm);
      throw std::runtime_error("cannot subscribe to " + channel);
    }
  }
  ~Impl() {
    if (lcm != nullptr) {
      if (subscription != nullptr) lcm_unsubscribe(lcm, subscription);
      lcm_destroy(lcm);
    }
  }

  static void on_message(const lcm_recv_buf_t* rbuf, const char*, void* user) {
    auto* self = static_cast<Impl*>(user);
    const CommandRecord r = self->gate.judge(rbuf->data, rbuf->data_size, monotonic_now_ns());
    self->received.fetch_add(1, std::memory_order_relaxed);
    if (r.verdict == CommandVerdict::kAccepted) {
      if (!self->accepted.try_push(r)) self->accepted_dropped.fetch_add(1, std::memory_order_relaxed);
    } else if (!self->rejected.try_push(r)) {
      self->rejections_dropped.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void run() {
    pthread_setname_np(pthread_self(), "bd-commands");
    while (!stop.load(std::memory_order_relaxed)) {
      // 50 ms: stop() returns within that. A provider with nothing more to
      // deliver (file:// at its end) returns an error: the thread is done.
      if (lcm_handle_timeout(lcm, 50) < 0) {
        finished.store(true, std::memory_order_release);
        return;
      }
    }
  }
};

CommandListener::CommandListener(CommandListenerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  impl_->thread = std::thread([this] { impl_->run(); });
}

CommandListener::~CommandListener() { stop(); }

void CommandListener::stop() {
  if (!impl_) return;
  impl_->stop.store(true, std::memory_order_relaxed);
  if (impl_->thread.joinable()) impl_->thread.join();
}

CommandRing& CommandListener::accepted() noexcept { return impl_->accepted; }
CommandRing& CommandListener::rejected() noexcept { return impl_->rejected; }
std::string CommandListener::channel() const { return impl_->channel; }
const std::string& CommandListener::token() const noexcept { return impl_->options.policy.token; }
std::uint64_t CommandListener::received() const noexcept { return impl_->received.load(std::memory_order_relaxed); }
std::uint64_t CommandListener::rejections_dropped() const noexcept {
  return impl_->rejections_dropped.load(std::memory_order_relaxed);
}
std::uint64_t CommandListener::accepted_dropped() const noexcept {
  return impl_->accepted_dropped.load(std::memory_order_relaxed);
}
bool CommandListener::finished() const noexcept { return impl_->finished.load(std::memory_order_acquire); }

}  // namespace backdrive::telemetry
