// The CANopen device (hal/canopen/canopen_device.hpp) behind the core Device
// interface, against simulated drives over the loopback bus: the `hal:`
// section and its refusals, the scaling both ways, the bus-load check, the
// bring-up of all drives at once, cyclic torque with SYNC, a failed bring-up
// (which drive, which step, no torque anywhere), the faults in operation as
// kError on the tick they are seen, and the shutdown. The test's clock is the
// world: letting time pass steps the simulated drives.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/canopen_device.hpp"
#include "backdrive/hal/canopen/sim_drive.hpp"

#include "alloc_counter.hpp"

#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>

namespace {

using namespace backdrive;
using namespace backdrive::hal;
using canopen::CanHalConfig;
using canopen::DriveScaling;

constexpr const char* kTwoDrives = R"(
hal:
  can_interface: vcan0
  bitrate: 1000000
  heartbeat_ms: 20
  heartbeat_timeout_s: 0.05
  pdo_timeout_s: 0.01
  drives:
    - {node: 1, counts_per_rev: 4096, gear_ratio: 10, rated_torque_Nm: 0.5}
    - {node: 2, counts_per_rev: 2000, lead_m: 0.004, rated_torque_Nm: 0.2, direction: -1, position_offset: 0.1}
)";

std::string what_of(const std::string& yaml) {
  try {
    (void)canopen::parse_can_hal_config(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(CanHalConfig, ReadsTheDrivesInJointOrder) {
  const CanHalConfig c = canopen::parse_can_hal_config(kTwoDrives, "test.yaml");
  EXPECT_TRUE(c.present);
  EXPECT_EQ(c.can_interface, "vcan0");
  ASSERT_EQ(c.drives.size(), 2U);
  EXPECT_EQ(c.drives[0].node, 1);
  EXPECT_NEAR(c.drives[0].joint_per_motor_rev, 2.0 * std::numbers::pi / 10.0, 1e-15);
  EXPECT_FALSE(c.drives[0].prismatic);
  EXPECT_TRUE(c.drives[1].prismatic);
  EXPECT_DOUBLE_EQ(c.drives[1].joint_per_motor_rev, 0.004);
  EXPECT_EQ(c.drives[1].direction, -1);
  EXPECT_FALSE(canopen::parse_can_hal_config("robot: {}\n", "test.yaml").present);
}

TEST(CanHalConfig, RefusesWhatCannotDriveARobot) {
  const std::string head = "hal:\n  drives:\n";
  EXPECT_NE(what_of(head + "    - {counts_per_rev: 1, gear_ratio: 1, rated_torque_Nm: 1}\n").find("hal.drives[0].node"),
            std::string::npos);
  EXPECT_NE(what_of(head + "    - {node: 1, counts_per_rev: 1, gear_ratio: 1, lead_m: 0.01, rated_torque_Nm: 1}\n")
                .find("exactly one of gear_ratio"),
            std::string::npos);
  EXPECT_NE(what_of(head + "    - {node: 1, counts_per_rev: 1, gear_ratio: 1, rated_torque_Nm: 1}\n"
                           "    - {node: 1, counts_per_rev: 1, gear_ratio: 1, rated_torque_Nm: 1}\n")
                .find("given to two drives"),
            std::string::npos);
  EXPECT_NE(what_of(head + "    - {node: 128, counts_per_rev: 1, gear_ratio: 1, rated_torque_Nm: 1}\n").find("node"),
            std::string::npos);
  EXPECT_NE(what_of(head + "    - {node: 1, counts_per_rev: 1, gear_ratio: 1}\n").find("rated_torque_Nm"),
            std::string::npos);
  EXPECT_NE(what_of("hal:\n  heartbeat_ms: 50\n  heartbeat_timeout_s: 0.04\n  drives:\n"
                    "    - {node: 1, counts_per_rev: 1, gear_ratio: 1, rated_torque_Nm: 1}\n")
                .find("longer than heartbeat_ms"),
            std::string::npos);
  EXPECT_NE(what_of("hal:\n  bitrate_kbit: 1000\n").find("bitrate_kbit"), std::string::npos);
  EXPECT_NE(what_of("hal:\n  can_interface: vcan0\n").find("hal.drives"), std::string::npos);
}

TEST(CanHalConfig, ScalingGoesBothWaysForBothJointKinds) {
  const CanHalConfig c = canopen::parse_can_hal_config(kTwoDrives, "test.yaml");
  const DriveScaling& rev = c.drives[0];
  // 10 motor revolutions of 4096 counts are one joint revolution
  EXPECT_NEAR(rev.joint_position(40960), 2.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(rev.joint_velocity(4096), 2.0 * std::numbers::pi / 10.0, 1e-12);
  // 1000 ‰ of 0.5 N·m through a 10:1 gear is 5 N·m at the joint
  EXPECT_NEAR(rev.joint_effort(1000.0), 5.0, 1e-12);
  EXPECT_EQ(rev.per_mille(5.0), 1000);
  EXPECT_EQ(rev.per_mille(-2.5), -500);
  EXPECT_EQ(rev.counts(std::numbers::pi), 20480);
  const DriveScaling& screw = c.drives[1];
  // a 4 mm lead against the joint's sense, 0.1 m at count 0: 2000 counts are −4 mm
  EXPECT_NEAR(screw.joint_position(2000), 0.1 - 0.004, 1e-15);
  EXPECT_NEAR(screw.joint_position(screw.counts(0.25)), 0.25, 0.004 / 2000);
  // F = 2π τ / lead: 0.2 N·m on a 4 mm lead is 314 N; against the joint's sense
  EXPECT_NEAR(screw.joint_effort(1000.0), -2.0 * std::numbers::pi * 0.2 / 0.004, 1e-9);
  EXPECT_EQ(screw.per_mille(-2.0 * std::numbers::pi * 0.2 / 0.004 / 2.0), 500);
  // no NaN ever reaches a drive, and the int16 cannot wrap
  EXPECT_EQ(rev.per_mille(std::nan("")), 0);
  EXPECT_EQ(rev.per_mille(1e12), 32767);
  EXPECT_EQ(rev.per_mille(-1e12), -32767);
  EXPECT_EQ(rev.per_mille(std::numeric_limits<double>::infinity()), 32767);
}

// The test's world: simulated drives on the loopback bus, stepped as time passes.
struct World final : canopen::CanClock {
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& master_port = bus.connect();
  can::LoopbackBus::Endpoint& port1 = bus.connect();
  can::LoopbackBus::Endpoint& port2 = bus.connect();
  canopen::SimDrive drive1{port1, canopen::SimDriveOptions{1, 100, 0xBD}};
  canopen::SimDrive drive2{port2, canopen::SimDriveOptions{2, 100, 0xBD}};
  double t = 0.0;
  int torque_while_disabled = 0;  // the largest |torque| a drive applied while the device was not active
  bool device_active = false;
  std::function<void()> after_step;  // another node's turn after the drives' (set outside the loop)

  World() {
    drive1.power_on(0.0);
    drive2.power_on(0.0);
  }
  double now_s() noexcept override { return t; }
  void wait_s(double seconds) noexcept override {
    t += seconds;
    drive1.step(t);
    drive2.step(t);
    if (after_step) after_step();
    note();
  }
  void note() {
    if (!device_active) {
      torque_while_disabled = std::max<int>(torque_while_disabled, std::abs(drive1.commanded_torque_per_mille()));
      torque_while_disabled = std::max<int>(torque_while_disabled, std::abs(drive2.commanded_torque_per_mille()));
    }
  }
};

using Device2 = canopen::CanopenDevice<2, 2>;

struct Rig {
  World world;
  CanHalConfig config = canopen::parse_can_hal_config(kTwoDrives, "test.yaml");
  std::unique_ptr<Device2> device;
  Device2::MeasurementT m;

  Rig() { device = std::make_unique<Device2>(world.master_port, config, 0.001, world); }
  /// One 1 ms tick as the loop does it: read, (the law), write, and the time to the next tick.
  hal::Status tick(const Vector<2>& torque) {
    const hal::Status r = device->read(m);
    Device2::CommandT cmd;
    cmd.joint_torque = torque;
    (void)device->write(cmd);
    world.wait_s(0.001);
    return r;
  }
};

TEST(CanopenDevice, RefusesDrivesThatDoNotMatchTheJointsAndACycleTheBusCannotCarry) {
  World w;
  const CanHalConfig two = canopen::parse_can_hal_config(kTwoDrives, "test.yaml");
  try {
    canopen::CanopenDevice<3, 3> d(w.master_port, two, 0.001, w);
    FAIL() << "three joints on two drives";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gives 2 drives; the robot has 3 joints"), std::string::npos) << e.what();
  }
  // Three drives at 1 kHz: a SYNC, 6 frames of 4 bytes, 3 of 8 and 3 heartbeats: 1225 µs worst case in 1000 µs.
  CanHalConfig three = two;
  three.drives.push_back(two.drives[0]);
  three.drives.back().node = 3;
  try {
    canopen::CanopenDevice<3, 3> d(w.master_port, three, 0.001, w);
    FAIL() << "a 1 kHz cycle for three drives on one classic bus";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("3 drives at 1000 Hz"), std::string::npos) << what;
    EXPECT_NE(what.find("take 1225 us of each 1000 us cycle"), std::string::npos) << what;
    EXPECT_NE(what.find("CAN FD"), std::string::npos) << what;
  }
  canopen::CanopenDevice<3, 3> at_500_hz(w.master_port, three, 0.002, w);
  EXPECT_NEAR(at_500_hz.bus_load().worst_case_fraction, 1225e-6 / 0.002, 1e-9);
  // Two drives at 1 kHz fit: 55 + 4·95 + 2·135 + 2·65 = 835 µs worst case, 695 µs without stuffing.
  const Device2 d(w.master_port, two, 0.001, w);
  EXPECT_NEAR(d.bus_load().worst_case_s, 835e-6, 1e-12);
  EXPECT_NEAR(d.bus_load().nominal_s, 695e-6, 1e-12);
}

TEST(CanopenDevice, BringsUpEveryDriveThenCarriesTorqueAndTheJointsBothWays) {
  Rig r;
  EXPECT_EQ(r.device->configure(), hal::Status::kOk);
  EXPECT_FALSE(r.device->active());
  // not active: write sends nothing, so no drive applies anything
  Device2::CommandT push;
  push.joint_torque << 5.0, 100.0;
  EXPECT_EQ(r.device->write(push), hal::Status::kOk);
  EXPECT_EQ(r.world.master_port.counters().sent, 0U);
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  EXPECT_LT(r.world.t, 0.1) << "the bring-up takes a few dozen cycles";
  EXPECT_EQ(r.world.torque_while_disabled, 0);
  r.world.device_active = true;
  EXPECT_TRUE(r.device->active());
  EXPECT_EQ(r.world.drive1.state(), canopen::DriveState::kOperationEnabled);
  EXPECT_EQ(r.world.drive2.state(), canopen::DriveState::kOperationEnabled);
  // the plant's side: joint 1 at π/2 turning at 1 rad/s, joint 2 at 0.2 m
  const DriveScaling& s1 = r.config.drives[0];
  const DriveScaling& s2 = r.config.drives[1];
  r.world.drive1.set_actual(s1.counts(std::numbers::pi / 2), static_cast<std::int32_t>(std::lround(1.0 / s1.joint_velocity(1))), 0);
  r.world.drive2.set_actual(s2.counts(0.2), 0, 0);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.tick(Vector<2>(2.5, -31.4159)), hal::Status::kOk) << r.device->status_text();
  EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 500);   // 2.5 N·m / (0.5 N·m · 10)
  EXPECT_EQ(r.world.drive2.commanded_torque_per_mille(), 100);   // −31.4 N against the sense: +10 %
  EXPECT_NEAR(r.m.joint_position[0], std::numbers::pi / 2, 2.0 * std::numbers::pi / 40960);
  EXPECT_NEAR(r.m.joint_velocity[0], 1.0, 1e-3);
  EXPECT_NEAR(r.m.joint_position[1], 0.2, 0.004 / 2000);
  EXPECT_TRUE(r.m.has_joint_velocity);
  EXPECT_GT(r.m.device_time_ns, 0);
  EXPECT_STREQ(r.device->status_text(), "");
  // the drive's own clamp: 10 N·m at joint 1 asks 2000 ‰, the yaml allows 1000
  (void)r.tick(Vector<2>(10.0, 0.0));
  EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 1000);
  // a NaN command never reaches a drive as anything but zero
  (void)r.tick(Vector<2>(std::nan(""), 0.0));
  EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 0);
  // shutdown: both drives disabled, NMT pre-operational, no torque
  EXPECT_EQ(r.device->deactivate(), hal::Status::kOk);
  r.world.device_active = false;
  r.world.wait_s(0.001);
  EXPECT_FALSE(r.device->active());
  EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 0);
  EXPECT_EQ(r.world.drive2.commanded_torque_per_mille(), 0);
  EXPECT_EQ(r.world.drive1.nmt(), canopen::NmtState::kPreOperational);
  EXPECT_NE(r.world.drive2.state(), canopen::DriveState::kOperationEnabled);
  // and after it, write sends nothing again
  const auto sent = r.world.master_port.counters().sent;
  (void)r.tick(Vector<2>(2.5, 0.0));
  EXPECT_EQ(r.world.master_port.counters().sent, sent);
  EXPECT_EQ(r.world.torque_while_disabled, 0);
}

