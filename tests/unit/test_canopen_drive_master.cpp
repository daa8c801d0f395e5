// The master's side of a CiA 402 drive (hal/canopen/drive_master.hpp) against
// the simulated drive (sim_drive.hpp) over the loopback bus: the bring-up to
// operation enabled and cyclic torque (clamped), and each failure with the
// message a lab needs (which node, which step, why) and no torque sent: no
// boot-up, not a CiA 402 device, a refused SDO write (its CiA 301 abort
// text), a drive that will not enable, a drive in fault; a retry after a
// failure; then the faults in operation: a lost heartbeat, an EMCY, a drive
// stopped or reset by someone else, lost status PDOs. What the master sent
// is read off the bus by a third endpoint.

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
  can::LoopbackBus::Endpoint& sniffer = bus.connect();
  canopen::SimDrive drive;
  explicit Rig(const canopen::SimDriveOptions& o = canopen::SimDriveOptions{kNode, 100, 0xBD}) : drive(drive_port, o) {}
  static canopen::DriveMasterConfig config() {
    canopen::DriveMasterConfig c;
    c.node = kNode;
    c.sdo_timeout_s = 0.05;
    c.bootup_timeout_s = 0.2;
    c.start_timeout_s = 0.2;
    c.transition_timeout_s = 0.05;
    c.enable_timeout_s = 0.3;
    c.heartbeat_ms = 20;
    c.heartbeat_timeout_s = 0.05;
    c.pdo_timeout_s = 0.01;
    c.max_torque_per_mille = 1000;
    return c;
  }
  DriveMaster master{port, config()};
  double now = 0.0;
  int max_sent_torque = 0;  // the largest |target torque| the master put in an RPDO1 [‰]
  int sent_torque_before_operational = 0;
  std::uint16_t last_sent_cw = 0xFFFF;
  std::int16_t last_sent_torque = 0;
  int max_drive_torque = 0;   // the largest torque the drive applied [‰]
  int torque_before_operational = 0;  // ... in a cycle that ended with the master not yet operational

  /// One 1 ms cycle: SYNC, the drive answers, the master reads, polls and writes RPDO1 with `torque`.
  void cycle(std::int16_t torque) {
    now += 0.001;
    (void)port.send(canopen::sync_frame());
    master.note_sync(now);
    drive.step(now);
    can::Frame f{};
    while (port.receive(f) == can::BusStatus::kOk) master.on_frame(f, now);
    master.poll(now);
    const bool was_operational = master.operational();
    (void)master.write_cycle(torque);
    read_sent(was_operational);
    drive.step(now);
    max_drive_torque = std::max<int>(max_drive_torque, std::abs(drive.commanded_torque_per_mille()));
    if (!master.operational()) {
      torque_before_operational = std::max<int>(torque_before_operational, std::abs(drive.commanded_torque_per_mille()));
    }
  }
  /// What the master sent this cycle (RPDO1 to the node).
  void read_sent(bool operational) {
    can::Frame f{};
    while (sniffer.receive(f) == can::BusStatus::kOk) {
      if (can::standard_id(f) != static_cast<int>(canopen::kRpdoBase[0]) + kNode || f.len != 4) continue;
      last_sent_cw = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
      last_sent_torque = static_cast<std::int16_t>(f.data[2] | (f.data[3] << 8));
      max_sent_torque = std::max<int>(max_sent_torque, std::abs(last_sent_torque));
      if (!operational) sent_torque_before_operational = std::max<int>(sent_torque_before_operational, std::abs(last_sent_torque));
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
  EXPECT_EQ(r.sent_torque_before_operational, 0) << "none sent either";
  r.cycle(200);
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), 200) << "from the SYNC after it is operational";
  EXPECT_LT(cycles, 100) << "ms";
  EXPECT_EQ(r.drive.dictionary().value(0x1017, 0), 20U) << "the master's heartbeat period written";
  EXPECT_STREQ(r.master.device_name(), "backdrive-simdrive") << "1008h, read by a segmented upload";
  r.drive.set_actual(-4242, 77, 12);
  r.run(0.1, 200);
  EXPECT_TRUE(r.master.operational()) << r.master.text();
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), 200);
  EXPECT_EQ(r.master.position(), -4242);
  EXPECT_EQ(r.master.velocity(), 77);
  EXPECT_EQ(r.master.torque_actual(), 12);
  EXPECT_STREQ(r.master.text(), "");
  r.run(0.005, 5000);
  EXPECT_EQ(r.last_sent_torque, 1000) << "clamped to max_torque_per_mille";
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), 1000);
  r.run(0.005, -5000);
  EXPECT_EQ(r.drive.commanded_torque_per_mille(), -1000);
}

