// The operator's command channel: the gate's verdicts on every kind of bad
// message, the rate limit, and the listener on a real LCM provider (file://,
// a log of messages played as if they came from the bus).
#include "backdrive/telemetry/commands.hpp"

#include "backdrive/config/error.hpp"

#include "lcm_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace backdrive::telemetry {
namespace {

const std::string kToken = "0123456789abcdef0123456789abcdef";

std::vector<std::uint8_t> encode(std::int64_t sequence, std::int8_t command, const std::string& token = kToken,
                                 const std::string& issuer = "panel") {
  backdrive_lcm::lcmt_command m;
  m.utime = 1;
  m.sequence = sequence;
  m.token = token;
  m.command = command;
  m.issuer = issuer;
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return b;
}

CommandPolicy policy() {
  CommandPolicy p;
  p.token = kToken;
  return p;
}

TEST(CommandGate, AValidCommandIsAcceptedWithWhatItCarries) {
  CommandGate g(policy());
  const auto b = encode(7, 3);
  const CommandRecord r = g.judge(b.data(), b.size(), 0);
  EXPECT_EQ(r.verdict, CommandVerdict::kAccepted);
  EXPECT_EQ(r.command, Command::kStop);
  EXPECT_EQ(r.sequence, 7);
  EXPECT_STREQ(r.issuer, "panel");
  EXPECT_EQ(r.size_bytes, static_cast<std::int64_t>(b.size()));
  EXPECT_EQ(g.last_sequence(), 7);
}

TEST(CommandGate, EveryKindOfBadMessageIsRefusedWithItsReason) {
  CommandGate g(policy());
  // oversized: refused before it is decoded
  std::vector<std::uint8_t> big(kMaxCommandBytes + 1, 0);
  EXPECT_EQ(g.judge(big.data(), big.size(), 0).verdict, CommandVerdict::kOversized);
  const auto huge_issuer = encode(1, 3, kToken, std::string(300, 'x'));
  EXPECT_EQ(g.judge(huge_issuer.data(), huge_issuer.size(), 0).verdict, CommandVerdict::kOversized);
  // malformed: empty, garbage, truncated, one byte too many, another message type
  EXPECT_EQ(g.judge(nullptr, 0, 0).verdict, CommandVerdict::kMalformed);
  const std::vector<std::uint8_t> garbage(40, 0xab);
  EXPECT_EQ(g.judge(garbage.data(), garbage.size(), 0).verdict, CommandVerdict::kMalformed);
  auto b = encode(1, 3);
  for (std::size_t cut = 1; cut < b.size(); ++cut) {
    ASSERT_EQ(g.judge(b.data(), cut, 0).verdict, CommandVerdict::kMalformed) << "cut at " << cut;
  }
  auto longer = b;
  longer.push_back(0);
  EXPECT_EQ(g.judge(longer.data(), longer.size(), 0).verdict, CommandVerdict::kMalformed);
  backdrive_lcm::lcmt_event other;
  other.name = "stop";
  other.text = "stop";
  std::vector<std::uint8_t> ob(static_cast<std::size_t>(other.getEncodedSize()));
  other.encode(ob.data(), 0, static_cast<int>(ob.size()));
  EXPECT_EQ(g.judge(ob.data(), ob.size(), 0).verdict, CommandVerdict::kMalformed);  // the fingerprint differs
  // out of range: the command, the issuer's length
  for (const std::int8_t c : {std::int8_t{0}, std::int8_t{4}, std::int8_t{-1}, std::int8_t{127}}) {
    const auto o = encode(1, c);
    const CommandRecord r = g.judge(o.data(), o.size(), 0);
    EXPECT_EQ(r.verdict, CommandVerdict::kOutOfRange) << int{c};
    EXPECT_EQ(r.command, Command::kNone);
  }
  const auto long_issuer = encode(1, 3, kToken, std::string(kMaxIssuerChars + 1, 'x'));
  EXPECT_EQ(g.judge(long_issuer.data(), long_issuer.size(), 0).verdict, CommandVerdict::kOutOfRange);
  // the token: another one, a prefix, empty, upper case
  for (const std::string& t : {std::string("ffffffffffffffffffffffffffffffff"), kToken.substr(0, 31), std::string(),
                              std::string("0123456789ABCDEF0123456789ABCDEF")}) {
    const auto o = encode(1, 3, t);
    EXPECT_EQ(g.judge(o.data(), o.size(), 0).verdict, CommandVerdict::kBadToken) << t;
  }
  // nothing so far was accepted
  EXPECT_EQ(g.last_sequence(), 0);
  // LCM 1.3's decoder throws on a string length of 0 or below: refused, not a crash
  for (const std::int32_t len : {0, -1, -1000, std::numeric_limits<std::int32_t>::min()}) {
    auto bad = encode(1, 3);
    const std::size_t at = 8 + 8 + 8;  // fingerprint, utime, sequence: the token's length
    for (int i = 0; i < 4; ++i) bad[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(len) >> (24 - 8 * i));
    EXPECT_EQ(g.judge(bad.data(), bad.size(), 0).verdict, CommandVerdict::kMalformed) << len;
  }
  // replay: the same sequence twice, an older one
  const auto first = encode(5, 1);
  EXPECT_EQ(g.judge(first.data(), first.size(), 0).verdict, CommandVerdict::kAccepted);
  EXPECT_EQ(g.judge(first.data(), first.size(), 0).verdict, CommandVerdict::kReplayed);
  const auto older = encode(4, 2);
  EXPECT_EQ(g.judge(older.data(), older.size(), 0).verdict, CommandVerdict::kReplayed);
  const auto negative = encode(-1, 2);
  EXPECT_EQ(g.judge(negative.data(), negative.size(), 0).verdict, CommandVerdict::kReplayed);
  // a stop is taken whatever its sequence (a repeat does no harm) ...
  const auto old_stop = encode(1, 3);
  EXPECT_EQ(g.judge(old_stop.data(), old_stop.size(), 0).verdict, CommandVerdict::kAccepted);
  EXPECT_EQ(g.last_sequence(), 5);
  // ... and a sender who pushed the sequence up cannot hold back the panel's stop
  const auto pushed = encode(std::numeric_limits<std::int64_t>::max(), 1);
  EXPECT_EQ(g.judge(pushed.data(), pushed.size(), 0).verdict, CommandVerdict::kAccepted);
  const auto panel_pause = encode(6, 1);
  EXPECT_EQ(g.judge(panel_pause.data(), panel_pause.size(), 0).verdict, CommandVerdict::kReplayed);
  const auto panel_stop = encode(6, 3);
  EXPECT_EQ(g.judge(panel_stop.data(), panel_stop.size(), 0).verdict, CommandVerdict::kAccepted);
}

TEST(CommandGate, NonPrintableIssuerCharactersAreMasked) {
  CommandGate g(policy());
  const auto b = encode(1, 1, kToken, std::string("a\nb\x01\xff", 5));
  const CommandRecord r = g.judge(b.data(), b.size(), 0);
  EXPECT_EQ(r.verdict, CommandVerdict::kAccepted);
  EXPECT_STREQ(r.issuer, "a?b??");
}

TEST(CommandGate, TheRateLimitAllowsTheBurstThenTheRate) {
  CommandPolicy p = policy();
  p.rate_per_s = 2.0;
  p.burst = 3.0;
  CommandGate g(p);
  std::int64_t seq = 0;
  auto send = [&](std::int64_t t_ns) {
    const auto b = encode(++seq, 1);
    return g.judge(b.data(), b.size(), t_ns).verdict;
  };
  for (int i = 0; i < 3; ++i) EXPECT_EQ(send(0), CommandVerdict::kAccepted) << i;
  EXPECT_EQ(send(0), CommandVerdict::kRateLimited);
  EXPECT_EQ(send(400'000'000), CommandVerdict::kRateLimited);  // 0.8 of a command refilled
  EXPECT_EQ(send(500'000'000), CommandVerdict::kAccepted);     // 1.0
  EXPECT_EQ(send(500'000'000), CommandVerdict::kRateLimited);
  EXPECT_EQ(send(10'000'000'000), CommandVerdict::kAccepted);  // a quiet 9.5 s refills to the burst, not beyond
  EXPECT_EQ(send(10'000'000'000), CommandVerdict::kAccepted);
  EXPECT_EQ(send(10'000'000'000), CommandVerdict::kAccepted);
  EXPECT_EQ(send(10'000'000'000), CommandVerdict::kRateLimited);
  // a rate-limited command does not use its sequence: resending it later works
  const auto again = encode(seq, 1);
  EXPECT_EQ(g.judge(again.data(), again.size(), 11'000'000'000).verdict, CommandVerdict::kAccepted);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(send(11'000'000'000), i < 1 ? CommandVerdict::kAccepted : CommandVerdict::kRateLimited);
  const auto stop = encode(++seq, 3);  // the bucket is empty: a stop is still taken
  EXPECT_EQ(g.judge(stop.data(), stop.size(), 11'000'000'000).verdict, CommandVerdict::kAccepted);
}

TEST(CommandGate, RefusesABadPolicy) {
  CommandPolicy p = policy();
  p.token = "short";
  EXPECT_THROW(CommandGate{p}, std::invalid_argument);
  p = policy();
  p.rate_per_s = 0.0;
  EXPECT_THROW(CommandGate{p}, std::invalid_argument);
  p = policy();
  p.burst = std::nan("");
  EXPECT_THROW(CommandGate{p}, std::invalid_argument);
}

TEST(CommandToken, IsRandomHexOfTheRightLength) {
  const std::string a = make_command_token();
  const std::string b = make_command_token();
  EXPECT_EQ(a.size(), kCommandTokenChars);
  EXPECT_NE(a, b);
  CommandPolicy p;
  p.token = a;
  EXPECT_NO_THROW(CommandGate{p});
}

// The listener on LCM's file:// provider: a log of BD_COMMAND messages (and one
// on another channel) is delivered as from a bus; the accepted go to one ring,
// the refused to the other, in order.
TEST(CommandEncoding, WhatASenderEncodesTheGateTakesAndBadFieldsAreRefusedBeforeSending) {
  CommandGate gate(policy());
  const auto b = encode_command(Command::kStop, 7, kToken, "backdrive-view", 123);
  const auto r = gate.judge(b.data(), b.size(), 0);
  EXPECT_EQ(r.verdict, CommandVerdict::kAccepted);
  EXPECT_EQ(r.command, Command::kStop);
  EXPECT_EQ(r.sequence, 7);
  EXPECT_STREQ(r.issuer, "backdrive-view");
  EXPECT_LE(b.size(), kMaxCommandBytes);
  EXPECT_THROW((void)encode_command(Command::kStop, 1, "not-a-token", "x", 0), std::invalid_argument);
  EXPECT_THROW((void)encode_command(Command::kStop, 1, kToken, "", 0), std::invalid_argument);
  EXPECT_THROW((void)encode_command(Command::kStop, 1, kToken, std::string(kMaxIssuerChars + 1, 'x'), 0),
               std::invalid_argument);
  EXPECT_THROW((void)encode_command(Command::kNone, 1, kToken, "x", 0), std::invalid_argument);
  CommandSenderOptions so;
  so.lcm_url = "memq://";
  so.token = "0123";
  EXPECT_THROW(CommandSender{so}, std::invalid_argument);
}

TEST(CommandEncoding, ASendersSequencesRiseFromTheWallClock) {
  CommandSenderOptions so;
  so.lcm_url = "memq://";
  so.token = kToken;
  CommandSender a(so);
  const std::int64_t before = a.last_sequence();
  EXPECT_GT(before, 1'600'000'000'000'000);  // microseconds since 1970, after 2020
  ASSERT_TRUE(a.send(Command::kPause));
  ASSERT_TRUE(a.send(Command::kResume));
  EXPECT_GT(a.last_sequence(), before);
  CommandSender b(so);  // a view started again: still above what the first one sent
  ASSERT_TRUE(b.send(Command::kPause));
  EXPECT_GT(b.last_sequence(), a.last_sequence() - 1);
  EXPECT_EQ(a.channel(), "BD_COMMAND");
}

TEST(CommandEncoding, TheTokenFileIsReadTrimmedAndCheckedNamingTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("bd_token_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto good = dir / "good", bad = dir / "bad";
  { std::ofstream(good) << "  " << kToken << "\r\n"; }
  { std::ofstream(bad) << kToken.substr(0, 31) << "X\n"; }
  EXPECT_EQ(read_command_token_file(good.string()), kToken);
  for (const auto& f : {bad, dir / "absent"}) {
    try {
      (void)read_command_token_file(f.string());
      ADD_FAILURE() << f;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(f.string() + ": token"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(CommandListener, JudgesWhatTheBusDeliversIntoTwoRings) {
  const auto path = std::filesystem::temp_directory_path() / ("bd_commands_" + std::to_string(getpid()) + ".lcm");
  {
    lcm::LogFile log(path.string(), "w");
    ASSERT_TRUE(log.good());
    std::int64_t n = 0;
    auto put = [&](const std::string& channel, const std::vector<std::uint8_t>& b) {
      lcm::LogEvent e{};
      e.eventnum = n;
      e.timestamp = 1000 * ++n;
      e.channel = channel;
      e.datalen = static_cast<std::int32_t>(b.size());
      e.data = const_cast<std::uint8_t*>(b.data());
      ASSERT_EQ(log.writeEvent(&e), 0);
    };
    put("X_BD_COMMAND", encode(1, 1));
    put("X_BD_COMMAND", encode(2, 1, "ffffffffffffffffffffffffffffffff"));
    put("X_BD_COMMAND", std::vector<std::uint8_t>(17, 0x55));
    put("BD_COMMAND", encode(3, 3));  // another prefix: not subscribed
    put("X_BD_COMMAND", encode(2, 2));
    put("X_BD_COMMAND", encode(1, 2));  // replayed (a resume; a stop would be taken)
    put("X_BD_COMMAND", encode(9, 3));
  }
  CommandListenerOptions o;
  o.lcm_url = "file://" + path.string() + "?speed=0";
  o.channel_prefix = "X_";
  o.policy = policy();
  CommandListener l(o);
  EXPECT_EQ(l.channel(), "X_BD_COMMAND");
  for (int i = 0; i < 200 && !l.finished(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(l.finished());
  l.stop();
  EXPECT_EQ(l.received(), 6U);
  std::vector<CommandRecord> acc, rej;
  CommandRecord r;
  while (l.accepted().try_pop(r)) acc.push_back(r);
  while (l.rejected().try_pop(r)) rej.push_back(r);
  ASSERT_EQ(acc.size(), 3U);
  EXPECT_EQ(acc[0].command, Command::kPause);
  EXPECT_EQ(acc[1].command, Command::kResume);
  EXPECT_EQ(acc[1].sequence, 2);
  EXPECT_EQ(acc[2].command, Command::kStop);
  EXPECT_EQ(acc[2].sequence, 9);
  ASSERT_EQ(rej.size(), 3U);
  EXPECT_EQ(rej[0].verdict, CommandVerdict::kBadToken);
  EXPECT_EQ(rej[1].verdict, CommandVerdict::kMalformed);
  EXPECT_EQ(rej[2].verdict, CommandVerdict::kReplayed);
  EXPECT_EQ(l.rejections_dropped(), 0U);
  std::filesystem::remove(path);
}

// A flood of refusals fills their ring and is counted; the accepted stop that
// follows still gets through on its own ring.
TEST(CommandListener, AFloodOfBadMessagesCannotCrowdOutAStop) {
  const auto path = std::filesystem::temp_directory_path() / ("bd_flood_" + std::to_string(getpid()) + ".lcm");
  {
    lcm::LogFile log(path.string(), "w");
    const auto bad = encode(1, 3, "ffffffffffffffffffffffffffffffff");
    const auto stop = encode(1, 3);
    for (int i = 0; i <= 200; ++i) {
      const auto& b = i == 200 ? stop : bad;
      lcm::LogEvent e{};
      e.eventnum = i;
      e.timestamp = i;
      e.channel = "BD_COMMAND";
      e.datalen = static_cast<std::int32_t>(b.size());
      e.data = const_cast<std::uint8_t*>(b.data());
      ASSERT_EQ(log.writeEvent(&e), 0);
    }
  }
  CommandListenerOptions o;
  o.lcm_url = "file://" + path.string() + "?speed=0";
  o.policy = policy();
  o.rejected_capacity = 64;
  CommandListener l(o);
  for (int i = 0; i < 300 && !l.finished(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(l.finished());
  EXPECT_EQ(l.received(), 201U);
  EXPECT_EQ(l.rejected().size(), 64U);
  EXPECT_EQ(l.rejections_dropped(), 200U - 64U);
  CommandRecord r;
  ASSERT_TRUE(l.accepted().try_pop(r));
  EXPECT_EQ(r.command, Command::kStop);
  std::filesystem::remove(path);
}

TEST(CommandListener, ABadUrlIsAnErrorNamingIt) {
  CommandListenerOptions o;
  o.lcm_url = "nosuchprovider://x";
  o.policy = policy();
  try {
    CommandListener l(o);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchprovider://x"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace backdrive::telemetry
