// The real-time loop: schedule, measured period, skipped ticks, overruns,
// safety stage, ramp-down, signals, device lifecycle, estimation filter.
#include "test_loop_support.hpp"

#include "backdrive/runtime/control_loop.hpp"

#include <gtest/gtest.h>

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

namespace backdrive {
namespace {

using test::FakeDevice;
using test::GantryModel;
using Loop = runtime::ControlLoop<GantryModel>;
using runtime::ClockMode;
using runtime::ExitReason;

/// A safety stage that admits everything and records the torque it is given.
struct Recorder final : SafetyStage<2, 2> {
  std::vector<double>* out = nullptr;
  void reset() noexcept override {}
  bool admit(const Context&) noexcept override { return true; }
  void apply(const Context&, Output& o) noexcept override { out->push_back(o.tau_joint[0]); }
  bool safe_mode() const noexcept override { return false; }
  bool settled() const noexcept override { return false; }
};

runtime::LoopOptions fast_options(double duration_s) {
  runtime::LoopOptions o;
  o.clock = ClockMode::kFast;
  o.duration_s = duration_s;
  o.handle_signals = false;
  o.print_warnings = false;
  return o;
}
runtime::LoopOptions rt_options(double duration_s) {
  runtime::LoopOptions o = fast_options(duration_s);
  o.clock = ClockMode::kRealTime;
  return o;
}

TEST(LoopSchedule, FastModeRunsExactlyDurationTimesRateOnSimulatedTime) {
  Loop loop(GantryModel{}, fast_options(2.0));
  FakeDevice dev;
  std::vector<double> times;
  std::vector<double> periods;
  const auto r = loop.run(dev, [&](const Loop::State& s) {
    times.push_back(s.time_s);
    periods.push_back(s.period.count());
    return Vector2::Zero().eval();
  });
  EXPECT_EQ(r.reason, ExitReason::kCompleted);
  EXPECT_EQ(r.exit_status(), 0);
  ASSERT_EQ(times.size(), 2000U);
  EXPECT_EQ(loop.statistics().ticks, 2000);
  EXPECT_EQ(loop.statistics().missed_ticks, 0);
  for (std::size_t i = 0; i < times.size(); ++i) {
    ASSERT_DOUBLE_EQ(times[i], 0.001 * static_cast<double>(i));
    ASSERT_DOUBLE_EQ(periods[i], 0.001);
  }
  EXPECT_NEAR(dev.sim_time_s, 2.0, 1e-9);  // the plant advanced one period per tick
  EXPECT_EQ(dev.configures, 1);
  EXPECT_EQ(dev.activates, 1);
  EXPECT_EQ(dev.deactivates, 1);
  EXPECT_EQ(dev.last_torque, Vector2::Zero());  // zero torque before deactivation
}

TEST(LoopSchedule, RunsOnAThreadNamedBdRt) {
  Loop loop(GantryModel{}, fast_options(0.005));
  FakeDevice dev;
  char name[32] = {};
  loop.run(dev, [&](const Loop::State&) {
    pthread_getname_np(pthread_self(), name, sizeof(name));
    return Vector2::Zero().eval();
  });
  EXPECT_STREQ(name, "bd-rt");
}

TEST(LoopSchedule, RealTimeCallbackGetsTheMeasuredPeriod) {
  Loop loop(GantryModel{}, rt_options(0.3));
  auto safety = test::stall_tolerant_safety(GantryModel{});
  loop.set_safety(&safety);
  FakeDevice dev;
  std::vector<double> periods;
  std::vector<std::int64_t> wakes;
  periods.reserve(400);
  wakes.reserve(400);
  const auto r = loop.run(dev, [&](const Loop::State& s) {
    periods.push_back(s.period.count());
    wakes.push_back(runtime::monotonic_ns());
    return Vector2::Zero().eval();
  });
  EXPECT_EQ(r.reason, ExitReason::kCompleted);
  const auto& st = loop.statistics();
  EXPECT_EQ(st.ticks + st.missed_ticks, 300);
  ASSERT_GT(periods.size(), 100U);
  // Measured, not nominal: the periods differ from 1 ms by the wakeup jitter,
  // and they add up to the time between the callbacks' own clock readings.
  int not_nominal = 0;
  double sum = 0.0;
  for (std::size_t i = 1; i < periods.size(); ++i) {
    if (periods[i] != 0.001) ++not_nominal;
    sum += periods[i];
  }
  EXPECT_NEAR(sum, 1e-9 * static_cast<double>(wakes.back() - wakes.front()), 1e-3);
  EXPECT_GT(not_nominal, 0);
  EXPECT_EQ(st.wakeup_latency.count(), static_cast<std::uint64_t>(st.ticks));
  EXPECT_GT(st.wakeup_latency.max_ns(), 0);
  EXPECT_GE(st.wakeup_latency.quantile_ns(0.999), st.wakeup_latency.quantile_ns(0.5));
}

TEST(LoopSchedule, ASlowTickSkipsSlotsInsteadOfBunching) {
  Loop loop(GantryModel{}, rt_options(0.2));
  auto safety = test::stall_tolerant_safety(GantryModel{});
  loop.set_safety(&safety);
  FakeDevice dev;
  dev.slow_tick = 50;
  dev.slow_tick_ns = 2'500'000;  // 2.5 periods: two slots missed
  std::vector<double> times;
  times.reserve(300);
  loop.run(dev, [&](const Loop::State& s) {
    times.push_back(s.time_s);  // actual wake time since slot 0 (real-time clock)
    return Vector2::Zero().eval();
  });
  const auto& st = loop.statistics();
  EXPECT_GE(st.overruns, 1);
  EXPECT_GE(st.missed_ticks, 2);
  EXPECT_EQ(st.fault_bits, 0U);
  EXPECT_EQ(st.ticks + st.missed_ticks, 200);
  EXPECT_EQ(static_cast<std::int64_t>(times.size()), st.ticks);
  // Never bunched: every tick runs in a slot of its own (no catch-up ticks).
  for (std::size_t i = 1; i < times.size(); ++i) {
    EXPECT_GT(std::floor(times[i] / 0.001), std::floor(times[i - 1] / 0.001)) << "ticks " << i - 1 << ", " << i;
  }
  // The slow tick (read 50) is followed by a gap of at least its 2.5 ms.
  ASSERT_GT(times.size(), 52U);
  EXPECT_GE(times[51] - times[50], 0.0025);
}

// An overrun across the end of the duration: the slots it covers up to the
// end are missed ticks, those after the end are not counted, and no tick runs
// after the end (CI once saw 302 of 300 from a late wake-up at the end).
TEST(LoopSchedule, AnOverrunAcrossTheEndCountsTheSlotsUpToTheEndOnly) {
  Loop loop(GantryModel{}, rt_options(0.3));
  auto safety = test::stall_tolerant_safety(GantryModel{});
  loop.set_safety(&safety);
  FakeDevice dev;
  dev.slow_tick = 298;
  dev.slow_tick_ns = 3'500'000;  // tick 298 ends in slot 301, past the last slot (299)
  std::vector<double> times;
  times.reserve(400);
  const auto r = loop.run(dev, [&](const Loop::State& s) {
    times.push_back(s.time_s);
    return Vector2::Zero().eval();
  });
  EXPECT_EQ(r.reason, ExitReason::kCompleted);
  const auto& st = loop.statistics();
  EXPECT_EQ(st.ticks + st.missed_ticks, 300);
  EXPECT_LE(st.ticks, 299);
  EXPECT_GE(st.missed_ticks, 1);
  EXPECT_DOUBLE_EQ(st.loop_time_s, 0.3);
  ASSERT_FALSE(times.empty());
  EXPECT_LT(times.back(), 0.3);  // no tick in a slot after the duration
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
}

// A gap below the supervisor's max_missed_ticks (10) is resumed: the law runs
// on the first tick after it, with the measured period, and no fault is raised.
TEST(LoopSchedule, AShortGapIsResumedWithTheMeasuredPeriod) {
  Loop loop(GantryModel{}, rt_options(0.3));
  FakeDevice dev;
  dev.slow_tick = 100;
  dev.slow_tick_ns = 5'500'000;  // the read of tick 100 takes 5.5 periods
  std::vector<double> periods;
  periods.reserve(400);
  loop.run(dev, [&](const Loop::State& s) {
    periods.push_back(s.period.count());
    return Vector2::Zero().eval();
  });
  const auto& st = loop.statistics();
  EXPECT_EQ(st.fault_bits, 0U);
  EXPECT_GE(st.max_missed_in_a_row, 5);
  EXPECT_LT(st.max_missed_in_a_row, 10);
  ASSERT_GT(periods.size(), 102U);
  EXPECT_GE(periods[101], 0.0055);  // the law saw the gap as one long period
}

TEST(LoopSchedule, ConsecutiveOverrunsBringASafeStop) {
  auto o = rt_options(5.0);
  o.max_consecutive_overruns = 5;
  o.ramp_down_s = 0.01;
  Loop loop(GantryModel{}, o);
  auto safety = test::stall_tolerant_safety(GantryModel{});  // overruns, not a host stall, must stop it
  loop.set_safety(&safety);
  FakeDevice dev;
  dev.read_delay_ns = 1'300'000;  // every tick ends after its deadline
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(1.0, 1.0); });
  EXPECT_EQ(r.reason, ExitReason::kOverruns);
  EXPECT_EQ(r.exit_status(), 3);
  EXPECT_GE(loop.statistics().overruns, 5);
  EXPECT_GE(loop.statistics().max_consecutive_overruns, 5);
  EXPECT_NE(loop.statistics().fault_bits & kFaultOverrun, 0U);  // the safety stage saw them
  // The supervisor's safe sequence (0.5 s damping, 0.5 s ramp) runs, then the loop stops.
  EXPECT_LT(loop.statistics().loop_time_s, 2.0);  // long before the 5 s
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
  EXPECT_FALSE(dev.active());
}

