// Telemetry: the publisher turns ring records into lcmt_* messages on the
// channels (with prefix), writes an LCM event log that lcm::LogFile reads back
// with the record timestamps, refuses a bad URL or log path with a message,
// and the loop drops (and counts) samples when the ring is full on the real-time
// clock but never on the fast clock.
#include "test_loop_support.hpp"

#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/telemetry/publisher.hpp"
#include "backdrive/telemetry/telemetry_config.hpp"

#include "lcm_log.hpp"  // the generated types and lcm::LogFile

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace backdrive::telemetry {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("bd_tel_" + name + "_" + std::to_string(getpid()));
}

TEST(TelemetryPublisher, RecordsBecomeMessagesInTheLog) {
  const fs::path log = temp_file("log.lcmlog");
  {
    PublisherOptions o;
    o.lcm_url = "memq://";
    o.log_path = log.string();
    o.channel_prefix = "R2_";
    o.ring_capacity = 64;
    Publisher pub(o);
    ConfigMessage cm;
    cm.utime = 5;
    cm.version = "0.1.0";
    cm.config_file = "robots/x.yaml";
    cm.config_text = "robot:\n  name: x\n";
    cm.options_json = "{\"seed\":3}";
    pub.publish_config(cm);
    pub.start();
    for (int i = 0; i < 500; ++i) {  // more than the ring holds: the consumer keeps up
      Record r;
      r.kind = RecordKind::kState;
      r.utime = 1000 + i;
      r.state = StateRecord{};
      r.state.tick = i;
      r.state.num_joints = 3;
      r.state.num_task = 2;
      r.state.q[0] = 0.5 * i;
      r.state.q[2] = -1.0;
      r.state.x[1] = 0.25;
      r.state.fault_bits = kFaultTorqueLimit;
      while (!pub.ring().try_push(r)) {
      }
    }
    Record e;
    e.kind = RecordKind::kEvent;
    e.utime = 2000;
    e.event = EventRecord{};
    e.event.type = EventType::kTarget;
    e.event.code = 4;
    e.event.value[0] = 0.1;
    copy_text(e.event.text, "clock target");
    while (!pub.ring().try_push(e)) {
    }
    Record s;
    s.kind = RecordKind::kStats;
    s.utime = 2001;
    s.stats = StatsRecord{};
    s.stats.ticks = 500;
    s.stats.wakeup_latency_max_us = 12.5;
    while (!pub.ring().try_push(s)) {
    }
    pub.stop();
    EXPECT_EQ(pub.messages_published(), 503U);
    EXPECT_EQ(pub.log_errors(), 0U);
  }
  lcm::LogFile f(log.string(), "r");
  ASSERT_TRUE(f.good());
  std::map<std::string, int> count;
  std::vector<std::string> order;
  int64_t expect_ts = 1000;
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    ++count[ev->channel];
    if (order.empty() || order.back() != ev->channel) order.push_back(ev->channel);
    if (ev->channel == "R2_BD_CONFIG") {
      backdrive_lcm::lcmt_config m;
      ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      EXPECT_EQ(ev->timestamp, 5);
      EXPECT_EQ(m.config_text, "robot:\n  name: x\n");
      EXPECT_EQ(m.options_json, "{\"seed\":3}");
    } else if (ev->channel == "R2_BD_STATE") {
      backdrive_lcm::lcmt_robot_state m;
      ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      EXPECT_EQ(ev->timestamp, expect_ts);
      EXPECT_EQ(m.tick, expect_ts - 1000);
      ++expect_ts;
      ASSERT_EQ(m.q.size(), 3U);
      ASSERT_EQ(m.x.size(), 2U);
      EXPECT_DOUBLE_EQ(m.q[0], 0.5 * static_cast<double>(m.tick));
      EXPECT_DOUBLE_EQ(m.q[2], -1.0);
      EXPECT_DOUBLE_EQ(m.x[1], 0.25);
      EXPECT_EQ(m.fault_bits, static_cast<int32_t>(kFaultTorqueLimit));
    } else if (ev->channel == "R2_BD_EVENT") {
      backdrive_lcm::lcmt_event m;
      ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      EXPECT_EQ(m.name, "target");
      EXPECT_EQ(m.code, 4);
      EXPECT_DOUBLE_EQ(m.value[0], 0.1);
      EXPECT_EQ(m.text, "clock target");
    } else if (ev->channel == "R2_BD_LOOP_STATS") {
      backdrive_lcm::lcmt_loop_stats m;
      ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      EXPECT_EQ(m.ticks, 500);
      EXPECT_DOUBLE_EQ(m.wakeup_latency_max_us, 12.5);
    }
  }
  EXPECT_EQ(count["R2_BD_CONFIG"], 1);
  EXPECT_EQ(count["R2_BD_STATE"], 500);
  EXPECT_EQ(count["R2_BD_EVENT"], 1);
  EXPECT_EQ(count["R2_BD_LOOP_STATS"], 1);
  // The ring's order is the log's order.
  const std::vector<std::string> want = {"R2_BD_CONFIG", "R2_BD_STATE", "R2_BD_EVENT", "R2_BD_LOOP_STATS"};
  EXPECT_EQ(order, want);
  fs::remove(log);
}

