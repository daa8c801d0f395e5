// The CAN device through the shipped loop (runtime::ControlLoop on its fast
// clock, so the one tick), without the VM: robots/manus.yaml's drives and F/T
// sensor (its hal: section) played by SimCanRobot on the in-process loopback
// bus and backed by the yaml's simulated plant; the yaml's law, task and
// safety stage (runtime::make_stages); the tick's records in a telemetry
// ring. The faults of issue 11, each seen where the loop sees it:
//   - a heartbeat that stops: safe mode within the consumer time plus one
//     tick, the fault event in the log in the device's words;
//   - an EMCY: safe mode on the next tick, its code in the fault event;
//   - a drive that refuses to enable: the run ends before its first tick
//     (device error), and no drive ever applies torque;
//   - random frames flooding the bus: counted, and the run goes on or ends in
//     safe mode; no drive applies a torque the tick did not command.
// The device's clock is the test's world: the loop's plant step (advance) is
// the time passing, in which the simulated drives answer.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/canopen_device.hpp"
#include "backdrive/hal/canopen/sim_can_robot.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/telemetry/record.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace backdrive {
namespace {

using M = robots::FiveBar;
namespace can = hal::can;
namespace co = hal::canopen;

const std::string kManus = std::string(BACKDRIVE_SOURCE_DIR) + "/robots/manus.yaml";

/// The simulated robot on the loopback bus, and the time the device sees.
struct World final : co::CanClock {
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& master = bus.connect();
  can::LoopbackBus::Endpoint& drive1 = bus.connect();
  can::LoopbackBus::Endpoint& drive2 = bus.connect();
  can::LoopbackBus::Endpoint& sensor = bus.connect();
  can::LoopbackBus::Endpoint& stranger = bus.connect();  // another node: the flood's
  std::unique_ptr<co::SimCanRobot<M>> robot;
  double t = 0.0;
  std::function<void()> each_step;  // faults, set before the run

  World(const runtime::RobotFile& file, const M& model, const co::CanHalConfig& hal) {
    auto params = hal::sim::make_sim_device_params(file.sim, model);
    params.latency_ticks = 0;  // the SYNC is the cycle of latency (sim_can_robot.hpp)
    auto plant = std::make_unique<hal::sim::SimDevice<M>>(model, std::move(params),
                                                          hal::sim::make_environment<M::kTaskDim>(file.sim));
    robot = std::make_unique<co::SimCanRobot<M>>(std::vector<can::CanBus*>{&drive1, &drive2}, hal, std::move(plant),
                                                 1.0 / file.loop.rate_hz, &sensor);
    robot->power_on(0.0);
  }
  double now_s() noexcept override { return t; }
  void wait_s(double seconds) noexcept override {
    t += seconds;
    robot->step(t);
    if (each_step) each_step();
  }
};

/// The CAN device, with the loop's plant step as the world's time (the fast clock's advance).
class SteppedCanDevice final : public hal::Device<2, 2> {
 public:
  SteppedCanDevice(co::CanopenDevice<2, 2>& device, World& world) : d_(device), w_(world) {}
  hal::Status configure() override { return d_.configure(); }
  hal::Status activate() override { return d_.activate(); }
  hal::Status deactivate() override { return d_.deactivate(); }
  hal::Status read(MeasurementT& out) noexcept override { return d_.read(out); }
  hal::Status write(const CommandT& cmd) noexcept override { return d_.write(cmd); }
  bool active() const noexcept override { return d_.active(); }
  const char* status_text() const noexcept override { return d_.status_text(); }
  void advance(double dt) noexcept { w_.wait_s(dt); }

