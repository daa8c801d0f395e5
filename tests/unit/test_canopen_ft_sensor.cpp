// The F/T sensor on CAN (hal/canopen/ft_sensor.hpp, issue 11): the frame
// layout and its decoder, the sequence counter, the receiver's scaling, axes
// and faults, the `hal.ft_sensor` section and its refusals, and the CAN
// device with the simulated MIT-MANUS (SimCanRobot) playing its drives and
// its sensor over the loopback bus: the force read is the plant's, lost
// frames are counted, a silent or saturated sensor is kError with its text,
// the bus-load check counts the sensor's frame, and nothing allocates.

#include <Eigen/Geometry>  // cross() in hal/sim/environment.hpp

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/canopen_device.hpp"
#include "backdrive/hal/canopen/ft_sensor.hpp"
#include "backdrive/hal/canopen/sim_can_robot.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/system.hpp"

#include "alloc_counter.hpp"
#include "process.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

namespace {

using namespace backdrive;
using namespace backdrive::hal;
using canopen::CanHalConfig;
using canopen::FtFrame;
using canopen::FtSensorConfig;
using canopen::FtSensorReceiver;
using canopen::FtSequence;

constexpr const char* kDrives = R"(
hal:
  bitrate: 1000000
  max_bus_load: 0.98
  pdo_timeout_s: 0.01
  drives:
    - {node: 1, counts_per_rev: 4096, gear_ratio: 10, rated_torque_Nm: 0.5}
    - {node: 2, counts_per_rev: 4096, gear_ratio: 10, rated_torque_Nm: 0.5}
)";

CanHalConfig parse(const std::string& ft_section) {
  return canopen::parse_can_hal_config(std::string(kDrives) + ft_section, "test.yaml");
}

std::string what_of(const std::string& ft_section) {
  try {
    (void)parse(ft_section);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

FtSensorConfig sensor(const std::string& ft_section) { return parse(ft_section).ft_sensor; }

can::Frame frame(std::uint32_t id, std::int16_t x, std::int16_t y, std::int16_t z, std::uint8_t seq, std::uint8_t status = 0) {
  FtFrame f;
  f.counts[0] = x;
  f.counts[1] = y;
  f.counts[2] = z;
  f.sequence = seq;
  f.status = status;
  return canopen::encode_ft_frame(id, f);
}

// --- the frame ------------------------------------------------------------------------------

TEST(FtSensorFrame, IsThreeLittleEndianInt16ThenTheCounterThenTheStatus) {
  const can::Frame f = frame(0x1A5, 1000, -2, 0x1234, 7, 0x01);
  EXPECT_EQ(f.can_id, 0x1A5U);
  ASSERT_EQ(f.len, 8);
  const std::uint8_t expected[8] = {0xE8, 0x03, 0xFE, 0xFF, 0x34, 0x12, 0x07, 0x01};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], expected[i]) << "byte " << i;
  FtFrame v;
  ASSERT_TRUE(canopen::decode_ft_frame(f, 0x1A5, v));
  EXPECT_EQ(v.counts[0], 1000);
  EXPECT_EQ(v.counts[1], -2);
  EXPECT_EQ(v.counts[2], 0x1234);
  EXPECT_EQ(v.sequence, 7);
  EXPECT_EQ(v.status, 0x01);
}

TEST(FtSensorFrame, AnotherIdentifierLengthOrKindIsNotTheSensorsFrame) {
  FtFrame v;
  can::Frame f = frame(0x1A5, 1, 2, 3, 0);
  EXPECT_FALSE(canopen::decode_ft_frame(f, 0x1A6, v));
  for (const std::uint8_t len : {0, 6, 7}) {
    can::Frame g = f;
    g.len = len;
    EXPECT_FALSE(canopen::decode_ft_frame(g, 0x1A5, v)) << "length " << int(len);
  }
  can::Frame rtr = f;
  rtr.can_id |= CAN_RTR_FLAG;
  EXPECT_FALSE(canopen::decode_ft_frame(rtr, 0x1A5, v));
  can::Frame ext = f;
  ext.can_id |= CAN_EFF_FLAG;
  EXPECT_FALSE(canopen::decode_ft_frame(ext, 0x1A5, v));
}

