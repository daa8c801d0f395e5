#include "backdrive/telemetry/log_reader.hpp"

#include <cerrno>
#include <algorithm>
#include <cstring>
#include <system_error>

namespace backdrive::telemetry {

namespace {
std::uint32_t be32(const unsigned char* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
}
std::int64_t be64(const unsigned char* p) {
  const std::uint64_t hi = be32(p);
  const std::uint64_t lo = be32(p + 4);
  return static_cast<std::int64_t>((hi << 32) | lo);
}
}  // namespace

LogReader::LogReader(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) throw LogError(path_.string(), "does not exist");
  if (!std::filesystem::is_regular_file(path_, ec)) throw LogError(path_.string(), "is not a regular file");
  file_ = std::fopen(path_.c_str(), "rb");
  if (file_ == nullptr) throw LogError(path_.string(), std::string("cannot be read: ") + std::strerror(errno));
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);  // events are small: read the file in 1 MiB blocks
  size_ = static_cast<std::int64_t>(std::filesystem::file_size(path_, ec));
  if (ec) size_ = 0;
  unsigned char head[4] = {0, 0, 0, 0};
  const bool magic_first = size_ >= kHeaderBytes && std::fread(head, 1, 4, file_) == 4 && be32(head) == kMagic;
  if (!magic_first) {
    std::fclose(file_);
    file_ = nullptr;
    throw LogError(path_.string(), size_ == 0 ? "is empty (not an LCM log)"
                                              : "is not an LCM log (it does not begin with an LCM event)");
  }
  rewind();
}

LogReader::~LogReader() {
  if (file_ != nullptr) std::fclose(file_);
}

void LogReader::rewind() {
  std::fseek(file_, 0, SEEK_SET);
  pos_ = 0;
  damage_.clear();
}

bool LogReader::read_exact(void* dst, std::int64_t n) {
  if (n == 0) return true;
  const std::size_t got = std::fread(dst, 1, static_cast<std::size_t>(n), file_);
  pos_ += static_cast<std::int64_t>(got);
  return static_cast<std::int64_t>(got) == n;
}

bool LogReader::resync(std::int64_t from, const std::string& why) {
  // Scan byte by byte from `from` for the magic (as LCM's reader does), then
  // record what was skipped.
  std::fseek(file_, static_cast<long>(from), SEEK_SET);
  pos_ = from;
  std::uint32_t window = 0;
  std::int64_t read = 0;
  int c = 0;
  while ((c = std::fgetc(file_)) != EOF) {
    ++pos_;
    ++read;
    window = (window << 8) | static_cast<std::uint32_t>(c);
    if (read >= 4 && window == kMagic) {
      const std::int64_t magic_at = pos_ - 4;
      damage_.push_back({from, magic_at - from, why});
      std::fseek(file_, static_cast<long>(magic_at), SEEK_SET);
      pos_ = magic_at;
      return true;
    }
  }
  damage_.push_back({from, size_ - from, why});
  return false;
}

bool LogReader::next(LogEvent& ev) {
  while (pos_ < size_) {
    const std::int64_t at = pos_;
    const std::int64_t left = size_ - at;
    unsigned char h[kHeaderBytes];
    if (left < kHeaderBytes) {
      // A killed run's last event: its header cut short (the magic, or a start of it, is there).
      std::fseek(file_, static_cast<long>(at), SEEK_SET);
      const std::int64_t n = std::min<std::int64_t>(left, 4);
      const unsigned char magic[4] = {0xED, 0xA1, 0xDA, 0x01};
      const bool is_event = read_exact(h, n) && std::memcmp(h, magic, static_cast<std::size_t>(n)) == 0;
      damage_.push_back({at, left,
                         is_event ? "truncated event: " + std::to_string(left) + " bytes of its 28-byte header"
                                  : std::to_string(left) + " bytes at the end that are not an event"});
      pos_ = size_;
      return false;
    }
    if (!read_exact(h, kHeaderBytes)) return false;
    if (be32(h) != kMagic) {
      if (!resync(at, "bytes that are not an event (no LCM magic)")) return false;
      continue;
    }
    const std::int64_t eventnum = be64(h + 4);
    const std::int64_t timestamp = be64(h + 12);
    const auto channel_len = static_cast<std::int32_t>(be32(h + 20));
    const auto data_len = static_cast<std::int32_t>(be32(h + 24));
    if (channel_len <= 0 || channel_len >= kMaxChannelLength || data_len < 0) {
      if (!resync(at + 1, "damaged event header (channel length " + std::to_string(channel_len) +
                              ", data length " + std::to_string(data_len) + ")")) {
        return false;
      }
      damage_.back().offset = at;
      damage_.back().bytes += 1;
      continue;
    }
    const std::int64_t body = static_cast<std::int64_t>(channel_len) + data_len;
    if (body > size_ - pos_) {
      // The bytes that follow cannot hold it: a killed run's last event, or a
      // damaged length. Look for a later event before calling it the end.
      const std::int64_t have = size_ - pos_;
      if (!resync(at + 1, "truncated event: needs " + std::to_string(kHeaderBytes + body) + " bytes, " +
                              std::to_string(kHeaderBytes + have) + " left in the file")) {
        damage_.back().offset = at;
        damage_.back().bytes = size_ - at;
        return false;
      }
      damage_.back().offset = at;
      damage_.back().bytes += 1;
      continue;
    }
    ev.channel.resize(static_cast<std::size_t>(channel_len));
    ev.data.resize(static_cast<std::size_t>(data_len));
    if (!read_exact(ev.channel.data(), channel_len) || !read_exact(ev.data.data(), data_len)) return false;
    bool printable = true;
    for (const char ch : ev.channel) printable = printable && ch >= 0x20 && ch < 0x7f;
    if (!printable) {
      if (!resync(at + 1, "damaged event (channel name not printable)")) return false;
      damage_.back().offset = at;
      damage_.back().bytes += 1;
      continue;
    }
    ev.offset = at;
    ev.eventnum = eventnum;
    ev.timestamp_us = timestamp;
    return true;
  }
  return false;
}

std::vector<LogEvent> read_events(const std::filesystem::path& path, const std::string& channel,
                                  std::vector<LogDamage>* damage) {
  LogReader reader(path);
  std::vector<LogEvent> out;
  LogEvent ev;
  while (reader.next(ev)) {
    if (channel.empty() || ev.channel == channel) out.push_back(ev);
  }
  if (damage != nullptr) *damage = reader.damage();
  return out;
}

}  // namespace backdrive::telemetry
