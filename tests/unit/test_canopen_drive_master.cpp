// The master's side of a CiA 402 drive (hal/canopen/drive_master.hpp) against
// the simulated drive (sim_drive.hpp) over the loopback bus: the bring-up to
// operation enabled and cyclic torque, and each failure with the message a
// lab needs (which node, which step, why) and no torque: no boot-up, not a
// CiA 402 device, a refused SDO write (its CiA 301 abort text), a drive that
// will not enable; then the faults in operation: a lost heartbeat, an EMCY.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/drive_master.hpp"
#include "backdrive/hal/canopen/sim_drive.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using namespace backdrive::hal;
using canopen::DriveMaster;
using canopen::DriveState;

struct Rig {
  static constexpr int kNode = 4;
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& port = bus.connect();
  can::LoopbackBus::Endpoint& drive_port = bus.connect();
  canopen::SimDrive drive{drive_port, canopen::SimDriveOptions{kNode, 100, 0xBD}};
  DriveMaster master{port, canopen::DriveMasterConfig{kNode, 0.05, 0.2, 0.2, 0.05, 20, 0.05}};
  double now = 0.0;
  int max_drive_torque = 0;   // the largest torque the drive applied [‰]
  int torque_before_operational = 0;  // ... in a cycle that ended with the master not yet operational

  /// One 1 ms cycle: SYNC, the drive answers, the master reads, polls and writes RPDO1 with `torque`.
  void cycle(std::int16_t torque) {
    now += 0.001;
    (void)port.send(canopen::sync_frame());
    drive.step(now);
    can::Frame f{};
    while (port.receive(f) == can::BusStatus::kOk) master.on_frame(f, now);
    master.poll(now);
    (void)master.write_cycle(torque);
    drive.step(now);
    max_drive_torque = std::max<int>(max_drive_torque, std::abs(drive.commanded_torque_per_mille()));
    if (!master.operational()) {
      torque_before_operational = std::max<int>(torque_before_operational, std::abs(drive.commanded_torque_per_mille()));
    }
  }
  void run(double seconds, std::int16_t torque) {
    for (int k = 0; k < static_cast<int>(seconds * 1000.0 + 0.5); ++k) cycle(torque);
  }
  bool said(const std::string& part) const { return std::string(master.text()).find(part) != std::string::npos; }
};

TEST(DriveMaster, BringsTheDriveToOperationEnabledAndTheTorqueFlows) {
  Rig r;
  r.drive.power_on(0.0);
  r.master.begin(0.0);
  int cycles = 0;
  while (!r.master.operational() && r.master.phase() != DriveMaster::Phase::kFailed && cycles < 1000) {
    r.cycle(200);
    ++cycles;
  }
  ASSERT_TRUE(r.master.operational()) << r.master.text();
  EXPECT_EQ(r.torque_before_operational, 0) << "no torque during the bring-up";
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), 200) << "from the cycle it is operational";
  EXPECT_LT(cycles, 100) << "ms";
  EXPECT_EQ(r.drive.dictionary().value(0x1017, 0), 20U) << "the master's heartbeat period written";
  r.drive.set_actual(-4242, 77, 12);
  r.run(0.1, 200);
  EXPECT_TRUE(r.master.operational()) << r.master.text();
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), 200);
  EXPECT_EQ(r.master.position(), -4242);
  EXPECT_EQ(r.master.velocity(), 77);
  EXPECT_EQ(r.master.torque_actual(), 12);
  EXPECT_STREQ(r.master.text(), "");
}

TEST(DriveMaster, EachFailedBringUpSaysWhichNodeWhichStepAndWhyAndNoTorqueIsApplied) {
  {
    Rig r;  // the drive is not powered
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("node 4: boot-up")) << r.master.text();
  }
  {
    Rig r;  // a CiA 401 I/O module, not a drive
    r.drive.dictionary().add({0x1000, 0, 4, true, false, 0x00000191});
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("not a CiA 402 drive")) << r.master.text();
    EXPECT_EQ(r.max_drive_torque, 0);
  }
  {
    Rig r;  // the mode cannot be written
    r.drive.dictionary().add({0x6060, 0, 1, true, false, 0});
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("configure: SDO write 6060h:00: attempt to write a read-only object")) << r.master.text();
  }
  {
    Rig r;  // the drive will not enable
    r.drive.set_refuse_enable(true);
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.5, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("enable: the drive stayed in 'switch on disabled' (statusword 0040h)")) << r.master.text();
    EXPECT_EQ(r.max_drive_torque, 0);
  }
}

TEST(DriveMaster, ALostHeartbeatOrAnEmcyInOperationIsAFaultAndTheTorqueGoesOff) {
  for (int kind = 0; kind < 2; ++kind) {
    Rig r;
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.2, 300);
    ASSERT_TRUE(r.master.operational()) << r.master.text();
    ASSERT_EQ(r.drive.commanded_torque_per_mille(), 300);
    const double t_fault = r.now;
    if (kind == 0) {
      r.drive.set_heartbeat_silent(true);
    } else {
      r.drive.raise_fault(0x2310);
    }
    while (r.master.phase() == DriveMaster::Phase::kOperational && r.now < t_fault + 0.2) r.cycle(300);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFault);
    if (kind == 0) {
      EXPECT_TRUE(r.said("heartbeat lost")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.05 + 0.02 + 0.002) << "within the consumer time of the last heartbeat";
    } else {
      EXPECT_TRUE(r.said("EMCY 2310h")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.002);
    }
    r.run(0.01, 300);
    EXPECT_EQ(r.drive.commanded_torque_per_mille(), 0) << "the master told the drive to disable voltage";
  }
}

}  // namespace