TEST(FtSensorFrame, CountsAreRoundedClampedAndNeverANumberTheyCannotHold) {
  bool out = false;
  EXPECT_EQ(canopen::ft_counts(1.26, 20.0, out), 25);  // 25.2
  EXPECT_EQ(canopen::ft_counts(-1.23, 20.0, out), -25);  // −24.6
  EXPECT_FALSE(out);
  EXPECT_EQ(canopen::ft_counts(1638.35, 20.0, out), 32767);
  EXPECT_FALSE(out) << "32767 itself fits";
  EXPECT_EQ(canopen::ft_counts(1700.0, 20.0, out), 32767);
  EXPECT_TRUE(out);
  out = false;
  EXPECT_EQ(canopen::ft_counts(-1e9, 20.0, out), -32767);
  EXPECT_TRUE(out);
  out = false;
  EXPECT_EQ(canopen::ft_counts(std::nan(""), 20.0, out), 0);
  EXPECT_TRUE(out);
}

// --- the sequence counter ---------------------------------------------------------------------

TEST(FtSensorSequence, AGapCountsLostFramesARepeatADuplicateAndTheWrapIsNoGap) {
  FtSequence s;
  EXPECT_EQ(s.accept(250), FtSequence::Verdict::kFirst);
  EXPECT_EQ(s.accept(251), FtSequence::Verdict::kNext);
  EXPECT_EQ(s.accept(254), FtSequence::Verdict::kGap);  // 252, 253 lost
  EXPECT_EQ(s.lost(), 2U);
  EXPECT_EQ(s.accept(255), FtSequence::Verdict::kNext);
  EXPECT_EQ(s.accept(0), FtSequence::Verdict::kNext) << "255 -> 0 is the next frame";
  EXPECT_EQ(s.accept(0), FtSequence::Verdict::kDuplicate);
  EXPECT_EQ(s.duplicates(), 1U);
  EXPECT_EQ(s.accept(3), FtSequence::Verdict::kGap);  // 1, 2 lost
  EXPECT_EQ(s.accept(1), FtSequence::Verdict::kGap) << "a counter behind is 253 lost frames, mod 256";
  EXPECT_EQ(s.lost(), 2U + 2U + 253U);
  s.accept(254);
  EXPECT_EQ(s.accept(2), FtSequence::Verdict::kGap);  // 255, 0, 1 across the wrap
  EXPECT_EQ(s.lost(), 2U + 2U + 253U + 252U + 3U);
  s.restart();
  EXPECT_EQ(s.accept(100), FtSequence::Verdict::kFirst) << "a new activation starts afresh";
  EXPECT_EQ(s.lost(), 509U + 3U) << "the counts go on";
}

// --- the receiver -----------------------------------------------------------------------------

TEST(FtSensorReceiver, ScalesAndMapsTheAxesWithTheirSigns) {
  FtSensorReceiver r(sensor("  ft_sensor: {force_id: 0x1A5, counts_per_N: 20, axes: [-y, x]}\n"));
  EXPECT_EQ(r.components(), 2);
  EXPECT_EQ(r.component(0), 0.0) << "no frame yet";
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 100, -40, 7, 0), 0.0));
  EXPECT_DOUBLE_EQ(r.component(0), 2.0);  // −Fy = −(−40 / 20)
  EXPECT_DOUBLE_EQ(r.component(1), 5.0);  // Fx = 100 / 20
  Vector<2> f;
  r.task_force(f);
  EXPECT_DOUBLE_EQ(f[0], 2.0);
  EXPECT_DOUBLE_EQ(f[1], 5.0);
  // the extremes stay finite and within ±32767 counts
  ASSERT_TRUE(r.on_frame(frame(0x1A5, -32768, 32767, 0, 1), 0.001));
  EXPECT_DOUBLE_EQ(r.component(0), -32767.0 / 20.0);
  EXPECT_DOUBLE_EQ(r.component(1), -32768.0 / 20.0);
  EXPECT_EQ(r.frames(), 2U);
  EXPECT_EQ(r.lost_frames(), 0U);
}