TEST(CanopenDevice, AFailedBringUpSaysWhichDriveWhichStepAndWhyAndNoDriveGetsTorque) {
  Rig r;
  r.world.drive2.set_refuse_enable(true);
  ASSERT_EQ(r.device->activate(), hal::Status::kError);
  const std::string what = r.device->status_text();
  EXPECT_NE(what.find("CANopen bring-up failed: node 2: enable:"), std::string::npos) << what;
  EXPECT_NE(what.find("switch on disabled"), std::string::npos) << what;
  EXPECT_NE(what.find("every drive is told to disable"), std::string::npos) << what;
  EXPECT_FALSE(r.device->active());
  // drive 1 had enabled; it is disabled again, by frames a real drive acts on: the
  // disable RPDO, the SYNC that applies it (the SimDrive applies RPDOs only at SYNC),
  // and NMT pre-operational
  r.world.wait_s(0.001);
  EXPECT_NE(r.world.drive1.state(), canopen::DriveState::kOperationEnabled);
  EXPECT_EQ(r.world.drive1.nmt(), canopen::NmtState::kPreOperational);
  EXPECT_EQ(r.world.drive2.nmt(), canopen::NmtState::kPreOperational);
  EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 0);
  EXPECT_EQ(r.world.torque_while_disabled, 0);
  EXPECT_EQ(r.device->drive(0).phase(), canopen::DriveMaster::Phase::kStopped);
  EXPECT_NE(std::string(r.device->drive(0).text()).find("another drive failed"), std::string::npos);
  // a read after a failed bring-up is an error, and a write sends nothing
  EXPECT_EQ(r.tick(Vector<2>(2.5, 2.5)), hal::Status::kError);
  EXPECT_EQ(r.world.torque_while_disabled, 0);
  // the operator fixes the drive and tries again: it comes up
  r.world.drive2.set_refuse_enable(false);
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  EXPECT_EQ(r.tick(Vector<2>::Zero()), hal::Status::kOk);
}