TEST(DriveMaster, WritesItsPdoLayoutIntoADriveMappedOtherwiseAndSwitchesTheOtherPdosOff) {
  Rig r;
  auto& od = r.drive.dictionary();
  // the drive's own power-on mapping is not backdrive's: TPDO1 carries the statusword only, TPDO3 is on
  ASSERT_EQ(od.value(0x1A00, 0), 1U);
  ASSERT_EQ(od.value(0x1802, 1).value_or(0) & canopen::kPdoNotValid, 0U);
  r.drive.power_on(0.0);
  r.master.begin(0.0);
  for (int k = 0; k < 1000 && !r.master.operational() && r.master.phase() != DriveMaster::Phase::kFailed; ++k) r.cycle(0);
  ASSERT_TRUE(r.master.operational()) << r.master.text();
  for (const canopen::PdoLayout& p : canopen::kCyclicTorquePdos) {
    SCOPED_TRACE(p.name);
    EXPECT_EQ(od.value(p.communication_index(), 1), p.cob_id(Rig::kNode)) << "valid, at the predefined COB-ID";
    EXPECT_EQ(od.value(p.communication_index(), 2), 1U) << "every SYNC";
    ASSERT_EQ(od.value(p.mapping_index(), 0), static_cast<std::uint32_t>(p.count));
    for (int i = 0; i < p.count; ++i) {
      EXPECT_EQ(od.value(p.mapping_index(), static_cast<std::uint8_t>(i + 1)), p.entries[static_cast<std::size_t>(i)].word());
    }
  }
  for (const canopen::PdoLayout& p : canopen::kUnusedPdos) {
    EXPECT_NE(od.value(p.communication_index(), 1).value_or(0) & canopen::kPdoNotValid, 0U) << p.name << " switched off";
  }
  // in operation the drive sends TPDO1 and TPDO2 on each SYNC and nothing else
  can::Frame f{};
  while (r.sniffer.receive(f) == can::BusStatus::kOk) {
  }
  const std::uint64_t sent = r.drive.tpdos_sent();
  int tpdo3 = 0;
  for (int k = 0; k < 10; ++k) {
    r.now += 0.001;
    (void)r.port.send(canopen::sync_frame());
    r.drive.step(r.now);
    while (r.sniffer.receive(f) == can::BusStatus::kOk) tpdo3 += can::standard_id(f) == 0x380 + Rig::kNode ? 1 : 0;
  }
  EXPECT_EQ(r.drive.tpdos_sent() - sent, 20U);
  EXPECT_EQ(tpdo3, 0);
}