TEST(FtSensorReceiver, ASixAxisSensorHasATorqueFrameOfItsOwn) {
  FtSensorReceiver r(sensor("  ft_sensor: {force_id: 0x1A5, torque_id: 0x1A6, counts_per_N: 10, counts_per_Nm: 1000,\n"
                            "              axes: [x, y, z, tx, -ty, tz]}\n"));
  EXPECT_EQ(r.frames_per_sync(), 2);
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 10, 20, -30, 0), 0.0));
  ASSERT_TRUE(r.on_frame(frame(0x1A6, 500, 250, -125, 0), 0.0));
  Vector<6> w;
  r.task_force(w);
  EXPECT_DOUBLE_EQ(w[0], 1.0);
  EXPECT_DOUBLE_EQ(w[1], 2.0);
  EXPECT_DOUBLE_EQ(w[2], -3.0);
  EXPECT_DOUBLE_EQ(w[3], 0.5);
  EXPECT_DOUBLE_EQ(w[4], -0.25);
  EXPECT_DOUBLE_EQ(w[5], -0.125);
  // each frame kind has its own counter
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 0, 0, 0, 1), 0.001));
  ASSERT_TRUE(r.on_frame(frame(0x1A6, 0, 0, 0, 3), 0.001));
  EXPECT_EQ(r.lost_frames(), 2U);
}

TEST(FtSensorReceiver, AWrongLengthIsNotTakenAndADuplicateIsNotFresh) {
  FtSensorReceiver r(sensor("  ft_sensor: {force_id: 0x1A5, counts_per_N: 20, axes: [x, y]}\n"));
  can::Frame short_frame = frame(0x1A5, 1, 1, 1, 0);
  short_frame.len = 7;
  EXPECT_FALSE(r.on_frame(short_frame, 0.0));
  EXPECT_FALSE(r.on_frame(frame(0x1A4, 1, 1, 1, 0), 0.0));
  EXPECT_EQ(r.malformed_frames(), 1U);
  EXPECT_EQ(r.frames(), 0U);
  char why[256] = "";
  r.note_sync(0.0);
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 20, 40, 0, 9), 0.0005));
  r.note_sync(0.001);
  // a sender that repeats its last frame: counted, its data ignored, and the SYNC still unanswered
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 999, 999, 0, 9), 0.0015));
  EXPECT_EQ(r.duplicate_frames(), 1U);
  EXPECT_DOUBLE_EQ(r.component(0), 1.0);
  EXPECT_TRUE(r.check(0.0105, why, sizeof why)) << why;
  EXPECT_FALSE(r.check(0.0112, why, sizeof why));
  EXPECT_NE(std::string(why).find("F/T sensor: no frame for 10 ms (timeout 10 ms; force frame 1A5h"), std::string::npos) << why;
}