TEST(CanopenDevice, ADriveAbsentFromTheBusFailsTheBringUpAtItsBootUp) {
  World w;
  CanHalConfig c = canopen::parse_can_hal_config(kTwoDrives, "test.yaml");
  c.drives[1].node = 7;  // no drive answers as node 7
  Device2 d(w.master_port, c, 0.001, w);
  ASSERT_EQ(d.activate(), hal::Status::kError);
  EXPECT_NE(std::string(d.status_text()).find("node 7: boot-up: no boot-up message within 1000 ms"), std::string::npos)
      << d.status_text();
  EXPECT_EQ(w.torque_while_disabled, 0);
}

TEST(CanopenDevice, APauseInTheSyncsBeforeTheFirstTickIsNotALostDrive) {
  // The loop starts its thread, locks memory and so on between activate() and the
  // first tick: no SYNC is sent, so no TPDO is owed (seen on the VM's real stack).
  Rig r;
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  r.world.wait_s(0.03);  // the drives' heartbeats go on (period 20 ms, consumer 50 ms)
  EXPECT_EQ(r.tick(Vector<2>::Zero()), hal::Status::kOk) << r.device->status_text();
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.tick(Vector<2>::Zero()), hal::Status::kOk) << r.device->status_text();
}

TEST(CanopenDevice, ReadAndWriteAllocateNothingAlsoWhenADriveFaults) {
  Rig r;
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  namespace alloc = backdrive::test::alloc;
  const long before = alloc::count.load();
  alloc::all_threads.store(true);
  for (int k = 0; k < 200; ++k) {
    if (k == 100) r.world.drive1.raise_fault(0x2310);  // the fault path too: its text, the stop
    (void)r.tick(Vector<2>(0.3 * std::sin(0.05 * k), -2.0));
  }
  alloc::all_threads.store(false);
  EXPECT_EQ(alloc::count.load() - before, 0) << "allocations in 200 ticks of read, write and the simulated drives";
  EXPECT_NE(std::string(r.device->status_text()).find("EMCY 2310h"), std::string::npos);
}

