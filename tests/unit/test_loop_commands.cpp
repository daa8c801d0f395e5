// The loop's end of the operator's command channel (ControlLoop::set_commands):
// a stop is the safety stage's safe mode from the tick it is taken on; pause
// ramps the law's torque to zero and holds it, resume ramps it back; every
// command, taken or refused, is a BD_EVENT "command"; without set_commands
// nothing on the rings has any effect.
#include "test_loop_support.hpp"

#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/telemetry/commands.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace backdrive {
namespace {

using test::FakeDevice;
using test::GantryModel;
using Loop = runtime::ControlLoop<GantryModel>;
using telemetry::Command;
using telemetry::CommandRecord;
using telemetry::CommandRing;
using telemetry::CommandVerdict;

runtime::LoopOptions fast_options(double duration_s) {
  runtime::LoopOptions o;
  o.clock = runtime::ClockMode::kFast;
  o.duration_s = duration_s;
  o.handle_signals = false;
  o.print_warnings = false;
  o.ramp_down_s = 0.1;
  return o;
}

CommandRecord record(Command c, std::int64_t seq, CommandVerdict v = CommandVerdict::kAccepted) {
  CommandRecord r;
  r.command = c;
  r.verdict = v;
  r.sequence = seq;
  r.size_bytes = 70;
  std::strcpy(r.issuer, "panel");
  return r;
}

// A stop pushed during tick 100 is taken before tick 101: that tick's output is
// already the supervisor's safe mode (the damped stop), with kFaultOperatorStop.
TEST(LoopCommands, AStopIsSafeModeOnTheNextTick) {
  Loop loop(GantryModel{}, fast_options(3.0));
  CommandRing accepted(16), rejected(16);
  loop.set_commands(&accepted, &rejected);
  FakeDevice dev;
  struct {
    std::vector<bool> safe, operator_stop;
    std::vector<std::uint32_t> faults;
  } seen;
  loop.set_observer([&](const Loop::View& v) {
    seen.safe.push_back(v.output.safe_mode);
    seen.operator_stop.push_back(v.timing.operator_stop);
    seen.faults.push_back(v.output.fault_bits);
    if (v.timing.slot == 100) {
      ASSERT_TRUE(accepted.try_push(record(Command::kStop, 1)));
    }
  });
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(1.0, -1.0); });
  ASSERT_GT(seen.safe.size(), 102U);
  for (std::size_t i = 0; i <= 100; ++i) ASSERT_FALSE(seen.safe[i]) << i;
  EXPECT_TRUE(seen.operator_stop[101]);
  EXPECT_TRUE(seen.safe[101]);
  EXPECT_EQ(seen.faults[101], static_cast<std::uint32_t>(kFaultOperatorStop));
  EXPECT_EQ(r.reason, runtime::ExitReason::kSafeMode);
  EXPECT_EQ(loop.statistics().commands_accepted, 1);
  EXPECT_NE(loop.statistics().fault_bits & kFaultOperatorStop, 0U);
  EXPECT_LT(loop.statistics().loop_time_s, 3.0);  // the supervisor's sequence, then the end
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
}

// Pause: the law's torque ramps to zero over ramp_down_s (100 ticks) and stays
// there; resume: it ramps back over max(ramp_down_s, 1 s) = 1000 ticks. The run
// itself goes on to its duration.
TEST(LoopCommands, PauseRampsTheLawsTorqueToZeroAndResumeRampsItBack) {
  Loop loop(GantryModel{}, fast_options(2.0));
  CommandRing accepted(16), rejected(16);
  loop.set_commands(&accepted, &rejected);
  FakeDevice dev;
  std::vector<double> scale, tau;
  loop.set_observer([&](const Loop::View& v) {
    scale.push_back(v.clock.torque_scale);
    tau.push_back(v.command.joint_torque[0]);
    if (v.timing.slot == 99) {
      ASSERT_TRUE(accepted.try_push(record(Command::kPause, 1)));
    }
    if (v.timing.slot == 399) {
      ASSERT_TRUE(accepted.try_push(record(Command::kResume, 2)));
    }
  });
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(2.0, 0.0); });
  EXPECT_EQ(r.reason, runtime::ExitReason::kCompleted);
  ASSERT_EQ(scale.size(), 2000U);
  EXPECT_DOUBLE_EQ(scale[99], 1.0);
  EXPECT_NEAR(scale[100], 0.99, 1e-12);  // the first paused tick
  EXPECT_NEAR(scale[149], 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(scale[199], 0.0);
  for (std::size_t i = 199; i < 400; ++i) ASSERT_DOUBLE_EQ(tau[i], 0.0) << i;
  for (std::size_t i = 101; i < 200; ++i) ASSERT_LT(scale[i], scale[i - 1]) << i;  // a ramp, not a step
  EXPECT_NEAR(scale[400], 0.001, 1e-12);
  EXPECT_NEAR(scale[899], 0.5, 1e-12);
  EXPECT_NEAR(scale[1398], 0.999, 1e-9);
  EXPECT_DOUBLE_EQ(scale[1399], 1.0);
  EXPECT_DOUBLE_EQ(tau[1600], 2.0);
  EXPECT_EQ(loop.statistics().fault_bits, 0U);
  EXPECT_EQ(loop.statistics().commands_accepted, 2);
}