TEST(FtSensorReceiver, ASyncUnansweredBeyondTheTimeoutOrAStatusBitIsAFault) {
  FtSensorReceiver r(sensor("  ft_sensor: {force_id: 0x1A5, counts_per_N: 20, axes: [x, y], timeout_s: 0.005}\n"));
  char why[256] = "";
  EXPECT_TRUE(r.check(100.0, why, sizeof why)) << "no SYNC sent: nothing owed (a pause before the first tick)";
  r.note_sync(1.0);
  r.note_sync(1.001);  // still owed since the first
  EXPECT_TRUE(r.check(1.005, why, sizeof why));
  EXPECT_FALSE(r.check(1.006, why, sizeof why));
  EXPECT_STREQ(why, "F/T sensor: no frame for 6 ms (timeout 5 ms; force frame 1A5h, 0 frames lost before)");
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 0, 0, 0, 0), 1.0065));
  EXPECT_TRUE(r.check(1.007, why, sizeof why));
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 32767, 0, 0, 1, canopen::kFtStatusOverload), 1.008));
  EXPECT_FALSE(r.check(1.008, why, sizeof why));
  EXPECT_STREQ(why, "F/T sensor: saturated (overload bit of the force frame 1A5h, status 01h)");
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 0, 0, 0, 2, canopen::kFtStatusSensorError), 1.009));
  EXPECT_FALSE(r.check(1.009, why, sizeof why));
  EXPECT_NE(std::string(why).find("the sensor reports an error"), std::string::npos) << why;
  ASSERT_TRUE(r.on_frame(frame(0x1A5, 0, 0, 0, 3, 0x80), 1.010));
  EXPECT_TRUE(r.check(1.010, why, sizeof why)) << "a reserved bit is not a fault: " << why;
}

// --- the yaml ---------------------------------------------------------------------------------

TEST(FtSensorConfig, ReadsTheSectionWithItsDefaults) {
  EXPECT_FALSE(canopen::parse_can_hal_config(kDrives, "test.yaml").ft_sensor.present);
  const FtSensorConfig c = sensor("  ft_sensor: {force_id: 0x1A5, counts_per_N: 20, axes: [-y, x]}\n");
  EXPECT_TRUE(c.present);
  EXPECT_EQ(c.force_id, 0x1A5U);
  EXPECT_EQ(c.torque_id, -1);
  EXPECT_DOUBLE_EQ(c.counts_per_N, 20.0);
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_EQ(c.axes[0].source, 1);
  EXPECT_EQ(c.axes[0].sign, -1);
  EXPECT_EQ(c.axes[1].source, 0);
  EXPECT_EQ(c.axes[1].sign, 1);
  EXPECT_DOUBLE_EQ(c.timeout_s, 0.01) << "pdo_timeout_s";
  EXPECT_TRUE(c.synchronous);
  EXPECT_EQ(c.frames_per_cycle(), 1);
  const FtSensorConfig d = sensor("  ft_sensor: {force_id: 421, torque_id: 0x1a6, counts_per_N: 5, counts_per_Nm: 200,\n"
                                  "              axes: [x, y, tz], timeout_s: 0.004}\n");
  EXPECT_EQ(d.force_id, 421U);
  EXPECT_EQ(d.torque_id, 0x1A6);
  EXPECT_DOUBLE_EQ(d.counts_per_Nm, 200.0);
  EXPECT_EQ(d.axes[2].source, 5);
  EXPECT_DOUBLE_EQ(d.timeout_s, 0.004);
  EXPECT_EQ(d.frames_per_cycle(), 2);
  // the shipped MIT-MANUS
  const CanHalConfig manus = canopen::load_can_hal_config(backdrive::test::source_path("robots/manus.yaml"));
  EXPECT_TRUE(manus.ft_sensor.present);
  EXPECT_EQ(manus.ft_sensor.force_id, 0x1A5U);
  EXPECT_DOUBLE_EQ(manus.ft_sensor.counts_per_N, 20.0);
}