TEST(DriveMaster, ADriveWithFewerPdosIsBroughtUpAndOneThatRefusesTheProcedureIsNamed) {
  {
    canopen::SimDriveOptions o{Rig::kNode, 100, 0xBD};  // a drive with two RPDOs and two TPDOs, and a short name
    o.pdos = 2;                                          // (an expedited upload): RPDO3-4 and TPDO3-4 do not exist
    Rig r(o);
    ASSERT_FALSE(r.drive.dictionary().value(0x1802, 1).has_value());
    r.drive.dictionary().add(canopen::ObjectEntry::text(0x1008, 0, "EPOS\x01"));
    r.drive.keep_as_power_on();
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    for (int k = 0; k < 1000 && !r.master.operational() && r.master.phase() != DriveMaster::Phase::kFailed; ++k) r.cycle(0);
    EXPECT_TRUE(r.master.operational()) << r.master.text();
    EXPECT_STREQ(r.master.device_name(), "EPOS?") << "5 bytes, segmented; the control character shown as '?'";
  }
  {
    Rig r;  // a 64-byte name (the most the client and SimDrive hold): read whole, 47 characters kept
    std::string name(64, 'n');
    r.drive.dictionary().add(canopen::ObjectEntry::text(0x1008, 0, (name + "LONG").c_str()));
    const canopen::ObjectEntry* kept = r.drive.dictionary().find(0x1008, 0);
    ASSERT_NE(kept, nullptr);
    ASSERT_EQ(static_cast<int>(kept->size), 64) << "the server keeps 64 of them";
    r.drive.keep_as_power_on();
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.2, 0);
    EXPECT_TRUE(r.master.operational()) << r.master.text();
    EXPECT_STREQ(r.master.device_name(), std::string(47, 'n').c_str()) << "64 bytes fit the client; 47 are kept";
  }
  {
    Rig r;  // a 1008h the drive refuses to read (an abort): the name stays empty, the bring-up goes on
    r.drive.dictionary().add(canopen::ObjectEntry::text(0x1008, 0, "hidden", false, true));
    r.drive.keep_as_power_on();
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.2, 0);
    EXPECT_TRUE(r.master.operational()) << r.master.text();
    EXPECT_STREQ(r.master.device_name(), "");
  }
  {
    Rig r;  // a TPDO1 COB-ID that the drive will not switch off: its mapping cannot change
    r.drive.dictionary().add({0x1800, 1, 4, true, false, 0x184});
    r.drive.keep_as_power_on();  // survives the master's reset communication
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 0);
    EXPECT_TRUE(r.said("SDO write 1800h:01 (TPDO1: switching the PDO off to map it): attempt to write a read-only object"))
        << r.master.text();
  }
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
    r.drive.keep_as_power_on();  // survives the master's reset communication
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
    r.drive.keep_as_power_on();  // survives the master's reset communication
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("configure: SDO write 6060h:00 (the mode of operation (cyclic synchronous torque)): attempt to write "
                       "a read-only object (06010002h)"))
        << r.master.text();
  }
  {
    Rig r;  // a drive whose TPDO1 mapping is fixed (read-only) and holds the velocity where the position belongs
    r.drive.dictionary().add({0x1A00, 2, 4, true, false, 0x606C0020});
    r.drive.keep_as_power_on();  // survives the master's reset communication
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("node 4: configure: SDO write 1A00h:02 (TPDO1: mapping position actual 6064h:00, 32 bits): "
                       "attempt to write a read-only object (06010002h)"))
        << r.master.text();
    EXPECT_EQ(r.max_drive_torque, 0);
  }
  {
    Rig r;  // a TPDO that can only be sent on an event, not on every SYNC
    r.drive.dictionary().add({0x1800, 2, 1, true, false, 0xFF});
    r.drive.keep_as_power_on();  // survives the master's reset communication
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_TRUE(r.said("SDO write 1800h:02 (TPDO1: its transmission type (synchronous)): attempt to write a read-only "
                       "object (06010002h)"))
        << r.master.text();
  }
  {
    Rig r;  // a drive that cannot map the torque actual value: the drive's own abort code, named
    r.drive.dictionary().add({0x6077, 0, 1, true, false, 0});  // an 8-bit object: a 16-bit mapping of it is refused
    r.drive.keep_as_power_on();  // survives the master's reset communication
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.3, 200);
    EXPECT_TRUE(r.said("SDO write 1A00h:03 (TPDO1: mapping torque actual 6077h:00, 16 bits): object cannot be mapped to "
                       "the PDO (06040041h)"))
        << r.master.text();
    EXPECT_EQ(r.max_drive_torque, 0);
  }
  {
    Rig r;  // the drive will not enable
    r.drive.set_refuse_enable(true);
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.5, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("enable: the drive stayed in 'switch on disabled' (statusword 0040h)")) << r.master.text();
    EXPECT_EQ(r.max_sent_torque, 0);
    EXPECT_EQ(r.last_sent_cw, 0x0000) << "disable voltage after the failure";
    // the same master tries again once the drive will enable: every step afresh
    r.drive.set_refuse_enable(false);
    r.master.begin(r.now);
    r.run(0.2, 200);
    EXPECT_TRUE(r.master.operational()) << r.master.text();
    EXPECT_STREQ(r.master.text(), "");
  }
  {
    Rig r;  // the drive is in fault when the bring-up reaches enable: the operator's to clear
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    while (r.master.phase() != DriveMaster::Phase::kEnable && r.now < 0.2) r.cycle(200);
    ASSERT_EQ(r.master.phase(), DriveMaster::Phase::kEnable) << r.master.text();
    r.drive.raise_fault(0x7500);  // communication error
    r.run(0.1, 200);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFailed);
    EXPECT_TRUE(r.said("EMCY 7500h") || r.said("clear its fault first")) << r.master.text();
    EXPECT_EQ(r.max_sent_torque, 0);
    EXPECT_NE(r.drive.state(), DriveState::kOperationEnabled) << "its fault was not reset behind the operator's back";
  }
}

