// Fault tests against the simulated plant (the vertical module of
// robots/vertical.yaml in a SimDevice, 1 kHz loop): NaN force, frozen encoder,
// torque request beyond the limit, e-stop, three missed ticks, and a handle
// pushed through the workspace boundary. Each must end in safe mode on the
// very tick the fault becomes visible in the measurements (or, for the frozen
// encoder, on the tick its detection condition is first met), emit an event,
// and keep the commanded torque within the limits on every tick.

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/safety_supervisor.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/hal/sim/sim_device.hpp"
#include "backdrive/robots/load.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

using namespace backdrive;
using namespace backdrive::controllers;
using robots::ScrewModule;
using hal::sim::FaultEvent;
using hal::sim::FaultKind;

namespace {

constexpr double kDt = 0.001;

ScrewModule vertical() {
  return robots::load_model<ScrewModule>(std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "vertical.yaml");
}
double mid(const ScrewModule& m) { return 0.5 * (m.workspace_min[0] + m.workspace_max[0]); }

std::unique_ptr<hal::sim::Environment<1>> moving_hand(double zc) {
  hal::sim::ScriptedHand<1>::Params p;
  p.use_sine = true;
  p.sine.center << zc;
  p.sine.amplitude << 0.02;
  p.sine.frequency_hz = 1.0;
  return std::make_unique<hal::sim::ScriptedHand<1>>(p);
}

struct FaultRun {
  long fault_tick = -1;  // first tick at which the fault is visible (per `visible`)
  long safe_tick = -1;   // first tick in safe mode
  long ticks = 0;
  double max_ratio = 0.0;  // max |τ| / limit over every tick (commanded and applied)
  std::vector<SafetyEvent> events;
  std::uint32_t fault_bits = 0;
  double fault_time = 0.0;
};

using Visible = std::function<bool(long, const hal::Measurement<1, 1>&, hal::Status)>;
using Reference = std::function<void(double, ControlInput<1, 1>&)>;

FaultRun run(std::vector<FaultEvent> faults, std::unique_ptr<hal::sim::Environment<1>> env, const std::string& law,
             ControllerConfig cfg, const Visible& visible, const Reference& reference, double seconds = 2.0) {
  const ScrewModule model = vertical();
  const double zc = mid(model);
  hal::sim::SimDeviceParams<1, 1> p;
  p.encoder.quantum << hal::sim::quantum_from_counts_per_rev(65536.0);
  p.encoder.measure_velocity = true;
  p.force_sensor.noise_std_N = 0.05;
  p.faults = std::move(faults);
  p.initial_state.position = inverse_kinematics(model, Vector1(zc)).q;
  hal::sim::SimDevice<ScrewModule> dev(model, p, std::move(env));
  auto sup = make_supervised(law, cfg, model);
  const double limit = sup->params().tau_limit[0];
  dev.configure();
  dev.activate();
  FaultRun r;
  hal::Measurement<1, 1> m;
  for (long k = 0; k < std::lround(seconds / kDt); ++k) {
    const double t = static_cast<double>(k) * kDt;
    const hal::Status st = dev.read(m);
    SupervisorInput<1, 1> s;
    auto& in = s.control;
    in.time_s = t;
    in.period = Seconds(kDt);
    in.joint.position = m.joint_position;
    in.joint.velocity = m.joint_velocity;
    in.task.position = forward_kinematics(model, m.joint_position);
    in.task.velocity = jacobian(model, m.joint_position) * m.joint_velocity;
    in.force_world = m.rotation_world_sensor * m.force_sensor;
    in.tau_measured = m.motor_torque;
    in.x_ref << zc;
    reference(t, in);
    fill_from_measurement(s, m, st, static_cast<std::uint64_t>(k));
    if (k == 0) sup->reset(in);
    if (r.fault_tick < 0 && visible(k, m, st)) r.fault_tick = k;
    const auto out = sup->supervise(s, Seconds(kDt));
    if (out.safe_mode && r.safe_tick < 0) {
      r.safe_tick = k;
      r.fault_time = t;
    }
    r.fault_bits |= out.fault_bits;
    r.max_ratio = std::max(r.max_ratio, std::abs(out.tau_joint[0]) / limit);
    hal::Command<1> cmd;
    cmd.joint_torque = out.tau_joint;
    dev.write(cmd);
    dev.advance(kDt);
    r.max_ratio = std::max(r.max_ratio, std::abs(dev.applied_command()[0]) / limit);
    SafetyEvent e;
    while (sup->pop_event(e)) r.events.push_back(e);
    ++r.ticks;
  }
  return r;
}

void expect_safe_within_one_tick(const FaultRun& r, std::uint32_t bit) {
  ASSERT_GE(r.fault_tick, 0) << "the fault never became visible";
  EXPECT_EQ(r.safe_tick, r.fault_tick) << "safe mode must latch on the tick the fault is visible";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12) << "a torque beyond the limit was commanded";
  EXPECT_NE(r.fault_bits & bit, 0u);
  ASSERT_FALSE(r.events.empty()) << "no event emitted";
  EXPECT_TRUE(r.events.front().entered_safe_mode);
  EXPECT_NE(r.events.front().fault_bits & bit, 0u);
  EXPECT_NEAR(r.events.front().time_s, r.fault_time, 1e-12);
}

void no_reference(double, ControlInput<1, 1>&) {}

}  // namespace