TEST(FtSensorConfig, EachBadFieldIsRefusedByName) {
  const std::string ok_rest = "counts_per_N: 20, axes: [x, y]";
  const struct {
    std::string section;
    std::string element;
    std::string problem;
  } cases[] = {
      {"{counts_per_N: 20, axes: [x, y]}", "hal.ft_sensor.force_id", "missing"},
      {"{force_id: 0x800, " + ok_rest + "}", "hal.ft_sensor.force_id", "outside the 11-bit identifiers"},
      {"{force_id: 0, " + ok_rest + "}", "hal.ft_sensor.force_id", "outside the 11-bit identifiers"},
      {"{force_id: 0x1G5, " + ok_rest + "}", "hal.ft_sensor.force_id", "expected an 11-bit CAN identifier"},
      {"{force_id: 0x181, " + ok_rest + "}", "hal.ft_sensor.force_id", "181h is the TPDO1 of node 1"},
      {"{force_id: 0x702, " + ok_rest + "}", "hal.ft_sensor.force_id", "702h is the heartbeat of node 2"},
      {"{force_id: 0x080, " + ok_rest + "}", "hal.ft_sensor.force_id", "080h is the SYNC"},
      {"{force_id: 0x1A5, torque_id: 0x1A5, counts_per_Nm: 1, " + ok_rest + "}", "hal.ft_sensor.torque_id",
       "is force_id too"},
      {"{force_id: 0x1A5, torque_id: 0x282, counts_per_Nm: 1, " + ok_rest + "}", "hal.ft_sensor.torque_id",
       "TPDO2 of node 2"},
      {"{force_id: 0x1A5, axes: [x, y]}", "hal.ft_sensor.counts_per_N", "missing"},
      {"{force_id: 0x1A5, counts_per_N: -20, axes: [x, y]}", "hal.ft_sensor.counts_per_N", "outside"},
      {"{force_id: 0x1A5, counts_per_Nm: 100, " + ok_rest + "}", "hal.ft_sensor.counts_per_Nm", "torque_id"},
      {"{force_id: 0x1A5, torque_id: 0x1A6, " + ok_rest + "}", "hal.ft_sensor.counts_per_Nm", "missing"},
      {"{force_id: 0x1A5, counts_per_N: 20}", "hal.ft_sensor.axes", "missing"},
      {"{force_id: 0x1A5, counts_per_N: 20, axes: []}", "hal.ft_sensor.axes", "1 to 6 sensor axes"},
      {"{force_id: 0x1A5, counts_per_N: 20, axes: x}", "hal.ft_sensor.axes", "1 to 6 sensor axes"},
      {"{force_id: 0x1A5, counts_per_N: 20, axes: [x, w]}", "hal.ft_sensor.axes[1]", "'w': expected a sensor axis"},
      {"{force_id: 0x1A5, counts_per_N: 20, axes: [x, -x]}", "hal.ft_sensor.axes[1]", "given twice"},
      {"{force_id: 0x1A5, counts_per_N: 20, axes: [x, tz]}", "hal.ft_sensor.axes[1]", "it needs torque_id"},
      {"{force_id: 0x1A5, " + ok_rest + ", timeout_s: 0}", "hal.ft_sensor.timeout_s", "outside"},
      {"{force_id: 0x1A5, " + ok_rest + ", synchronous: false}", "hal.ft_sensor.synchronous", "not built yet"},
      {"{force_id: 0x1A5, " + ok_rest + ", synchronous: yes}", "hal.ft_sensor.synchronous", ""},
      {"{force_id: 0x1A5, " + ok_rest + ", rate_hz: 1000}", "hal.ft_sensor.rate_hz", ""},
  };
  for (const auto& c : cases) {
    const std::string what = what_of("  ft_sensor: " + c.section + "\n");
    EXPECT_NE(what.find("test.yaml"), std::string::npos) << c.section << ": " << what;
    EXPECT_NE(what.find(c.element), std::string::npos) << c.section << ": " << what;
    EXPECT_NE(what.find(c.problem), std::string::npos) << c.section << ": " << what;
  }
}

// --- the device and the simulated robot ---------------------------------------------------------

using Manus = robots::FiveBar;
using ManusSim = canopen::SimCanRobot<Manus>;
using ManusDevice = canopen::CanopenDevice<Manus::kDof, Manus::kTaskDim>;

