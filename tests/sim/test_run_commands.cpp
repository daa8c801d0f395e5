// backdrive-run's command channel, end to end through the shipped runner:
// without --accept-commands nothing is subscribed; with it, commands played
// from an LCM log (file://, as from the bus) are judged, a valid stop brings
// the supervisor's safe mode (exit status 6, kFaultOperatorStop), and every
// command and every refused message is a BD_EVENT "command" in the run's log.
#include "process.hpp"

#include "lcm_log.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;
const std::string kToken = "00112233445566778899aabbccddeeff";

std::vector<std::uint8_t> command(std::int64_t seq, std::int8_t c, const std::string& token = kToken) {
  backdrive_lcm::lcmt_command m;
  m.utime = 0;
  m.sequence = seq;
  m.token = token;
  m.command = c;
  m.issuer = "test";
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("bd_runcmd_" + std::to_string(getpid()) + "_" + name);
}

void write_commands(const fs::path& file, const std::vector<std::vector<std::uint8_t>>& messages) {
  lcm::LogFile log(file.string(), "w");
  ASSERT_TRUE(log.good());
  std::int64_t n = 0;
  for (const auto& b : messages) {
    lcm::LogEvent e{};
    e.eventnum = n;
    e.timestamp = ++n;
    e.channel = "BD_COMMAND";
    e.datalen = static_cast<std::int32_t>(b.size());
    e.data = const_cast<std::uint8_t*>(b.data());
    ASSERT_EQ(log.writeEvent(&e), 0);
  }
}

std::vector<backdrive_lcm::lcmt_event> command_events(const fs::path& log) {
  std::vector<backdrive_lcm::lcmt_event> out;
  for (const auto& e : read_log(log).events) {
    if (e.type == 9) out.push_back(e);
  }
  return out;
}

TEST(RunCommands, AStopFromTheChannelIsSafeModeAndEverythingIsLogged) {
  const fs::path cmds = temp("cmds.lcm"), log = temp("run.lcm"), token = temp("token");
  std::ofstream(token) << kToken << "\n";
  std::vector<std::uint8_t> big(300, 0x11);
  write_commands(cmds, {command(1, 3, "ffffffffffffffffffffffffffffffff"), big, std::vector<std::uint8_t>(20, 0x7),
                        command(1, 9), command(1, 1), command(1, 2), command(2, 3)});  // (1, 2): a replayed resume
  const auto r = run_process({backdrive_run(), "--fast", "--duration", "20", "--seed", "1", "--lcm-url", "memq://",
                              "--log", log.string(), "--accept-commands", "--command-url",
                              "file://" + cmds.string() + "?speed=0", "--command-token-file", token.string(), "--json"});
  EXPECT_EQ(r.status, 6) << r.err;
  EXPECT_NE(r.out.find("session token " + kToken), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(r.last_line());
  EXPECT_EQ(j["exit_reason"], "safe_mode");
  EXPECT_EQ(j["commands"]["received"], 7);
  EXPECT_EQ(j["commands"]["taken"], 2);  // the pause and the stop (sequence 2)
  EXPECT_EQ(j["commands"]["refused_logged"], 5);
  bool operator_stop = false;
  for (const auto& n : j["fault_names"]) operator_stop = operator_stop || n == "operator_stop";
  EXPECT_TRUE(operator_stop) << j["fault_names"];
  const auto ev = command_events(log);
  ASSERT_EQ(ev.size(), 7U);
  std::vector<std::string> texts;
  for (const auto& e : ev) texts.push_back(e.text);
  // (in the order the loop took them: the taken ones first on a tick, then up to two refusals)
  const auto find = [&](const std::string& t) { return std::find(texts.begin(), texts.end(), t) - texts.begin(); };
  const auto pause_at = find("pause taken (sequence 1, from test)");
  const auto stop_at = find("stop taken (sequence 2, from test)");
  ASSERT_LT(pause_at, 7);
  ASSERT_LT(stop_at, 7);
  EXPECT_LT(pause_at, stop_at);
  int bad_token = 0, oversized = 0, malformed = 0, out_of_range = 0, replayed = 0;
  for (const auto& t : texts) {
    bad_token += t.rfind("refused, bad token", 0) == 0;
    oversized += t.rfind("refused, oversized", 0) == 0;
    malformed += t.rfind("refused, malformed", 0) == 0;
    out_of_range += t.rfind("refused, out of range", 0) == 0;
    replayed += t.rfind("refused, replayed", 0) == 0;
  }
  EXPECT_EQ(bad_token, 1);
  EXPECT_EQ(oversized, 1);
  EXPECT_EQ(malformed, 1);
  EXPECT_EQ(out_of_range, 1);
  EXPECT_EQ(replayed, 1);
  // safe mode follows the stop: a safe_mode event carrying operator_stop at or after it
  bool safe_after = false;
  for (const auto& e : read_log(log).events) {
    if (e.type == kEventSafeMode && (e.code & (1 << 14)) != 0 && e.time_s >= ev[static_cast<std::size_t>(stop_at)].time_s) safe_after = true;
  }
  EXPECT_TRUE(safe_after);
  // backdrive-replay rerun takes the stop from the log's command event: the same torques to the bit
  const auto rerun = run_process({std::string(BACKDRIVE_BIN_DIR) + "/backdrive-replay", "rerun", log.string(), "--json",
                                  "--expect-exact"});
  EXPECT_EQ(rerun.status, 0) << rerun.err << rerun.out;
  if (rerun.status == 0) {
    const auto rj = nlohmann::json::parse(rerun.last_line());
    EXPECT_EQ(rj["max_abs_torque_diff"].get<double>(), 0.0);
    EXPECT_GT(rj["safe_mode_ticks_rerun"].get<int>(), 0) << rj.dump();
  }
  fs::remove(cmds);
  fs::remove(log);
  fs::remove(token);
}

TEST(RunCommands, WithoutTheFlagTheCommandOptionsAreRefusedAndNothingIsTaken) {
  const fs::path log = temp("plain.lcm");
  auto r = run_process({backdrive_run(), "--fast", "--duration", "1", "--command-url", "file:///dev/null"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--command-url: belongs to --accept-commands"), std::string::npos) << r.err;
  r = run_process({backdrive_run(), "--fast", "--duration", "1", "--command-token-file", "/dev/null"});
  EXPECT_EQ(r.status, 2);
  r = run_process({backdrive_run(), "--fast", "--duration", "2", "--lcm-url", "memq://", "--log", log.string(), "--json"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find("session token"), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(r.last_line()).contains("commands"));
  EXPECT_TRUE(command_events(log).empty());
  fs::remove(log);
}

TEST(RunCommands, ABadTokenFileOrUrlIsAClearError) {
  const fs::path token = temp("badtoken");
  std::ofstream(token) << "not-a-token\n";
  auto r = run_process({backdrive_run(), "--fast", "--duration", "1", "--lcm-url", "memq://", "--accept-commands",
                        "--command-token-file", token.string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(token.string() + ": token"), std::string::npos) << r.err;
  r = run_process({backdrive_run(), "--fast", "--duration", "1", "--lcm-url", "memq://", "--accept-commands",
                   "--command-url", "nosuch://x"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("nosuch://x"), std::string::npos) << r.err;
  fs::remove(token);
}

}  // namespace
}  // namespace backdrive::test