TEST(CanopenDevice, ReadAndWriteAllocateNothingWithAnFtSensorAlsoWhenItLosesFramesAndSaturates) {
  // The sensor of hal.ft_sensor (ft_sensor.hpp) on a fourth endpoint, answering each SYNC as a TPDO does.
  World w;
  CanHalConfig c = canopen::parse_can_hal_config(
      std::string(kTwoDrives) + "  max_bus_load: 0.98\n  ft_sensor: {force_id: 0x1A5, counts_per_N: 20, axes: [-y, x]}\n",
      "test.yaml");
  can::LoopbackBus::Endpoint& sensor_port = w.bus.connect();
  Device2 d(w.master_port, c, 0.001, w);
  std::uint64_t syncs = 0;
  std::uint8_t seq = 0;
  std::uint8_t status = 0;
  int k = 0;
  w.after_step = [&] {
    if (w.drive1.syncs() == syncs) return;
    syncs = w.drive1.syncs();  // the sensor's answer to this SYNC
    canopen::FtFrame f;
    f.counts[0] = static_cast<std::int16_t>(10 * k);
    f.counts[1] = -40;
    f.sequence = seq++;
    f.status = status;
    if (k != 50 && k != 51) (void)sensor_port.send(canopen::encode_ft_frame(0x1A5, f));  // two lost
  };
  Device2::MeasurementT m;
  auto tick = [&](int tick_index) {
    k = tick_index;
    const hal::Status st = d.read(m);
    (void)d.write(Device2::CommandT{});
    w.wait_s(0.001);
    return st;
  };
  ASSERT_EQ(d.activate(), hal::Status::kOk) << d.status_text();
  for (int i = 0; i < 5; ++i) ASSERT_EQ(tick(i), hal::Status::kOk) << d.status_text();
  const std::uint64_t foreign = d.foreign_frames();  // the bring-up's early PDOs
  namespace alloc = backdrive::test::alloc;
  const long before = alloc::count.load();
  alloc::all_threads.store(true);
  int errors = 0;
  std::uint64_t foreign_until_the_fault = 0;  // after it the stopped drives' PDOs are foreign
  for (int i = 5; i < 205; ++i) {
    if (i == 150) {
      status = canopen::kFtStatusOverload;
      foreign_until_the_fault = d.foreign_frames();
    }
    errors += tick(i) == hal::Status::kOk ? 0 : 1;
  }
  alloc::all_threads.store(false);
  EXPECT_EQ(alloc::count.load() - before, 0) << "allocations in 200 ticks of read and write with an F/T sensor";
  EXPECT_TRUE(m.has_force);
  EXPECT_DOUBLE_EQ(m.force_sensor[0], 2.0);  // −Fy: 40 counts at 20 per newton
  EXPECT_EQ(d.sensor_lost_frames(), 2U);
  EXPECT_EQ(foreign_until_the_fault, foreign) << "the sensor's frames are not foreign";
  EXPECT_EQ(errors, 205 - 151) << "from the read of the first frame with the overload bit";
  EXPECT_NE(std::string(d.status_text()).find("F/T sensor: saturated"), std::string::npos) << d.status_text();
}

