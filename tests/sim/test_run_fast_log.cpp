// backdrive-run --fast: 60 s of the demo twice with the same seed give
// byte-identical LCM logs; the log holds 60,000 BD_STATE messages and the
// configuration, decodes with the generated types (lcm::LogFile) and plays
// in Debian's lcm-logplayer; --json's last line is one object with the
// statistics; --channel-prefix renames every channel.
#include "process.hpp"

#include "lcm_log.hpp"  // the generated types and lcm::LogFile

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

struct LogSummary {
  std::map<std::string, int> count;
  std::string first_channel;
  std::vector<backdrive_lcm::lcmt_robot_state> states;
  std::vector<backdrive_lcm::lcmt_event> events;
  std::vector<backdrive_lcm::lcmt_loop_stats> stats;
  backdrive_lcm::lcmt_config config;
  bool timestamps_monotonic = true;
};

LogSummary read_log(const fs::path& file, const std::string& prefix = "") {
  LogSummary s;
  lcm::LogFile log(file.string(), "r");
  EXPECT_TRUE(log.good()) << file;
  std::int64_t last_ts = -1;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (s.first_channel.empty()) s.first_channel = ev->channel;
    ++s.count[ev->channel];
    if (ev->timestamp < last_ts) s.timestamps_monotonic = false;
    last_ts = ev->timestamp;
    if (ev->channel == prefix + "BD_STATE") {
      backdrive_lcm::lcmt_robot_state m;
      EXPECT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      s.states.push_back(std::move(m));
    } else if (ev->channel == prefix + "BD_EVENT") {
      backdrive_lcm::lcmt_event m;
      EXPECT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      s.events.push_back(std::move(m));
    } else if (ev->channel == prefix + "BD_LOOP_STATS") {
      backdrive_lcm::lcmt_loop_stats m;
      EXPECT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      s.stats.push_back(std::move(m));
    } else if (ev->channel == prefix + "BD_CONFIG") {
      EXPECT_GT(s.config.decode(ev->data, 0, ev->datalen), 0);
    }
  }
  return s;
}

std::vector<std::string> fast_args(const fs::path& log, double duration = 60.0) {
  return {backdrive_run(), "--config", source_path("robots/manus.yaml"), "--fast", "--duration",
          std::to_string(duration), "--seed", "1", "--log", log.string(), "--lcm-url", "memq://", "--json"};
}

