// backdrive-run on the real-time clock: the tick count, honest latency
// figures, and a SIGINT that ramps down, flushes the log and says so.
#include "process.hpp"

#include "lcm_log.hpp"  // the generated types and lcm::LogFile

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

/// robots/manus.yaml (and its URDF) in `dir`, with the supervisor's stall
/// threshold lifted to a second. These tests are about the real-time clock's
/// counts and the SIGINT stop; this build machine is a shared VM that now and
/// then stops a thread for 10-30 ms, which the shipped 10-slot threshold
/// rightly answers with a safe stop (tests/sim/test_run_stall.cpp tests that).
fs::path stall_tolerant_manus(const fs::path& dir) {
  fs::copy_file(source_path("robots/manus.urdf"), dir / "manus.urdf", fs::copy_options::overwrite_existing);
  std::ifstream in(source_path("robots/manus.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string from = "    max_missed_ticks: 10";
  const auto at = yaml.find(from);
  EXPECT_NE(at, std::string::npos) << "robots/manus.yaml no longer sets max_missed_ticks: 10";
  if (at != std::string::npos) yaml.replace(at, from.size(), "    max_missed_ticks: 1000");
  std::ofstream(dir / "manus.yaml") << yaml;
  return dir / "manus.yaml";
}

TEST(RunRealtime, OneAndAHalfSecondsGiveFifteenHundredSlotsAndLatencyFigures) {
  const auto dir = temp_dir("rt15");
  const auto r = run_process({backdrive_run(), "--config", stall_tolerant_manus(dir).string(), "--duration", "1.5",
                              "--lcm-url", "memq://", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.last_line());
  const long ticks = j.at("ticks").get<long>();
  const long missed = j.at("missed_ticks").get<long>();
  EXPECT_EQ(ticks + missed, 1500);
  EXPECT_GT(ticks, 1400);  // a shared CI machine may skip a few slots, counted
  EXPECT_EQ(j.at("clock").get<std::string>(), "real_time");
  EXPECT_EQ(j.at("exit_reason").get<std::string>(), "completed");
  const auto& lat = j.at("wakeup_latency_us");
  EXPECT_GT(lat.at("max").get<double>(), 0.0);  // a real clock never wakes exactly on time
  EXPECT_GE(lat.at("max").get<double>(), lat.at("p999").get<double>());
  EXPECT_EQ(lat.at("count").get<long>(), ticks);
  EXPECT_GT(j.at("compute_us").at("max").get<double>(), 0.0);
  EXPECT_GT(j.at("period_us").at("mean").get<double>(), 900.0);
  EXPECT_LT(j.at("period_us").at("mean").get<double>(), 1100.0);
  // Honest wall time: 1.5 s of loop took about 1.5 s.
  EXPECT_GT(j.at("wall_time_s").get<double>(), 1.45);
  // Either SCHED_FIFO was granted or exactly one warning line says why not.
  if (!j.at("realtime").at("sched_fifo").get<bool>()) {
    EXPECT_NE(r.err.find("warning: real-time setup refused"), std::string::npos) << r.err;
  }
  std::size_t warnings = 0;
  for (std::size_t p = r.err.find("warning:"); p != std::string::npos; p = r.err.find("warning:", p + 1)) ++warnings;
  EXPECT_LE(warnings, 1U) << r.err;
  fs::remove_all(dir);
}

TEST(RunRealtime, SigintRampsDownFlushesTheLogAndExits130) {
  const auto dir = temp_dir("sigint");
  const fs::path log = dir / "int.lcmlog";
  const auto r = run_process({backdrive_run(), "--config", stall_tolerant_manus(dir).string(), "--duration", "0",
                              "--lcm-url", "memq://", "--log", log.string(), "--json"},
                             0.8, SIGINT);
  EXPECT_EQ(r.status, 130) << r.err;
  const auto j = nlohmann::json::parse(r.last_line());
  EXPECT_EQ(j.at("exit_reason").get<std::string>(), "signal");
  EXPECT_EQ(j.at("exit_status").get<int>(), 130);
  // The log is complete: it ends with the stop event.
  lcm::LogFile f(log.string(), "r");
  ASSERT_TRUE(f.good());
  std::string last_event;
  int states = 0;
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    if (ev->channel == "BD_STATE") ++states;
    if (ev->channel == "BD_EVENT") {
      backdrive_lcm::lcmt_event e;
      e.decode(ev->data, 0, ev->datalen);
      last_event = e.name + ":" + e.text;
    }
  }
  EXPECT_EQ(last_event, "stop:signal");
  EXPECT_GT(states, 100);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace backdrive::test