TEST(DriveMaster, ALostHeartbeatAnEmcyAStopAResetOrLostPdosInOperationAreFaultsAndTheTorqueGoesOff) {
  for (int kind = 0; kind < 5; ++kind) {
    SCOPED_TRACE(kind);
    Rig r;
    r.drive.power_on(0.0);
    r.master.begin(0.0);
    r.run(0.2, 300);
    ASSERT_TRUE(r.master.operational()) << r.master.text();
    ASSERT_EQ(r.drive.commanded_torque_per_mille(), 300);
    const double t_fault = r.now;
    switch (kind) {
      case 0: r.drive.set_heartbeat_silent(true); break;
      case 1: r.drive.raise_fault(0x2310); break;
      case 2: (void)r.sniffer.send(canopen::nmt_frame(canopen::NmtCommand::kStop, Rig::kNode)); break;  // another master
      case 3: r.drive.power_on(r.now); break;  // the drive reset (its boot-up)
      default: r.drive_port.set_tx_budget(0); break;  // nothing the drive sends arrives
    }
    while (r.master.phase() == DriveMaster::Phase::kOperational && r.now < t_fault + 0.2) r.cycle(300);
    EXPECT_EQ(r.master.phase(), DriveMaster::Phase::kFault);
    if (kind == 0) {
      EXPECT_TRUE(r.said("heartbeat lost")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.05 + 0.02 + 0.002) << "within the consumer time of the last heartbeat";
    } else if (kind == 1) {
      EXPECT_TRUE(r.said("EMCY 2310h")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.002);
    } else if (kind == 2) {
      // a stopped node sends no PDOs: whichever comes first, the lost TPDO1 (10 ms) or its heartbeat (20 ms period)
      EXPECT_TRUE(r.said("no longer NMT operational") || r.said("no status PDO")) << r.master.text();
      EXPECT_LE(r.now - t_fault, r.said("no status PDO") ? 0.012 : 0.03);
    } else if (kind == 3) {
      EXPECT_TRUE(r.said("no longer NMT operational")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.03) << "its next heartbeat (20 ms, or the boot-up at once)";
    } else {
      EXPECT_TRUE(r.said("no status PDO")) << r.master.text();
      EXPECT_LE(r.now - t_fault, 0.01 + 0.002);
    }
    r.run(0.01, 300);
    EXPECT_EQ(r.last_sent_cw, 0x0000) << "the master sends disable voltage";
    EXPECT_EQ(r.last_sent_torque, 0);
    if (kind != 4) {
      EXPECT_EQ(r.drive.commanded_torque_per_mille(), 0);
    }
  }
}

}  // namespace