/// MIT-MANUS as shipped (robots/manus.yaml: its plant, its hal: section with the F/T sensor),
/// its drives and sensor played by SimCanRobot on the loopback bus, stepped as time passes.
struct ManusWorld final : canopen::CanClock {
  runtime::RobotFile file = runtime::load_robot_file(backdrive::test::source_path("robots/manus.yaml"));
  Manus model = robots::load_model<Manus>(file.path);
  CanHalConfig hal_cfg = canopen::load_can_hal_config(file.path);
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& master_port = bus.connect();
  can::LoopbackBus::Endpoint& port1 = bus.connect();
  can::LoopbackBus::Endpoint& port2 = bus.connect();
  can::LoopbackBus::Endpoint& sensor_port = bus.connect();
  std::unique_ptr<ManusSim> robot;
  double t = 0.0;

  /// `axes`: in place of the yaml's (both ends: the simulated sensor and the device).
  explicit ManusWorld(const std::vector<canopen::FtAxis>& axes = {}) {
    if (!axes.empty()) hal_cfg.ft_sensor.axes = axes;
    auto params = sim::make_sim_device_params(file.sim, model);
    params.latency_ticks = 0;
    auto plant = std::make_unique<sim::SimDevice<Manus>>(model, std::move(params),
                                                         sim::make_environment<Manus::kTaskDim>(file.sim));
    robot = std::make_unique<ManusSim>(std::vector<can::CanBus*>{&port1, &port2}, hal_cfg, std::move(plant), 0.001,
                                       &sensor_port);
    robot->power_on(0.0);
  }
  double now_s() noexcept override { return t; }
  void wait_s(double seconds) noexcept override {
    t += seconds;
    robot->step(t);
  }
};

struct ManusRig {
  ManusWorld world;
  std::unique_ptr<ManusDevice> device;
  ManusDevice::MeasurementT m;
  Vector<2> sent_force = Vector<2>::Zero();  // what the sensor sends at the SYNC of the last write

  explicit ManusRig(const std::vector<canopen::FtAxis>& axes = {}) : world(axes) {
    device = std::make_unique<ManusDevice>(world.master_port, world.hal_cfg, 0.001, world);
  }
  hal::Status tick(const Vector<2>& torque = Vector<2>::Zero()) {
    const hal::Status r = device->read(m);
    ManusDevice::CommandT cmd;
    cmd.joint_torque = torque;
    (void)device->write(cmd);
    sent_force = world.robot->measurement().force_sensor;  // the plant's sensor, sampled at this SYNC
    world.wait_s(0.001);
    return r;
  }
};

void expect_the_plants_force(const std::vector<canopen::FtAxis>& axes) {
  ManusRig r(axes);
  ASSERT_TRUE(r.world.robot->plays_ft_sensor());
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  const std::uint64_t frames_at_start = r.device->sensor_frames();
  const std::uint64_t foreign_at_start = r.device->foreign_frames();  // the bring-up's early PDOs, not the sensor's
  EXPECT_GT(frames_at_start, 0U) << "the sensor answers the bring-up's SYNCs too";
  Vector<2> expected = Vector<2>::Zero();
  double worst = 0.0, largest = 0.0;
  for (int k = 0; k < 800; ++k) {  // 0.8 s: the motors push the handle, the simulated patient's hand resists
    const Vector<2> owed = r.sent_force;
    ASSERT_EQ(r.tick(Vector<2>(2.0, -1.0)), hal::Status::kOk) << r.device->status_text();
    if (k == 0) continue;  // the first read takes the bring-up's last frame
    expected = owed;
    ASSERT_TRUE(r.m.has_force);
    for (int i = 0; i < 2; ++i) {
      worst = std::max(worst, std::abs(r.m.force_sensor[i] - expected[i]));
      largest = std::max(largest, std::abs(expected[i]));
    }
  }
  EXPECT_LE(worst, 0.5 / 20.0 + 1e-12) << "rounded to the nearest of 20 counts per newton";
  EXPECT_GT(largest, 1.0) << "the patient pushed: a test of a zero force would prove nothing";
  EXPECT_TRUE(r.m.rotation_world_sensor.isIdentity());
  EXPECT_EQ(r.device->sensor_frames() - frames_at_start, 799U) << "the last write's frame waits for the next read";
  EXPECT_EQ(r.device->sensor_lost_frames(), 0U);
  EXPECT_EQ(r.device->sensor_duplicate_frames(), 0U);
  EXPECT_EQ(r.device->foreign_frames(), foreign_at_start) << "the sensor's frames are not foreign";
  EXPECT_EQ(r.world.robot->ft_frames_sent(), r.device->sensor_frames() + 1);
}