// The default safety stage is the supervisor on the model's limits: a request
// beyond the peak torque never reaches the device and is a fault.
TEST(LoopSafety, TorqueRequestsBeyondTheModelLimitsNeverReachTheDevice) {
  Loop loop(GantryModel{}, fast_options(0.05));
  FakeDevice dev;
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(500.0, -500.0); });
  EXPECT_LE(dev.max_abs_torque, 40.0);
  EXPECT_NE(loop.statistics().fault_bits & kFaultTorqueLimit, 0U);
  EXPECT_EQ(loop.statistics().first_fault_slot, 0);
  EXPECT_EQ(r.reason, ExitReason::kSafeMode);
}

TEST(LoopSafety, NaNTorqueBecomesZeroAndAFaultThatStopsTheRun) {
  Loop loop(GantryModel{}, fast_options(1.0));
  FakeDevice dev;
  int n = 0;
  const auto r = loop.run(dev, [&](const Loop::State&) {
    ++n;
    return n >= 100 ? Vector2(std::nan(""), 1.0) : Vector2(1.0, 1.0);
  });
  EXPECT_EQ(r.reason, ExitReason::kSafeMode);
  EXPECT_EQ(r.exit_status(), 6);
  EXPECT_NE(loop.statistics().fault_bits & kFaultNaN, 0U);
  EXPECT_TRUE(std::isfinite(dev.max_abs_torque));
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
  // Safe mode from tick 99, then the supervisor's 1 s sequence (the run outlasts its duration to finish it).
  EXPECT_EQ(loop.statistics().first_fault_slot, 99);
  EXPECT_LE(loop.statistics().ticks, 99 + 1002);
}

