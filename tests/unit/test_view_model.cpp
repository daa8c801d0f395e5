// backdrive-view's model (tools/common/live_view_model.hpp): from a run's
// messages alone, the clock's targets to scale, the hand, the current target,
// the score bars after games 5, 10, 15 and 20 only, the strip charts, and
// damaged or foreign messages ignored and counted.
#include "live_view_model.hpp"

#include "backdrive/telemetry/lcm_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace backdrive::tools {
namespace {

template <class Msg>
std::vector<std::uint8_t> bytes(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

template <class Msg>
bool feed(LiveViewModel& v, const std::string& channel, const Msg& m) {
  const auto b = bytes(m);
  return v.on_message(channel, b.data(), b.size());
}

backdrive_lcm::lcmt_config config(const std::string& task_yaml, const std::string& task = "therapy") {
  backdrive_lcm::lcmt_config c;
  c.config_text = task_yaml;
  c.options_json = R"({"robot": "mit-manus", "controller": "channel", "task": ")" + task + R"("})";
  c.num_files = 0;
  return c;
}

backdrive_lcm::lcmt_robot_state state(double t, double x, double y) {
  backdrive_lcm::lcmt_robot_state s{};
  s.time_s = t;
  s.num_joints = 2;
  s.num_task = 2;
  for (auto* v : {&s.q, &s.qd, &s.tau_commanded, &s.tau_controller, &s.tau_measured}) v->assign(2, 0.0);
  for (auto* v : {&s.x, &s.xd, &s.force_world, &s.x_ref, &s.xd_ref, &s.stiffness, &s.support_force}) v->assign(2, 0.0);
  s.x = {x, y};
  s.x_ref = {x - 0.01, y};
  s.force_world = {3.0, 4.0};
  s.stiffness = {200.0, 200.0};
  s.measurement.num_joints = 2;
  s.measurement.num_task = 2;
  s.measurement.num_rotation = 4;
  auto& m = s.measurement;
  for (auto* v : {&m.joint_position, &m.joint_velocity, &m.motor_torque}) v->assign(2, 0.0);
  for (auto* v : {&m.force_sensor, &m.handle_position}) v->assign(2, 0.0);
  m.rotation_world_sensor.assign(4, 0.0);
  return s;
}

backdrive_lcm::lcmt_game game(int n, double t, double score) {
  backdrive_lcm::lcmt_game g{};
  g.game = n;
  g.games = 20;
  g.time_s = t;
  g.t_m_after_s = 3.0;
  g.k_after_N_per_m = 200.0;
  g.initiation = score;
  g.moving = score;
  g.aiming = score;
  g.reaching = score;
  return g;
}

const std::string kGivenCentre =
    "task:\n  name: therapy\n  clock:\n    centre: [0.0, 0.5]\n    radius: 0.14\n    targets: 8\n"
    "    p2_direction_deg: -90\n    order: clockwise\n";

TEST(LiveViewModel, TheClocksTargetsComeFromTheLoggedRobotFile) {
  LiveViewModel v;
  ASSERT_TRUE(feed(v, "BD_CONFIG", config(kGivenCentre)));
  EXPECT_TRUE(v.have_config());
  EXPECT_EQ(v.robot(), "mit-manus");
  EXPECT_TRUE(v.targets().empty()) << "no state yet: the task dimension is unknown";
  ASSERT_TRUE(feed(v, "BD_STATE", state(0.0, 0.0, 0.5)));
  ASSERT_EQ(v.targets().size(), 9U);
  EXPECT_NEAR((v.targets()[0] - Vector2(0.0, 0.5)).norm(), 0.0, 1e-12);            // P1
  EXPECT_NEAR((v.targets()[1] - Vector2(0.0, 0.36)).norm(), 0.0, 1e-12);           // P2 at -90 deg
  const double a = -std::numbers::pi / 2.0 - std::numbers::pi / 4.0;               // P3: clockwise 45 deg on
  EXPECT_NEAR((v.targets()[2] - Vector2(0.14 * std::cos(a), 0.5 + 0.14 * std::sin(a))).norm(), 0.0, 1e-12);
  Vector2 lo, hi;
  v.bounds(lo, hi);
  EXPECT_LT(lo[0], -0.14);
  EXPECT_GT(hi[1], 0.64);
}

TEST(LiveViewModel, WithoutACentreP1IsTheHandlesStart) {
  LiveViewModel v;
  feed(v, "BD_CONFIG", config("task:\n  name: clock\n  clock:\n    radius: 0.1\n    targets: 4\n", "clock"));
  feed(v, "BD_STATE", state(0.0, 0.2, 0.3));
  ASSERT_EQ(v.targets().size(), 5U);
  EXPECT_NEAR((v.targets()[0] - Vector2(0.2, 0.3)).norm(), 0.0, 1e-12);
  feed(v, "BD_STATE", state(0.001, 0.25, 0.3));
  EXPECT_NEAR((v.targets()[0] - Vector2(0.2, 0.3)).norm(), 0.0, 1e-12) << "the start, not the latest hand";
  EXPECT_NEAR((v.hand() - Vector2(0.25, 0.3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((v.reference() - Vector2(0.24, 0.3)).norm(), 0.0, 1e-12);
}

TEST(LiveViewModel, TheCurrentTargetAndTheScoreBarsAfterEveryFifthGame) {
  LiveViewModel v("R1_");
  feed(v, "R1_BD_CONFIG", config(kGivenCentre));
  feed(v, "R1_BD_STATE", state(0.0, 0.0, 0.5));
  backdrive_lcm::lcmt_event e{};
  e.type = 3;
  e.name = "target";
  e.code = 4;
  e.value[0] = 0.1;
  e.value[1] = 0.4;
  e.text = "P4";
  feed(v, "R1_BD_EVENT", e);
  EXPECT_EQ(v.current_target(), 4);
  EXPECT_NEAR((v.current_target_position() - Vector2(0.1, 0.4)).norm(), 0.0, 1e-12);
  ASSERT_TRUE(feed(v, "R1_BD_GAME", game(4, 100.0, 0.3)));
  feed(v, "R1_BD_STATE", state(101.0, 0.0, 0.5));
  EXPECT_EQ(v.scores_to_show(), nullptr) << "game 4: no bars";
  feed(v, "R1_BD_GAME", game(5, 120.0, 0.7));
  feed(v, "R1_BD_STATE", state(121.0, 0.0, 0.5));
  ASSERT_NE(v.scores_to_show(), nullptr);
  EXPECT_EQ(v.scores_to_show()->game, 5);
  EXPECT_DOUBLE_EQ(v.scores_to_show()->aiming, 0.7);
  feed(v, "R1_BD_STATE", state(127.0, 0.0, 0.5));
  EXPECT_EQ(v.scores_to_show(), nullptr) << "the bars go after 6 s, when the next game is under way";
  ASSERT_EQ(v.games().size(), 2U);
  // another run's prefix is not this view's
  EXPECT_FALSE(feed(v, "BD_STATE", state(500.0, 1.0, 1.0)));
  EXPECT_DOUBLE_EQ(v.time_s(), 127.0);
}

TEST(LiveViewModel, StripChartsKeepTheirWindowAndDamagedMessagesAreCounted) {
  LiveViewModel v("", 2.0);
  for (int i = 0; i <= 5000; ++i) feed(v, "BD_STATE", state(0.001 * i, 0.0, 0.5));
  ASSERT_FALSE(v.strip().empty());
  EXPECT_NEAR(v.strip().front().time_s, 3.0, 1e-9);
  EXPECT_NEAR(v.strip().back().force_N, 5.0, 1e-12);  // |(3, 4)|
  EXPECT_DOUBLE_EQ(v.strip().back().stiffness, 200.0);
  const std::vector<std::uint8_t> junk(100, 0x42);
  for (const char* ch : {"BD_STATE", "BD_EVENT", "BD_GAME", "BD_CONFIG", "BD_LOOP_STATS"}) {
    EXPECT_FALSE(v.on_message(ch, junk.data(), junk.size()));
    EXPECT_FALSE(v.on_message(ch, nullptr, 0));
  }
  EXPECT_EQ(v.undecodable(), 10);
  auto cut = bytes(state(9.0, 0.0, 0.5));
  cut.resize(cut.size() / 2);
  EXPECT_FALSE(v.on_message("BD_STATE", cut.data(), cut.size()));
  EXPECT_DOUBLE_EQ(v.time_s(), 5.0);
  // LCM 1.3's decoders throw on a negative array size: counted, not a crash
  auto negative = bytes(state(10.0, 0.0, 0.5));
  negative[8 + 8 + 8 + 8 + 8 + 1] = 0xff;  // fingerprint, utime, tick, time_s, period_s, num_joints: num_task = -1
  EXPECT_NO_THROW(EXPECT_FALSE(v.on_message("BD_STATE", negative.data(), negative.size())));
  auto nan_time = state(std::nan(""), 0.0, 0.5);
  EXPECT_FALSE(feed(v, "BD_STATE", nan_time));
  EXPECT_DOUBLE_EQ(v.time_s(), 5.0);
  auto odd = config(kGivenCentre);
  odd.options_json = R"({"robot": 5, "task": ["therapy"]})";
  EXPECT_NO_THROW(feed(v, "BD_CONFIG", odd));
  // a config whose text is not a robot file: no targets, no crash
  LiveViewModel w;
  EXPECT_TRUE(feed(w, "BD_CONFIG", config("task: [unclosed")));
  feed(w, "BD_STATE", state(0.0, 0.0, 0.0));
  EXPECT_TRUE(w.targets().empty());
}

}  // namespace
}  // namespace backdrive::tools