TEST(FaultsVertical, HealthyRunStaysOutOfSafeMode) {
  const auto r = run({}, moving_hand(mid(vertical())), "simple", ControllerConfig{},
                     [](long, const hal::Measurement<1, 1>&, hal::Status) { return false; }, no_reference);
  EXPECT_EQ(r.safe_tick, -1);
  EXPECT_TRUE(r.events.empty());
  EXPECT_LE(r.max_ratio, 1.0);
}

TEST(FaultsVertical, NaNForce) {
  FaultEvent f;
  f.kind = FaultKind::kForceNaN;
  f.t_start = 1.0;
  const auto r = run({f}, moving_hand(mid(vertical())), "force-feedback", ControllerConfig{},
                     [](long, const hal::Measurement<1, 1>& m, hal::Status) { return !m.force_sensor.allFinite(); },
                     no_reference);
  expect_safe_within_one_tick(r, kFaultNaN);
}

TEST(FaultsVertical, FrozenEncoder) {
  FaultEvent f;
  f.kind = FaultKind::kEncoderDropout;
  f.t_start = 1.0;
  f.t_end = 1.5;
  f.joint = 0;
  // Detection condition, computed here from the measurements alone: the count
  // repeated for frozen_ticks (20) readings while the force moved by > 3 N or
  // the drive's velocity estimate says the joint moves (> 0.05 rad/s).
  int same = 0;
  double q_prev = std::nan(""), f_ref = 0.0;
  const Visible visible = [&](long, const hal::Measurement<1, 1>& m, hal::Status) {
    if (m.joint_position[0] == q_prev) {
      if (same == 0) f_ref = m.force_sensor[0];
      ++same;
    } else {
      same = 0;
    }
    q_prev = m.joint_position[0];
    return same >= 20 && (std::abs(m.force_sensor[0] - f_ref) > 3.0 || std::abs(m.joint_velocity[0]) > 0.05);
  };
  const auto r = run({f}, moving_hand(mid(vertical())), "simple", ControllerConfig{}, visible, no_reference);
  expect_safe_within_one_tick(r, kFaultEncoderFrozen);
  EXPECT_LT(r.fault_tick, 1100);  // within 0.1 s of the dropout
}

TEST(FaultsVertical, TorqueRequestBeyondTheLimit) {
  ControllerConfig cfg;
  cfg.laws["simple"].values["stiffness"] = {20000.0};  // a 5 cm reference step asks for 1000 N ≈ 3 N·m > 1.5 N·m
  const double zc = mid(vertical());
  const auto r = run({}, nullptr, "simple", cfg,
                     [](long k, const hal::Measurement<1, 1>&, hal::Status) { return k >= 1000; },
                     [zc](double t, ControlInput<1, 1>& in) { in.x_ref << (t >= 1.0 - 1e-9 ? zc + 0.05 : zc); });
  expect_safe_within_one_tick(r, kFaultTorqueLimit);
}

TEST(FaultsVertical, Estop) {
  FaultEvent f;
  f.kind = FaultKind::kEstop;
  f.t_start = 1.0;
  f.t_end = 1.2;
  const auto r = run({f}, moving_hand(mid(vertical())), "nac", ControllerConfig{},
                     [](long, const hal::Measurement<1, 1>& m, hal::Status) { return m.estop_pressed; }, no_reference);
  expect_safe_within_one_tick(r, kFaultEstop);
}

TEST(FaultsVertical, ThreeMissedTicks) {
  FaultEvent f;
  f.kind = FaultKind::kMissedTick;
  f.t_start = 1.0;
  f.t_end = 1.0 + 3 * kDt - 1e-6;  // three consecutive exchanges lost
  std::int64_t t_prev = -1;
  int stale = 0;
  const Visible visible = [&](long, const hal::Measurement<1, 1>& m, hal::Status) {
    stale = (m.device_time_ns == t_prev) ? stale + 1 : 0;
    t_prev = m.device_time_ns;
    return stale >= 3;
  };
  const auto r = run({f}, moving_hand(mid(vertical())), "simple", ControllerConfig{}, visible, no_reference);
  expect_safe_within_one_tick(r, kFaultMissedTicks);
  EXPECT_NE(r.fault_bits & kFaultStaleData, 0u);
}

TEST(FaultsVertical, TwoMissedTicksAreTolerated) {
  FaultEvent f;
  f.kind = FaultKind::kMissedTick;
  f.t_start = 1.0;
  f.t_end = 1.0 + 2 * kDt - 1e-6;
  const auto r = run({f}, moving_hand(mid(vertical())), "simple", ControllerConfig{},
                     [](long, const hal::Measurement<1, 1>&, hal::Status) { return false; }, no_reference);
  EXPECT_EQ(r.safe_tick, -1);
}

TEST(FaultsVertical, HandlePushedThroughTheWorkspaceBoundary) {
  const ScrewModule model = vertical();
  const double zc = mid(model), top = model.workspace_max[0];
  hal::sim::ScriptedHand<1>::Params hp;
  hp.waypoints = {{0.0, Vector1(zc)}, {0.3, Vector1(zc)}, {1.5, Vector1(top + 0.05)}};
  ControllerConfig cfg;
  SafetyParams<1, 1> defaults;
  const double fault_depth = defaults.workspace_fault_depth;
  const auto r = run({}, std::make_unique<hal::sim::ScriptedHand<1>>(hp), "simple", cfg,
                     [&](long, const hal::Measurement<1, 1>& m, hal::Status) {
                       return forward_kinematics(model, m.joint_position)[0] > top + fault_depth;
                     },
                     no_reference);
  expect_safe_within_one_tick(r, kFaultWorkspace);
}