TEST(TelemetryPublisher, BadUrlAndBadLogPathAreNamed) {
  PublisherOptions o;
  o.lcm_url = "nosuchprovider://x";
  try {
    Publisher p(o);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchprovider://x"), std::string::npos) << e.what();
  }
  PublisherOptions o2;
  o2.publish_to_bus = false;
  o2.log_path = "/nonexistent/dir/x.lcmlog";
  try {
    Publisher p(o2);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.lcmlog"), std::string::npos) << e.what();
  }
}

using Loop = runtime::ControlLoop<test::GantryModel>;

TEST(TelemetryRing, RealTimeLoopDropsAndCountsWhenNobodyConsumes) {
  TelemetryRing ring(64);  // no consumer: fills after 64 records
  runtime::LoopOptions o;
  o.duration_s = 0.2;
  o.handle_signals = false;
  o.print_warnings = false;
  Loop loop(test::GantryModel{}, o);
  loop.set_telemetry(&ring);
  test::FakeDevice dev;
  const auto r = loop.run(dev, [](const Loop::State&) { return Vector2::Zero().eval(); });
  EXPECT_EQ(r.reason, runtime::ExitReason::kCompleted);
  const auto& st = loop.statistics();
  EXPECT_EQ(ring.size(), 64U);
  EXPECT_GT(st.telemetry_dropped, 100);
  EXPECT_EQ(st.ticks + st.missed_ticks, 200);  // the loop never waited
}

TEST(TelemetryRing, FastLoopLosesNothingWithASlowConsumer) {
  PublisherOptions po;
  po.publish_to_bus = false;
  po.log_path = temp_file("slow_consumer.lcmlog").string();  // something to encode for (without a sink nothing is)
  po.ring_capacity = 16;  // tiny: the loop must wait for the publisher
  Publisher pub(po);
  pub.start();
  runtime::LoopOptions o;
  o.clock = runtime::ClockMode::kFast;
  o.duration_s = 2.0;
  o.handle_signals = false;
  Loop loop(test::GantryModel{}, o);
  loop.set_telemetry(&pub.ring());
  test::FakeDevice dev;
  loop.run(dev, [](const Loop::State&) { return Vector2::Zero().eval(); });
  pub.stop();
  EXPECT_EQ(loop.statistics().telemetry_dropped, 0);
  // 2000 states + start + stop + mode + 1 stats per second + final stats.
  EXPECT_GE(pub.messages_published(), 2003U);
  fs::remove(po.log_path);
}

TEST(TelemetryRing, WithoutBusOrLogNothingIsEncoded) {
  PublisherOptions po;
  po.publish_to_bus = false;  // and no log
  Publisher pub(po);
  EXPECT_FALSE(pub.has_sink());
  pub.start();
  Record r;
  r.kind = RecordKind::kState;
  r.state = StateRecord{};
  for (int i = 0; i < 100; ++i) {
    while (!pub.ring().try_push(r)) {
    }
  }
  pub.stop();
  EXPECT_EQ(pub.messages_published(), 0U);  // taken from the ring, sent nowhere
  EXPECT_EQ(pub.ring().size(), 0U);         // and not left in it
  PublisherOptions with_log = po;
  with_log.log_path = temp_file("has_sink.lcmlog").string();
  {
    Publisher logging(with_log);
    EXPECT_TRUE(logging.has_sink());
  }
  fs::remove(with_log.log_path);
}

TEST(TelemetryConfig, SectionIsReadAndCheckedWithItsElement) {
  const fs::path yaml = temp_file("tel.yaml");
  std::ofstream(yaml) << "telemetry:\n  channel_prefix: LEFT_\n  lcm_url: memq://\n  ring_capacity: 1024\n";
  const auto o = load_telemetry_options(yaml);
  EXPECT_EQ(o.channel_prefix, "LEFT_");
  ASSERT_TRUE(o.lcm_url.has_value());
  EXPECT_EQ(*o.lcm_url, "memq://");
  EXPECT_EQ(o.ring_capacity, 1024U);
  std::ofstream(yaml) << "telemetry:\n  ring_capacity: 3\n";
  try {
    load_telemetry_options(yaml);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.element(), "telemetry.ring_capacity");
  }
  std::ofstream(yaml) << "telemetry:\n  channel_prefix: \"a b\"\n";
  EXPECT_THROW(load_telemetry_options(yaml), ConfigError);
  fs::remove(yaml);
}

TEST(TelemetryJar, LcmSpyJarHoldsEveryType) {
  const fs::path jar = fs::path(BACKDRIVE_BINARY_DIR) / "lcmtypes.jar";
  if (!fs::exists(jar)) GTEST_SKIP() << "no JDK/lcm.jar at configure time: no lcmtypes.jar";
  std::ifstream in(jar, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  for (const char* cls : {"backdrive_lcm/lcmt_robot_state.class", "backdrive_lcm/lcmt_loop_stats.class",
                          "backdrive_lcm/lcmt_event.class", "backdrive_lcm/lcmt_config.class"}) {
    EXPECT_NE(bytes.find(cls), std::string::npos) << cls;
  }
}

}  // namespace
}  // namespace backdrive::telemetry