TEST(CanopenDeviceFtSensor, TheForceReadIsThePlantsWithinACountAndEveryFrameIsTheSensors) {
  {
    SCOPED_TRACE("robots/manus.yaml: axes [x, y]");
    expect_the_plants_force({});
  }
  {
    SCOPED_TRACE("a sensor mounted a quarter turn round: axes [-y, x]");
    expect_the_plants_force({{1, -1}, {0, 1}});
  }
}

TEST(CanopenDeviceFtSensor, LostFramesAreCountedAndASilenceLongerThanTheTimeoutIsAFault) {
  ManusRig r;
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.tick(), hal::Status::kOk) << r.device->status_text();
  r.world.robot->ft_drop_frames(3);  // 3 ms without the sensor: lost, within the 10 ms timeout
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.tick(), hal::Status::kOk) << r.device->status_text();
  EXPECT_EQ(r.device->sensor_lost_frames(), 3U);
  r.world.robot->ft_drop_frames(9);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.tick(), hal::Status::kOk) << r.device->status_text();
  EXPECT_EQ(r.device->sensor_lost_frames(), 12U);
  // silent: the first SYNC without an answer was sent at the last write; a fault after 10 ms, on a tick
  r.world.robot->set_ft_silent(true);
  const double silent_since = r.world.t;
  int ticks = 0;
  while (r.tick() == hal::Status::kOk && ticks < 100) ++ticks;
  const double detected_after = r.world.t - 0.001 - silent_since;  // the time of the failing read
  EXPECT_GT(detected_after, 0.010 - 1e-9);
  EXPECT_LE(detected_after, 0.010 + 0.001 + 1e-9) << "within the timeout and one tick";
  EXPECT_NE(std::string(r.device->status_text()).find("F/T sensor: no frame for 1"), std::string::npos)
      << r.device->status_text();
  EXPECT_NE(std::string(r.device->status_text()).find("(timeout 10 ms; force frame 1A5h, 12 frames lost before)"),
            std::string::npos)
      << r.device->status_text();
  // the fault stops every drive, as a drive's fault does, and stays
  (void)r.tick();
  EXPECT_NE(r.world.robot->drive(0).state(), canopen::DriveState::kOperationEnabled);
  EXPECT_NE(r.world.robot->drive(1).state(), canopen::DriveState::kOperationEnabled);
  EXPECT_EQ(r.tick(), hal::Status::kError);
}

TEST(CanopenDeviceFtSensor, ASaturatedSensorIsAnErrorOnTheTickItIsSeen) {
  ManusRig r;
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  for (int k = 0; k < 10; ++k) ASSERT_EQ(r.tick(), hal::Status::kOk) << r.device->status_text();
  r.world.robot->set_ft_saturated(true);  // the next SYNC's frame carries the overload bit
  EXPECT_EQ(r.tick(), hal::Status::kOk) << "the frame of the SYNC before";
  EXPECT_EQ(r.tick(), hal::Status::kError);
  EXPECT_STREQ(r.device->status_text(), "F/T sensor: saturated (overload bit of the force frame 1A5h, status 01h)");
  (void)r.tick();
  EXPECT_NE(r.world.robot->drive(0).state(), canopen::DriveState::kOperationEnabled);
  EXPECT_NE(r.world.robot->drive(1).state(), canopen::DriveState::kOperationEnabled);
}