// Each command is a BD_EVENT "command" in the telemetry, taken or refused;
// refusals are logged at most kRejectionsPerTick per tick and change nothing.
TEST(LoopCommands, EveryCommandIsLoggedAndRefusalsChangeNothing) {
  Loop loop(GantryModel{}, fast_options(0.2));
  telemetry::TelemetryRing ring(1 << 14);
  loop.set_telemetry(&ring);
  CommandRing accepted(16), rejected(16);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(rejected.try_push(record(Command::kStop, 10 + i, CommandVerdict::kBadToken)));
  ASSERT_TRUE(rejected.try_push(record(Command::kNone, 0, CommandVerdict::kMalformed)));
  loop.set_commands(&accepted, &rejected);
  FakeDevice dev;
  std::vector<double> scale;
  loop.set_observer([&](const Loop::View& v) {
    scale.push_back(v.clock.torque_scale);
    if (v.timing.slot == 50) {
      ASSERT_TRUE(accepted.try_push(record(Command::kPause, 3)));
    }
  });
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(1.0, 0.0); });
  EXPECT_EQ(r.reason, runtime::ExitReason::kCompleted);
  EXPECT_EQ(loop.statistics().fault_bits, 0U);  // six refused stops and garbage: nothing
  EXPECT_EQ(loop.statistics().commands_rejected, 6);
  EXPECT_EQ(loop.statistics().commands_accepted, 1);
  std::vector<telemetry::EventRecord> commands;
    telemetry::Record rec;
  while (ring.try_pop(rec)) {
    if (rec.kind == telemetry::RecordKind::kEvent && rec.event.type == telemetry::EventType::kCommand) {
      commands.push_back(rec.event);
    }
  }
  ASSERT_EQ(commands.size(), 7U);
  // two refusals per tick: ticks 0, 0, 1, 1, 2, 2; then the pause, taken before tick 51
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(commands[static_cast<std::size_t>(i)].time_s, 0.001 * (i / 2)) << i;
  }
  EXPECT_EQ(commands[0].code, static_cast<std::int32_t>(CommandVerdict::kBadToken));
  EXPECT_EQ(std::string(commands[0].text), "refused, bad token: stop, sequence 10, 70 bytes, from panel");
  EXPECT_EQ(commands[5].code, static_cast<std::int32_t>(CommandVerdict::kMalformed));
  EXPECT_EQ(commands[6].code, static_cast<std::int32_t>(CommandVerdict::kAccepted));
  EXPECT_EQ(std::string(commands[6].text), "pause taken (sequence 3, from panel)");
  EXPECT_DOUBLE_EQ(commands[6].time_s, 0.051);
  EXPECT_DOUBLE_EQ(commands[6].value[0], 1.0);  // the command
  EXPECT_DOUBLE_EQ(commands[6].value[1], 3.0);  // its sequence
  EXPECT_LT(scale.back(), 1.0);
}

// Without set_commands the rings are nobody's: a stop on them does nothing.
TEST(LoopCommands, WithoutSetCommandsNothingOnTheRingsHasAnEffect) {
  Loop loop(GantryModel{}, fast_options(0.3));
  CommandRing accepted(16), rejected(16);
  ASSERT_TRUE(accepted.try_push(record(Command::kStop, 1)));
  FakeDevice dev;
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(1.0, 0.0); });
  EXPECT_EQ(r.reason, runtime::ExitReason::kCompleted);
  EXPECT_EQ(loop.statistics().fault_bits, 0U);
  EXPECT_EQ(loop.statistics().commands_accepted, 0);
  EXPECT_EQ(accepted.size(), 1U);
}

}  // namespace
}  // namespace backdrive