// One ctest entry runs the two 60 s runs once and checks everything on them
// (separate TEST_Fs would each re-run the pair in their own ctest process).
TEST(RunFastLog, SixtySecondsTwiceIdenticalLogsDecodedAndPlayed) {
  const fs::path dir_ = temp_dir("fast_log");
  const ProcessResult first_ = run_process(fast_args(dir_ / "a.lcmlog"));
  const ProcessResult second_ = run_process(fast_args(dir_ / "b.lcmlog"));
  ASSERT_EQ(first_.status, 0) << first_.err;
  {
    SCOPED_TRACE("TwoRunsWriteByteIdenticalLogs");
    ASSERT_EQ(second_.status, 0) << second_.err;
    const std::string a = slurp(dir_ / "a.lcmlog");
    const std::string b = slurp(dir_ / "b.lcmlog");
    ASSERT_GT(a.size(), 1'000'000U);
    EXPECT_TRUE(a == b) << "logs of the same config and seed differ (" << a.size() << " vs " << b.size() << " bytes)";
  }
  {
    SCOPED_TRACE("JsonLastLineHasTheStatistics");
    const auto j = nlohmann::json::parse(first_.last_line());
    EXPECT_EQ(j.at("ticks").get<long>(), 60000);
    EXPECT_EQ(j.at("overruns").get<long>(), 0);
    EXPECT_EQ(j.at("telemetry_dropped").get<long>(), 0);
    EXPECT_EQ(j.at("exit_reason").get<std::string>(), "completed");
    EXPECT_TRUE(j.at("wakeup_latency_us").contains("max"));
    EXPECT_TRUE(j.at("wakeup_latency_us").contains("p999"));
    EXPECT_TRUE(j.at("compute_us").contains("max"));
    EXPECT_TRUE(j.at("compute_us").contains("p999"));
    EXPECT_TRUE(j.contains("faults"));
    EXPECT_GT(j.at("compute_us").at("max").get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(j.at("loop_time_s").get<double>(), 60.0);
    // The speed goal (>= 100x real time) is reported in "speedup" and measured by
    // the benchmark, not asserted here (ctest machines are shared).
    EXPECT_GT(j.at("speedup").get<double>(), 1.0);
  }
  {
    SCOPED_TRACE("LogHoldsSixtyThousandStatesAndTheConfig");
    const LogSummary s = read_log(dir_ / "a.lcmlog");
    EXPECT_EQ(s.first_channel, "BD_CONFIG");
    EXPECT_EQ(s.count.at("BD_CONFIG"), 1);
    EXPECT_EQ(s.count.at("BD_STATE"), 60000);
    EXPECT_GE(s.count.at("BD_LOOP_STATS"), 60);
    EXPECT_TRUE(s.timestamps_monotonic);
    // The configuration describes the run: the yaml's full text and the options.
    EXPECT_EQ(s.config.config_text, slurp(source_path("robots/manus.yaml")));
    const auto opts = nlohmann::json::parse(s.config.options_json);
    EXPECT_EQ(opts.at("robot").get<std::string>(), "manus");
    EXPECT_EQ(opts.at("seed").get<int>(), 1);
    EXPECT_EQ(opts.at("clock").get<std::string>(), "fast");
    // States: simulated time 1 ms apart, timestamps from simulated time.
    ASSERT_EQ(s.states.size(), 60000U);
    for (std::size_t i = 0; i < s.states.size(); ++i) {
      const auto& m = s.states[i];
      ASSERT_EQ(m.tick, static_cast<std::int64_t>(i));
      ASSERT_EQ(m.utime, static_cast<std::int64_t>(i) * 1000);
      ASSERT_EQ(m.num_joints, 2);
      ASSERT_EQ(m.num_task, 2);
      ASSERT_DOUBLE_EQ(m.period_s, 0.001);
      ASSERT_TRUE(std::isfinite(m.x[0]) && std::isfinite(m.x[1]));
    }
    // The handle moved: the clock task took it round the targets (0.14 m out).
    double max_dist = 0.0;
    for (const auto& m : s.states) {
      max_dist = std::max(max_dist, std::hypot(m.x[0] - s.states[0].x[0], m.x[1] - s.states[0].x[1]));
    }
    EXPECT_GT(max_dist, 0.07);
    EXPECT_LT(max_dist, 0.3);
    // Events: start first, stop last, and target changes in between.
    ASSERT_GE(s.events.size(), 3U);
    EXPECT_EQ(s.events.front().name, "start");
    EXPECT_EQ(s.events.back().name, "stop");
    EXPECT_EQ(s.events.back().text, "completed");
    int targets = 0;
    for (const auto& e : s.events) targets += e.name == "target" ? 1 : 0;
    EXPECT_GE(targets, 20);  // 60 s of 2.5 s segments
    // Loop statistics in --fast mode: counters, no wall-clock figures.
    EXPECT_EQ(s.stats.back().ticks, 60000);
    EXPECT_EQ(s.stats.back().clock_mode, 1);
    EXPECT_EQ(s.stats.back().compute_max_us, 0.0);
  }
  {
    SCOPED_TRACE("LcmLogplayerPlaysTheLog");
    const char* players[] = {"/usr/bin/lcm-logplayer", "/usr/local/bin/lcm-logplayer"};
    std::string player;
    for (const char* p : players) {
      if (fs::exists(p)) player = p;
    }
    if (player.empty()) std::printf("lcm-logplayer not installed: playback not checked\n");
    // 60 s of log at 200x: 0.3 s; memq:// keeps it off the network.
    if (!player.empty()) {
      const auto r = run_process({player, "--speed=200", "--lcm-url=memq://", (dir_ / "a.lcmlog").string()});
      EXPECT_EQ(r.status, 0) << r.err;
    }
  }
  fs::remove_all(dir_);
}

TEST(RunFastChannels, ChannelPrefixRenamesEveryChannel) {
  const auto dir = temp_dir("prefix");
  auto args = fast_args(dir / "p.lcmlog", 2.0);
  args.push_back("--channel-prefix");
  args.push_back("LEFT_");
  const auto r = run_process(args);
  ASSERT_EQ(r.status, 0) << r.err;
  const LogSummary s = read_log(dir / "p.lcmlog", "LEFT_");
  EXPECT_EQ(s.count.at("LEFT_BD_CONFIG"), 1);
  EXPECT_EQ(s.count.at("LEFT_BD_STATE"), 2000);
  EXPECT_GE(s.count.at("LEFT_BD_LOOP_STATS"), 2);
  EXPECT_GE(s.count.at("LEFT_BD_EVENT"), 2);
  EXPECT_EQ(s.count.count("BD_STATE"), 0U);
  fs::remove_all(dir);
}

TEST(RunFastChannels, ADifferentSeedGivesADifferentLog) {
  const auto dir = temp_dir("seed");
  auto a = fast_args(dir / "s1.lcmlog", 3.0);
  auto b = fast_args(dir / "s2.lcmlog", 3.0);
  b[7] = "2";  // --seed 2
  ASSERT_EQ(run_process(a).status, 0);
  ASSERT_EQ(run_process(b).status, 0);
  EXPECT_NE(slurp(dir / "s1.lcmlog"), slurp(dir / "s2.lcmlog"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace backdrive::test