TEST(LoopSafety, NaNMeasurementGivesZeroTorque) {
  Loop loop(GantryModel{}, fast_options(1.0));
  FakeDevice dev;
  dev.nan_from_read = 10;
  std::vector<double> written;
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(3.0, 3.0); });
  EXPECT_EQ(r.reason, ExitReason::kSafeMode);
  EXPECT_NE(loop.statistics().fault_bits & kFaultNaN, 0U);
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
}

TEST(LoopSafety, EstopGivesZeroTorqueAndStops) {
  Loop loop(GantryModel{}, fast_options(1.0));
  FakeDevice dev;
  dev.estop_from_read = 20;
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(3.0, 3.0); });
  EXPECT_EQ(r.reason, ExitReason::kSafeMode);
  EXPECT_NE(loop.statistics().fault_bits & kFaultEstop, 0U);
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
}

TEST(LoopSafety, DeviceErrorStopsAndDeactivates) {
  Loop loop(GantryModel{}, fast_options(1.0));
  FakeDevice dev;
  dev.error_at_read = 30;
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(3.0, 3.0); });
  EXPECT_EQ(r.reason, ExitReason::kDeviceError);
  EXPECT_EQ(r.exit_status(), 4);
  EXPECT_EQ(loop.statistics().ticks, 31);  // the failed read's tick went through the safety stage
  EXPECT_NE(loop.statistics().fault_bits & kFaultDevice, 0U);
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
  EXPECT_EQ(dev.deactivates, 1);
}