 private:
  co::CanopenDevice<2, 2>& d_;
  World& w_;
};

struct CanRun {
  runtime::LoopResult result;
  std::vector<std::string> fault_events;
  int ticks = 0;
  int first_safe_tick = -1;
  int fault_tick = -1;           // the tick at whose end the fault was injected
  double max_applied_Nm = 0.0;   // the largest |joint torque| a drive applied
  double max_unapproved_Nm = 0.0;  // the largest gap between a drive's torque and what the tick wrote (signed)
  int ticks_with_torque_after_safe = 0;  // ticks after safe mode + 1 on which a drive still applied torque
  double applied_at_end_Nm = -1.0;       // the largest |torque| a drive applies once the run is over
  std::uint64_t foreign_frames = 0;
  std::string device_text;
};

/// `inject(world, tick)` runs after each tick's plant step; `setup` before the device is activated.
CanRun run_manus(double duration_s, const std::function<bool(World&, int)>& inject,
              const std::function<void(World&)>& setup = {}) {
  const runtime::RobotFile file = runtime::load_robot_file(kManus);
  const M model = robots::load_model<M>(file.path);
  const co::CanHalConfig hal = co::load_can_hal_config(file.path);
  World world(file, model, hal);
  if (setup) setup(world);
  co::CanopenDevice<2, 2> can_device(world.master, hal, 1.0 / file.loop.rate_hz, world);
  SteppedCanDevice device(can_device, world);

  runtime::LoopOptions o = file.loop;
  o.clock = runtime::ClockMode::kFast;
  o.duration_s = duration_s;
  o.handle_signals = false;
  o.print_warnings = false;
  runtime::ControlLoop<M> loop(model, o);
  auto stages = runtime::make_stages(model, file, "simple", device.command_latency_ticks());
  stages.attach(loop);
  telemetry::TelemetryRing ring(static_cast<std::size_t>(duration_s * file.loop.rate_hz * 2.0 + 4096.0));
  loop.set_telemetry(&ring);

  CanRun run;
  loop.set_observer([&](const runtime::ControlLoop<M>::View& v) {
    ++run.ticks;
    const int k = run.ticks;
    if (v.report.safe_mode && run.first_safe_tick < 0) run.first_safe_tick = k;
    for (int i = 0; i < 2; ++i) {
      const double applied =
          hal.drives[static_cast<std::size_t>(i)].joint_effort(world.robot->drive(i).commanded_torque_per_mille());
      run.max_applied_Nm = std::max(run.max_applied_Nm, std::abs(applied));
      // the drive applies (at the SYNC of this tick's write) the torque this tick wrote, in whole ‰
      const double step_Nm = hal.drives[static_cast<std::size_t>(i)].joint_effort(1.0);
      run.max_unapproved_Nm =
          std::max(run.max_unapproved_Nm, std::abs(applied - v.command.joint_torque[i]) - std::abs(step_Nm));
      if (run.first_safe_tick >= 0 && k > run.first_safe_tick + 1 && applied != 0.0 &&
          world.robot->drive(i).state() == co::DriveState::kOperationEnabled) {
        ++run.ticks_with_torque_after_safe;
      }
    }
    if (run.fault_tick < 0 && inject && inject(world, k)) run.fault_tick = k;
  });
  run.result = loop.run(device, *stages.law);
  world.wait_s(0.002);  // the drives take what the device sent last (its shutdown)
  run.applied_at_end_Nm = 0.0;
  for (int i = 0; i < 2; ++i) {
    run.applied_at_end_Nm = std::max(run.applied_at_end_Nm, std::abs(world.robot->drive(i).commanded_torque_per_mille() * 1.0));
  }
  run.foreign_frames = can_device.foreign_frames();
  run.device_text = can_device.status_text();
  telemetry::Record r;
  while (ring.try_pop(r)) {
    if (r.kind == telemetry::RecordKind::kEvent && r.event.type == telemetry::EventType::kFault) {
      run.fault_events.emplace_back(r.event.text);
    }
  }
  return run;
}

bool any_has(const std::vector<std::string>& texts, const std::string& part) {
  for (const auto& t : texts) {
    if (t.find(part) != std::string::npos) return true;
  }
  return false;
}

TEST(CanopenLoop, AHealthyRunOverTheLoopbackBusCompletesWithTorqueFlowing) {
  const CanRun r = run_manus(1.0, {});
  EXPECT_EQ(r.result.reason, runtime::ExitReason::kCompleted) << r.device_text;
  EXPECT_EQ(r.ticks, 1000);
  EXPECT_EQ(r.first_safe_tick, -1);
  EXPECT_TRUE(r.fault_events.empty()) << r.fault_events.front();
  EXPECT_GT(r.max_applied_Nm, 0.01) << "the law's torque reached the drives";
  EXPECT_EQ(r.applied_at_end_Nm, 0.0) << "the end of a run disables every drive";
  EXPECT_LE(r.max_unapproved_Nm, 1e-9) << "no drive applied more than the tick wrote";
}

TEST(CanopenLoop, AHeartbeatThatStopsIsSafeModeWithinTheConsumerTimePlusOneTickAndLoggedInTheDevicesWords) {
  const CanRun r = run_manus(1.0, [](World& w, int tick) {
    if (tick != 300) return false;
    w.robot->drive(1).set_heartbeat_silent(true);
    return true;
  });
  ASSERT_GT(r.first_safe_tick, 0) << "safe mode";
  const int after = r.first_safe_tick - r.fault_tick;  // ticks from the silence to safe mode
  // the last heartbeat came at most one period (20 ms) before the silence; 50 ms consumer time
  EXPECT_LE(after, 50 + 1);
  EXPECT_GE(after, 50 - 20);
  EXPECT_EQ(r.result.reason, runtime::ExitReason::kDeviceError) << "a device fault ends the run, torque off";
  EXPECT_TRUE(any_has(r.fault_events, "node 2: heartbeat lost")) << (r.fault_events.empty() ? "" : r.fault_events[0]);
  EXPECT_EQ(r.ticks_with_torque_after_safe, 0) << "every drive disabled";
  EXPECT_EQ(r.applied_at_end_Nm, 0.0) << "and told so";
  EXPECT_LE(r.max_unapproved_Nm, 1e-9);
}

TEST(CanopenLoop, AnEmcyIsSafeModeOnTheNextTickWithItsCodeInTheLog) {
  const CanRun r = run_manus(1.0, [](World& w, int tick) {
    if (tick != 200) return false;
    w.robot->drive(0).raise_fault(0x2310);  // continuous over-current
    return true;
  });
  ASSERT_GT(r.first_safe_tick, 0);
  EXPECT_LE(r.first_safe_tick - r.fault_tick, 1) << "the EMCY is read on the next tick";
  EXPECT_EQ(r.result.reason, runtime::ExitReason::kDeviceError);
  EXPECT_TRUE(any_has(r.fault_events, "node 1: EMCY 2310h")) << (r.fault_events.empty() ? "" : r.fault_events[0]);
  EXPECT_EQ(r.ticks_with_torque_after_safe, 0);
  EXPECT_EQ(r.applied_at_end_Nm, 0.0);
  EXPECT_LE(r.max_unapproved_Nm, 1e-9);
}

TEST(CanopenLoop, LatePdosAreAFaultOnlyBeyondThePdoTimeout) {
  {  // 5 ms late, within the 10 ms PDO timeout: one more cycle of latency, the run goes on
    const CanRun r = run_manus(0.6, [](World& w, int tick) {
      if (tick != 200) return false;
      w.robot->drive(0).set_pdo_delay(0.005);
      return true;
    });
    EXPECT_EQ(r.result.reason, runtime::ExitReason::kCompleted) << r.device_text;
    EXPECT_TRUE(r.fault_events.empty());
  }
  {  // 20 ms late: no TPDO1 within 10 ms of a SYNC
    const CanRun r = run_manus(0.6, [](World& w, int tick) {
      if (tick != 200) return false;
      w.robot->drive(0).set_pdo_delay(0.020);
      return true;
    });
    ASSERT_GT(r.first_safe_tick, 0);
    EXPECT_LE(r.first_safe_tick - r.fault_tick, 10 + 1);
    EXPECT_TRUE(any_has(r.fault_events, "node 1: no status PDO (TPDO1) for 10 ms after a SYNC"))
        << (r.fault_events.empty() ? "" : r.fault_events[0]);
    EXPECT_EQ(r.applied_at_end_Nm, 0.0);
  }
}

TEST(CanopenLoop, AnFtSensorThatFallsSilentOrSaturatesIsSafeModeWithItsReason) {
  for (const bool saturate : {false, true}) {
    SCOPED_TRACE(saturate ? "saturated" : "silent");
    const CanRun r = run_manus(0.6, [saturate](World& w, int tick) {
      if (tick != 200) return false;
      if (saturate) {
        w.robot->set_ft_saturated(true);
      } else {
        w.robot->set_ft_silent(true);
      }
      return true;
    });
    ASSERT_GT(r.first_safe_tick, 0);
    EXPECT_LE(r.first_safe_tick - r.fault_tick, saturate ? 2 : 10 + 2);
    EXPECT_TRUE(any_has(r.fault_events, saturate ? "F/T sensor: saturated" : "F/T sensor: no frame"))
        << (r.fault_events.empty() ? "" : r.fault_events[0]);
    EXPECT_EQ(r.applied_at_end_Nm, 0.0);
  }
}

TEST(CanopenLoop, ADriveThatRefusesToEnableEndsTheRunBeforeItsFirstTickAndNoTorqueIsEverApplied) {
  const CanRun r = run_manus(1.0, {}, [](World& w) { w.robot->drive(1).set_refuse_enable(true); });
  EXPECT_EQ(r.result.reason, runtime::ExitReason::kDeviceError);
  EXPECT_EQ(r.ticks, 0);
  EXPECT_EQ(r.max_applied_Nm, 0.0);
  EXPECT_NE(r.device_text.find("CANopen bring-up failed: node 2: enable:"), std::string::npos) << r.device_text;
}

TEST(CanopenLoop, RandomFramesFloodingTheBusAreCountedAndTheRunGoesOnOrStopsSafely) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    std::uint64_t sent = 0;
    const CanRun r = run_manus(1.0, [&rng, &sent](World& w, int tick) {
      if (tick < 200 || tick >= 700) return false;  // 0.5 s of flood, 8 random frames per tick
      for (int n = 0; n < 8; ++n) {
        can::Frame f{};
        f.can_id = static_cast<std::uint32_t>(rng() % 0x800);
        // CAN has no sender authentication: a frame on the master's own identifiers (NMT, SYNC, the
        // drives' RPDOs and SDO requests) is the master's to any drive. The flood is another node's.
        const std::uint32_t id = f.can_id, node = id & 0x7F;
        if (id == 0x000 || id == 0x080 || ((id & 0x780) >= 0x200 && (id & 0x780) <= 0x500 && (id & 0x80) == 0 &&
                                           (node == 1 || node == 2)) ||
            id == 0x601 || id == 0x602) {
          continue;
        }
        f.len = static_cast<std::uint8_t>(rng() % 9);
        for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
        sent += w.stranger.send(f) == can::BusStatus::kOk ? 1U : 0U;
      }
      return false;
    });
    // most random frames are nobody's; the rest parse as a drive's or the sensor's and are taken (and judged)
    EXPECT_GT(sent, 100U);
    EXPECT_GT(r.foreign_frames, sent * 9 / 10) << "the flood reached the device and was counted";
    EXPECT_TRUE(r.result.reason == runtime::ExitReason::kCompleted || r.result.reason == runtime::ExitReason::kSafeMode ||
                r.result.reason == runtime::ExitReason::kDeviceError)
        << runtime::to_string(r.result.reason) << ": " << r.device_text;
    if (r.result.reason != runtime::ExitReason::kCompleted) {
      EXPECT_FALSE(r.fault_events.empty()) << "a safe stop says why";
      EXPECT_EQ(r.ticks_with_torque_after_safe, 0);
    }
    EXPECT_LE(r.max_unapproved_Nm, 1e-9) << "no garbage frame became a torque";
  }
}

}  // namespace
}  // namespace backdrive
