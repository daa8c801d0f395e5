// The log reader (telemetry/log_reader.hpp): every whole event of a log, in
// order, with LCM's own timestamps; a log cut at any byte reads up to its last
// whole event and reports the cut with its offset; garbage in the middle is
// reported and skipped, and the events after it are read; a file that is not
// an LCM log, an empty file and a missing one are refused with the file's name.
#include "lcm_log.hpp"  // the generated types and lcm::LogFile

#include "backdrive/telemetry/log_reader.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace backdrive::telemetry {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("bd_logreader_" + name + "_" + std::to_string(getpid()));
}

/// A log of `n` events written by LCM's own writer: BD_EVENT messages whose code is their index.
fs::path write_log(const std::string& name, int n) {
  const fs::path p = temp_file(name);
  lcm::LogFile out(p.string(), "w");
  EXPECT_TRUE(out.good());
  for (int i = 0; i < n; ++i) {
    backdrive_lcm::lcmt_event m;
    m.utime = 1000 * i;
    m.time_s = 0.001 * i;
    m.type = 3;
    m.name = "target";
    m.code = i;
    m.text = "event " + std::to_string(i);
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent ev;
    ev.eventnum = i;
    ev.timestamp = 1000 * i;
    ev.channel = i % 2 == 0 ? "BD_EVENT" : "OTHER";
    ev.datalen = static_cast<int32_t>(buf.size());
    ev.data = buf.data();
    EXPECT_EQ(out.writeEvent(&ev), 0);
  }
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void spit(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

TEST(LogReader, ReadsEveryEventInOrderAndDecodes) {
  const fs::path p = write_log("whole", 50);
  LogReader r(p);
  LogEvent ev;
  int n = 0;
  while (r.next(ev)) {
    EXPECT_EQ(ev.eventnum, n);
    EXPECT_EQ(ev.timestamp_us, 1000 * n);
    EXPECT_EQ(ev.channel, n % 2 == 0 ? "BD_EVENT" : "OTHER");
    backdrive_lcm::lcmt_event m;
    ASSERT_TRUE(decode_message(ev.data, m));
    EXPECT_EQ(m.code, n);
    ++n;
  }
  EXPECT_EQ(n, 50);
  EXPECT_TRUE(r.damage().empty());
  EXPECT_EQ(read_events(p, "BD_EVENT").size(), 25U);
  backdrive_lcm::lcmt_robot_state wrong;
  EXPECT_FALSE(decode_message(read_events(p).front().data, wrong)) << "a message of another type must not decode";
  fs::remove(p);
}

TEST(LogReader, ALogCutAtAnyByteReadsToItsLastWholeEvent) {
  const fs::path p = write_log("cut_src", 20);
  const std::string bytes = slurp(p);
  std::vector<std::int64_t> ends;  // byte offset after each event
  {
    LogReader r(p);
    LogEvent ev;
    while (r.next(ev)) ends.push_back(ev.offset + 28 + static_cast<std::int64_t>(ev.channel.size() + ev.data.size()));
  }
  ASSERT_EQ(ends.size(), 20U);
  const fs::path cut = temp_file("cut");
  for (std::size_t len = 28; len < bytes.size(); len += 7) {
    spit(cut, bytes.substr(0, len));
    LogReader r(cut);
    LogEvent ev;
    int n = 0;
    while (r.next(ev)) ++n;
    int whole = 0;
    for (const auto e : ends) whole += e <= static_cast<std::int64_t>(len) ? 1 : 0;
    EXPECT_EQ(n, whole) << "cut at " << len;
    const bool at_boundary = std::find(ends.begin(), ends.end(), static_cast<std::int64_t>(len)) != ends.end();
    if (at_boundary) {
      EXPECT_TRUE(r.damage().empty()) << "cut at " << len;
    } else {
      ASSERT_EQ(r.damage().size(), 1U) << "cut at " << len;
      EXPECT_EQ(r.damage()[0].offset, whole == 0 ? 0 : ends[static_cast<std::size_t>(whole - 1)]);
      EXPECT_NE(r.damage()[0].what.find("truncated"), std::string::npos) << r.damage()[0].what;
    }
  }
  fs::remove(cut);
  fs::remove(p);
}

TEST(LogReader, GarbageInTheMiddleIsReportedAndTheRestIsRead) {
  const fs::path p = write_log("garbage", 10);
  std::string bytes = slurp(p);
  const auto events = read_events(p);
  // Overwrite the 4th event's header lengths with nonsense, and insert junk before the 8th.
  const auto at4 = static_cast<std::size_t>(events[4].offset);
  for (std::size_t i = 20; i < 28; ++i) bytes[at4 + i] = '\x7f';
  const auto at8 = static_cast<std::size_t>(events[8].offset);
  bytes.insert(at8, "not an event at all");
  const fs::path bad = temp_file("garbage_bad");
  spit(bad, bytes);
  std::vector<LogDamage> damage;
  const auto read = read_events(bad, {}, &damage);
  ASSERT_EQ(read.size(), 9U);  // event 4 is lost, every other one is read
  EXPECT_EQ(read[4].eventnum, 5);
  ASSERT_EQ(damage.size(), 2U);
  EXPECT_EQ(damage[0].offset, events[4].offset);
  EXPECT_EQ(damage[1].offset, events[8].offset);
  EXPECT_EQ(damage[1].bytes, 19);
  fs::remove(bad);
  fs::remove(p);
}

TEST(LogReader, RefusesWhatIsNotALogWithTheFileName) {
  const fs::path missing = temp_file("missing");
  try {
    LogReader r(missing);
    FAIL() << "a missing file must be refused";
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
  const fs::path text = temp_file("text");
  spit(text, "robot:\n  name: manus\n  type: five_bar\n  urdf: manus.urdf\n");
  EXPECT_THROW(LogReader{text}, LogError);
  const fs::path empty = temp_file("empty");
  spit(empty, "");
  EXPECT_THROW(LogReader{empty}, LogError);
  EXPECT_THROW(LogReader{fs::temp_directory_path()}, LogError);
  fs::remove(text);
  fs::remove(empty);
}

// cmake/lcm_gen_harden.cmake: the generated decoders refuse a string length
// outside 1..bytes left and an array count outside 0..bytes left, the two
// fields LCM 1.3 takes on trust (INT32_MIN: a signed overflow in `length - 1`).
TEST(LcmDecoders, RefuseStringLengthsAndArrayCountsTheBytesCannotHold) {
  backdrive_lcm::lcmt_event ev{};
  ev.type = 5;
  ev.text = "fault";
  std::vector<std::uint8_t> b(static_cast<std::size_t>(ev.getEncodedSize()));
  ASSERT_GT(ev.encode(b.data(), 0, static_cast<int>(b.size())), 0);
  backdrive_lcm::lcmt_event back{};
  ASSERT_TRUE(decode_message(b, back));
  EXPECT_EQ(back.text, "fault");
  // The text's length field: the 4 bytes before "fault\0".
  const auto at = static_cast<std::size_t>(std::search(b.begin(), b.end(), ev.text.begin(), ev.text.end()) - b.begin()) - 4;
  for (std::uint32_t len : {0x80000000U, 0xFFFFFFFFU, 0U, 0x7FFFFFFFU}) {
    auto bad = b;
    bad[at] = static_cast<std::uint8_t>(len >> 24U);
    bad[at + 1] = static_cast<std::uint8_t>(len >> 16U);
    bad[at + 2] = static_cast<std::uint8_t>(len >> 8U);
    bad[at + 3] = static_cast<std::uint8_t>(len);
    EXPECT_FALSE(decode_message(bad, back)) << std::hex << len;
  }
  // An array count: lcmt_robot_state's num_joints (int8) at -1 and 127 with no bytes behind it.
  backdrive_lcm::lcmt_robot_state st{};
  st.num_joints = 2;
  st.q = st.qd = st.tau_commanded = st.tau_controller = st.tau_measured = {0.0, 0.0};
  std::vector<std::uint8_t> sb(static_cast<std::size_t>(st.getEncodedSize()));
  ASSERT_GT(st.encode(sb.data(), 0, static_cast<int>(sb.size())), 0);
  backdrive_lcm::lcmt_robot_state st_back{};
  ASSERT_TRUE(decode_message(sb, st_back));
  const std::size_t count_at = 8 + 8 + 8 + 8 + 8;  // fingerprint, utime, tick, time_s, period_s
  ASSERT_EQ(sb[count_at], 2U);
  for (std::uint8_t n : {std::uint8_t{0xFF}, std::uint8_t{0x7F}}) {
    std::vector<std::uint8_t> bad(sb.begin(), sb.begin() + static_cast<std::ptrdiff_t>(count_at + 2));
    bad[count_at] = n;
    EXPECT_FALSE(decode_message(bad, st_back)) << int{n};
  }
  const std::string gen = slurp(std::filesystem::path(BACKDRIVE_BINARY_DIR) / "lcmtypes/include/backdrive_lcm/lcmt_config.hpp");
  EXPECT_NE(gen.find("backdrive: lcm_gen_harden"), std::string::npos) << "the generated headers are not patched";
}

}  // namespace
}  // namespace backdrive::telemetry