TEST(LoopStop, RequestStopRampsTheTorqueToZero) {
  auto o = fast_options(0.0);  // until stopped
  o.ramp_down_s = 0.1;
  Loop loop(GantryModel{}, o);
  FakeDevice dev;
  std::vector<double> torque;
  int n = 0;
  Recorder rec;
  rec.out = &torque;
  loop.set_safety(&rec);
  const auto r = loop.run(dev, [&](const Loop::State&) {
    if (++n == 500) loop.request_stop();
    return Vector2(10.0, 10.0);
  });
  EXPECT_EQ(r.reason, ExitReason::kStopRequested);
  EXPECT_EQ(r.exit_status(), 0);
  ASSERT_EQ(torque.size(), 600U);  // 500 ticks, then 100 ramp ticks
  EXPECT_DOUBLE_EQ(torque[499], 10.0);
  for (std::size_t i = 501; i < torque.size(); ++i) EXPECT_LT(torque[i], torque[i - 1]);
  EXPECT_NEAR(torque.back(), 0.1, 1e-12);  // last ramp tick: 1/100 of the law
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
}

TEST(LoopStop, DurationEndsWithARampInsideTheDuration) {
  auto o = fast_options(1.0);
  o.ramp_down_s = 0.2;
  Loop loop(GantryModel{}, o);
  FakeDevice dev;
  std::vector<double> torque;
  Recorder rec;
  rec.out = &torque;
  loop.set_safety(&rec);
  loop.run(dev, [&](const Loop::State&) { return Vector2(5.0, 5.0); });
  ASSERT_EQ(torque.size(), 1000U);
  EXPECT_DOUBLE_EQ(torque[799], 5.0);
  EXPECT_DOUBLE_EQ(torque[800], 5.0);   // ramp starts at full scale
  EXPECT_NEAR(torque[999], 5.0 / 200.0, 1e-12);
}

TEST(LoopStop, SigintRampsDownAndReportsTheSignal) {
  auto o = rt_options(10.0);
  o.handle_signals = true;
  o.ramp_down_s = 0.05;
  Loop loop(GantryModel{}, o);
  auto safety = test::stall_tolerant_safety(GantryModel{});
  loop.set_safety(&safety);
  FakeDevice dev;
  std::thread killer([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    kill(getpid(), SIGINT);
  });
  const auto r = loop.run(dev, [&](const Loop::State&) { return Vector2(1.0, 1.0); });
  killer.join();
  EXPECT_EQ(r.reason, ExitReason::kSignal);
  EXPECT_EQ(r.signal_number, SIGINT);
  EXPECT_EQ(r.exit_status(), 130);
  EXPECT_LT(loop.statistics().loop_time_s, 2.0);
  EXPECT_EQ(dev.last_torque, Vector2::Zero());
  EXPECT_FALSE(dev.active());
}

TEST(LoopEstimate, VelocityFromEncodersConvergesToTheTrueRate) {
  auto o = fast_options(0.5);
  o.velocity_cutoff_hz = 50.0;
  Loop loop(GantryModel{}, o);
  FakeDevice dev;
  dev.constant_velocity = Vector2(0.2, -0.1);
  Vector2 v_last = Vector2::Zero();
  Vector2 v_early = Vector2::Zero();
  Vector2 force = Vector2::Zero();
  int n = 0;
  loop.run(dev, [&](const Loop::State& s) {
    if (++n == 2) v_early = s.joint.velocity;
    v_last = s.task.velocity;
    force = s.force_world;
    return Vector2::Zero().eval();
  });
  // After one tick the low-pass has moved α = dt/(dt+τ) of the way (τ = 1/(2π·50)).
  const double tau = 1.0 / (2.0 * M_PI * 50.0);
  EXPECT_NEAR(v_early[0], 0.2 * 0.001 / (0.001 + tau), 1e-9);
  EXPECT_NEAR(v_last[0], 0.2, 1e-6);
  EXPECT_NEAR(v_last[1], -0.1, 1e-6);
  EXPECT_NEAR(force[0], 1.0, 1e-6);  // force filter converged on the constant sensor value
  EXPECT_NEAR(force[1], -2.0, 1e-6);
}

TEST(LoopOptions, InvalidOptionsAreRefusedWithTheirName) {
  runtime::LoopOptions o;
  o.rate_hz = -5.0;
  try {
    Loop loop(GantryModel{}, o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.element(), "loop.rate_hz");
  }
  o = runtime::LoopOptions{};
  o.max_consecutive_overruns = 0;
  EXPECT_THROW(Loop(GantryModel{}, o), ConfigError);
}

}  // namespace
}  // namespace backdrive