TEST(CanopenDeviceFtSensor, ASensorAbsentFromTheBusFailsTheFirstTick) {
  ManusWorld w;
  ManusDevice d(w.master_port, w.hal_cfg, 0.001, w);
  w.robot->set_ft_silent(true);
  ASSERT_EQ(d.activate(), hal::Status::kOk) << "the bring-up is the drives'";
  ManusDevice::MeasurementT m;
  EXPECT_EQ(d.read(m), hal::Status::kError);
  EXPECT_NE(std::string(d.status_text()).find("F/T sensor: no frame for"), std::string::npos) << d.status_text();
}

TEST(CanopenDeviceFtSensor, TheBusLoadCountsTheSensorsFramesAndTheAxesMustMatchTheTaskSpace) {
  ManusWorld w;
  // two drives (835 us worst case, 695 us without stuffing) and the sensor's 8-byte frame (135, 111)
  const ManusDevice d(w.master_port, w.hal_cfg, 0.001, w);
  EXPECT_NEAR(d.bus_load().worst_case_s, 970e-6, 1e-12);
  EXPECT_NEAR(d.bus_load().nominal_s, 806e-6, 1e-12);
  CanHalConfig tight = w.hal_cfg;
  tight.max_bus_load = 0.9;
  try {
    ManusDevice refused(w.master_port, tight, 0.001, w);
    FAIL() << "970 us of 1000 us is above 0.9";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("2 drives and the F/T sensor's frame at 1000 Hz"), std::string::npos) << what;
    EXPECT_NE(what.find("take 970 us of each 1000 us cycle"), std::string::npos) << what;
    EXPECT_NE(what.find("hal.drives"), std::string::npos) << what;
  }
  const ManusDevice at_500_hz(w.master_port, tight, 0.002, w);
  EXPECT_NEAR(at_500_hz.bus_load().worst_case_fraction, 970e-6 / 0.002, 1e-9);
  CanHalConfig six = tight;  // a torque frame too: 135 us more
  six.ft_sensor.torque_id = 0x1A6;
  const ManusDevice d6(w.master_port, six, 0.002, w);
  EXPECT_NEAR(d6.bus_load().worst_case_s, 1105e-6, 1e-12);
  // the sensor's axes against the task space
  CanHalConfig three = w.hal_cfg;
  three.ft_sensor.axes.push_back({2, 1});
  try {
    ManusDevice refused(w.master_port, three, 0.001, w);
    FAIL() << "three axes for a planar robot";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("hal.ft_sensor.axes"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("gives 3 axes; the robot's task space has 2"), std::string::npos) << e.what();
  }
}

TEST(CanopenDeviceFtSensor, ReadWriteAndTheSimulatedRobotAllocateNothingAlsoWhenTheSensorFaults) {
  ManusRig r;
  ASSERT_EQ(r.device->activate(), hal::Status::kOk) << r.device->status_text();
  namespace alloc = backdrive::test::alloc;
  const long before = alloc::count.load();
  alloc::all_threads.store(true);
  for (int k = 0; k < 200; ++k) {
    if (k == 50) r.world.robot->ft_drop_frames(2);
    if (k == 150) r.world.robot->set_ft_saturated(true);  // the fault's text, the stop
    (void)r.tick();
  }
  alloc::all_threads.store(false);
  EXPECT_EQ(alloc::count.load() - before, 0) << "allocations in 200 ticks of read, write and the simulated robot";
  EXPECT_EQ(r.device->sensor_lost_frames(), 2U);
  EXPECT_NE(std::string(r.device->status_text()).find("F/T sensor: saturated"), std::string::npos)
      << r.device->status_text();
}

}  // namespace