TEST(CanopenDevice, RandomFramesOnTheBusAreCountedAndEndInAContinuedRunOrASafeStop) {
  // The loopback twin of the VM's cangen flood, seeded: 40 runs, each with 30 random frames
  // (any identifier, length, data) per tick for 200 ticks, among them NMT, SYNC, EMCY and the
  // drives' own identifiers. Whatever they do, read() returns kOk with finite joints, or kError
  // with its reason; after a kError no drive applies torque; nothing crashes.
  std::mt19937 rng(20261218);
  int continued = 0, stopped = 0;
  for (int run = 0; run < 40; ++run) {
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
    can::LoopbackBus::Endpoint& noise = r.world.bus.connect();
    bool failed = false;
    for (int k = 0; k < 200; ++k) {
      for (int i = 0; i < 30; ++i) {
        can::Frame f{};
        f.can_id = rng() % 0x800;
        f.len = static_cast<std::uint8_t>(rng() % 9);
        for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
        (void)noise.send(f);
      }
      const hal::Status st = r.tick(Vector<2>(1.0, -1.0));
      if (st == hal::Status::kOk) {
        ASSERT_FALSE(failed) << "an error latches";
        ASSERT_TRUE(r.m.joint_position.allFinite());
        ASSERT_TRUE(r.m.joint_velocity.allFinite());
      } else {
        ASSERT_STRNE(r.device->status_text(), "") << "a stop says why";
        if (failed) {  // the tick after the error: every drive's torque is off
          EXPECT_EQ(r.world.drive1.commanded_torque_per_mille(), 0) << r.device->status_text();
          EXPECT_EQ(r.world.drive2.commanded_torque_per_mille(), 0) << r.device->status_text();
        }
        failed = true;
      }
      // drain the noise endpoint's own queue (it hears the master and drives too)
      can::Frame sink{};
      while (noise.receive(sink) == can::BusStatus::kOk) {
      }
    }
    EXPECT_GT(r.device->foreign_frames(), 0U);
    (failed ? stopped : continued) += 1;
  }
  std::printf("[flood] 40 seeded runs: %d continued to the end, %d stopped safely\n", continued, stopped);
  EXPECT_EQ(continued + stopped, 40);
}

TEST(CanopenDevice, FaultsInOperationAreAnErrorOnTheTickTheyAreSeen) {
  {  // a heartbeat that stops: within the consumer time (50 ms) plus one tick
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
    for (int k = 0; k < 30; ++k) ASSERT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kOk);
    r.world.drive2.set_heartbeat_silent(true);
    const double silent_since = r.world.t;
    int ticks = 0;
    while (r.tick(Vector<2>(1.0, 0.0)) == hal::Status::kOk && ticks < 500) ++ticks;
    const double detected_after = r.world.t - silent_since;
    // the last heartbeat came at most one period (20 ms, the master's 1017h) before the silence
    EXPECT_LE(detected_after, 0.05 + 0.0015) << "the consumer time after the last heartbeat, plus a tick";
    EXPECT_GE(detected_after, 0.05 - 0.02 - 0.0005);
    EXPECT_NE(std::string(r.device->status_text()).find("node 2: heartbeat lost"), std::string::npos)
        << r.device->status_text();
    EXPECT_EQ(r.world.drive2.commanded_torque_per_mille(), 0) << "the lost drive's master disabled it";
    // it stays an error
    EXPECT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kError);
  }
  {  // an EMCY: on the next read
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kOk);
    r.world.drive1.raise_fault(0x2310);  // continuous over-current
    r.world.wait_s(0.0);
    EXPECT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kError);
    EXPECT_NE(std::string(r.device->status_text()).find("node 1: EMCY 2310h"), std::string::npos)
        << r.device->status_text();
    // one drive lost is the robot lost: the healthy drive's torque goes off too
    (void)r.tick(Vector<2>(1.0, 1.0));
    EXPECT_EQ(r.world.drive2.commanded_torque_per_mille(), 0);
    EXPECT_NE(r.world.drive2.state(), canopen::DriveState::kOperationEnabled);
  }
  {  // bus-off, as the controller reports it (an error frame): an error, with its text
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kOk);
    can::Frame bus_off{};
    bus_off.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    bus_off.len = CAN_ERR_DLC;
    ASSERT_EQ(r.world.port2.send(bus_off), can::BusStatus::kOk);
    EXPECT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kError);
    EXPECT_NE(std::string(r.device->status_text()).find("CAN bus-off"), std::string::npos) << r.device->status_text();
    EXPECT_TRUE(r.device->bus_errors().bus_off);
  }
  {  // a send that fails (the transmit queue full): an error that says so
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kOk);
    r.world.master_port.set_tx_budget(1);
    (void)r.tick(Vector<2>(1.0, 0.0));
    EXPECT_NE(std::string(r.device->status_text()).find("CAN send failed"), std::string::npos) << r.device->status_text();
    EXPECT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kError);
    EXPECT_GE(r.device->send_failures(), 1U);
  }
  {  // all of a drive's PDOs lost (its bus connector pulled): within pdo_timeout (10 ms) plus a tick
    Rig r;
    ASSERT_EQ(r.device->activate(), hal::Status::kOk);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(r.tick(Vector<2>(1.0, 0.0)), hal::Status::kOk);
    r.world.port1.set_tx_budget(0);
    int ticks = 0;
    while (r.tick(Vector<2>(1.0, 0.0)) == hal::Status::kOk && ticks < 100) ++ticks;
    EXPECT_LE(ticks, 12);
    EXPECT_NE(std::string(r.device->status_text()).find("node 1: no status PDO"), std::string::npos)
        << r.device->status_text();
  }
}

}  // namespace
