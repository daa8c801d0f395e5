// The simulated CANopen drive (hal/canopen/sim_drive.hpp) brought up by the
// master's pieces over the loopback bus, as a master will do it: boot-up seen,
// identity read and configuration written by SDO, NMT start, then each 1 ms
// cycle SYNC → TPDO (statusword, position) → the command toward operation
// enabled in RPDO1 with the target torque. Then the faults: an EMCY and its
// fault reset, a silent heartbeat, a drive that refuses to enable (no torque
// is ever applied), and a stopped node.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/sdo.hpp"
#include "backdrive/hal/canopen/sim_drive.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <initializer_list>
#include <optional>
#include <vector>

namespace {

using namespace backdrive::hal;
using can::BusStatus;
using can::Frame;
using canopen::DriveState;

/// A minimal master made of the pieces, not DriveMaster: SimDrive is checked here on its own
/// (DriveMaster is checked against SimDrive in test_canopen_drive_master.cpp), including what
/// DriveMaster deliberately does not do (resetting a fault, torque sent in any state).
struct Master {
  static constexpr int kNode = 3;
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& port = bus.connect();
  can::LoopbackBus::Endpoint& drive_port = bus.connect();
  canopen::SimDrive drive{drive_port, canopen::SimDriveOptions{kNode, 20, 0xBD}};
  canopen::SdoClient sdo{port, kNode, 0.05};
  canopen::HeartbeatMonitor heartbeat;
  double now = 0.0;
  std::uint16_t statusword = 0, last_cw = 0;
  std::int32_t position = 0;
  std::optional<canopen::Emergency> emcy;
  int tpdo1 = 0;

  Master() { heartbeat.watch(kNode, 0.05); }

  /// The master reads what the bus holds.
  void receive() {
    Frame f{};
    while (port.receive(f) == BusStatus::kOk) {
      if (sdo.on_frame(f)) continue;
      if (heartbeat.on_frame(f, now)) continue;
      if (auto e = canopen::decode_emcy(f)) {
        emcy = e;
        continue;
      }
      if (can::standard_id(f) == static_cast<int>(canopen::kTpdoBase[0]) + kNode && f.len == 8) {
        statusword = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
        position = static_cast<std::int32_t>(static_cast<std::uint32_t>(f.data[2]) | (f.data[3] << 8) |
                                             (f.data[4] << 16) | (static_cast<std::uint32_t>(f.data[5]) << 24));
        ++tpdo1;
      }
    }
  }
  /// Let time pass by dt with the drive stepping (and the master listening).
  void wait(double dt) {
    const double end = now + dt;
    while (now < end - 1e-12) {
      now += 0.001;
      drive.step(now);
      receive();
      sdo.poll(now);
    }
  }
  /// One SDO transfer to completion (or its abort / timeout).
  canopen::SdoClient::State transfer(bool upload, std::uint16_t index, std::uint8_t sub, std::uint32_t value = 0,
                                     int size = 0) {
    EXPECT_TRUE(upload ? sdo.start_upload(index, sub, now) : sdo.start_download(index, sub, value, size, now));
    while (sdo.busy()) wait(0.001);
    return sdo.state();
  }
  /// One control cycle: SYNC, the drive answers, the master commands from the statusword it read.
  /// (`always`: send the torque whatever the state, as a faulty master would: the drive must not apply it.)
  void cycle(std::int16_t torque, bool always = false) {
    EXPECT_EQ(port.send(canopen::sync_frame()), BusStatus::kOk);
    wait(0.001);
    const DriveState s = canopen::drive_state(statusword);
    const std::uint16_t cw = canopen::command_toward_enabled(s, (last_cw & 0x80) != 0);
    const std::int16_t t = s == DriveState::kOperationEnabled || always ? torque : 0;
    const std::uint8_t d[4] = {static_cast<std::uint8_t>(cw), static_cast<std::uint8_t>(cw >> 8),
                               static_cast<std::uint8_t>(t), static_cast<std::uint8_t>(static_cast<std::uint16_t>(t) >> 8)};
    EXPECT_EQ(port.send(can::make_frame(canopen::kRpdoBase[0] + kNode, d, 4)), BusStatus::kOk);
    last_cw = cw;
  }
  /// A PDO mapped: communication parameter `comm` (1400h.. or 1800h..), its mapping at comm + 200h.
  void map(std::uint16_t comm, std::uint32_t cob, std::initializer_list<std::uint32_t> objects) {
    using S = canopen::SdoClient::State;
    const auto mapping = static_cast<std::uint16_t>(comm + 0x200);
    ASSERT_EQ(transfer(false, comm, 1, 0x80000000U | cob, 4), S::kDone);
    ASSERT_EQ(transfer(false, comm, 2, 1, 1), S::kDone);
    ASSERT_EQ(transfer(false, mapping, 0, 0, 1), S::kDone);
    std::uint8_t sub = 1;
    for (std::uint32_t o : objects) ASSERT_EQ(transfer(false, mapping, sub++, o, 4), S::kDone);
    ASSERT_EQ(transfer(false, mapping, 0, static_cast<std::uint32_t>(objects.size()), 1), S::kDone);
    ASSERT_EQ(transfer(false, comm, 1, cob, 4), S::kDone);
  }
  /// Boot-up, identity, configuration, NMT start.
  void bring_up() {
    heartbeat.start(now);
    drive.power_on(now);
    wait(0.002);
    ASSERT_EQ(heartbeat.state(kNode), canopen::NmtState::kBootUp);
    ASSERT_EQ(transfer(true, 0x1000, 0), canopen::SdoClient::State::kDone);
    ASSERT_EQ(sdo.value() & 0xFFFF, 0x0192U) << "CiA 402";
    ASSERT_EQ(transfer(true, 0x1018, 1), canopen::SdoClient::State::kDone);
    ASSERT_EQ(sdo.value(), 0xBDU);
    ASSERT_EQ(transfer(false, canopen::kModesOfOperationIndex, 0, 10, 1), canopen::SdoClient::State::kDone);
    ASSERT_EQ(transfer(true, 0x6061, 0), canopen::SdoClient::State::kDone);
    ASSERT_EQ(sdo.value(), 10U) << "the mode display follows 6060h";
    // the PDOs by CiA 301's procedure: off, type, mapping cleared, objects, count, on
    map(0x1400, 0x200 + kNode, {0x60400010, 0x60710010});
    map(0x1800, 0x180 + kNode, {0x60410010, 0x60640020, 0x60770010});
    ASSERT_EQ(transfer(false, 0x1802, 1, 0x80000000U | (0x380 + kNode), 4), canopen::SdoClient::State::kDone) << "TPDO3 off";
    ASSERT_EQ(port.send(canopen::nmt_frame(canopen::NmtCommand::kStart, kNode)), BusStatus::kOk);
    wait(0.03);
    ASSERT_EQ(heartbeat.state(kNode), canopen::NmtState::kOperational);
  }
};

TEST(SimDrive, BringUpEnablesTheDriveFromItsStatuswordAndTheTorqueFlowsOnlyWhenEnabled) {
  Master m;
  m.bring_up();
  m.drive.set_actual(123456, -50, 0);
  int cycles = 0;
  while (canopen::drive_state(m.statusword) != DriveState::kOperationEnabled && cycles < 20) {
    EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0) << "no torque before operation enabled";
    m.cycle(250, true);  // the target torque sent from the first cycle
    ++cycles;
  }
  EXPECT_EQ(m.drive.state(), DriveState::kOperationEnabled);
  EXPECT_LE(cycles, 6);
  m.cycle(250);
  EXPECT_EQ(m.drive.commanded_torque_per_mille(), 250);
  EXPECT_EQ(m.position, 123456) << "position actual in TPDO1";
  EXPECT_GT(m.tpdo1, cycles);
  EXPECT_EQ(m.heartbeat.lost(m.now), 0);
  // torque off: disable voltage, a synchronous RPDO, so it takes effect at the next SYNC
  const std::uint8_t off[4] = {0, 0, 0, 0};
  ASSERT_EQ(m.port.send(can::make_frame(canopen::kRpdoBase[0] + Master::kNode, off, 4)), BusStatus::kOk);
  m.wait(0.001);
  EXPECT_EQ(m.drive.state(), DriveState::kOperationEnabled) << "not before the SYNC";
  ASSERT_EQ(m.port.send(canopen::sync_frame()), BusStatus::kOk);
  m.wait(0.001);
  EXPECT_EQ(m.drive.state(), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0);
}

TEST(SimDrive, AFaultSendsItsEmcyTheResetEdgeClearsItAndTheDriveReenables) {
  Master m;
  m.bring_up();
  for (int k = 0; k < 8; ++k) m.cycle(100);
  ASSERT_EQ(m.drive.state(), DriveState::kOperationEnabled);
  m.drive.raise_fault(0x2310);  // continuous over-current
  m.wait(0.001);
  ASSERT_TRUE(m.emcy);
  EXPECT_EQ(m.emcy->error_code, 0x2310);
  EXPECT_EQ(m.emcy->node, Master::kNode);
  EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0) << "a faulted drive applies nothing";
  bool saw_fault = false;
  for (int k = 0; k < 12; ++k) {
    m.cycle(100);
    saw_fault = saw_fault || canopen::drive_state(m.statusword) == DriveState::kFault;
  }
  EXPECT_TRUE(saw_fault);
  EXPECT_EQ(m.drive.state(), DriveState::kOperationEnabled) << "reset on bit 7's edge, then enabled again";
  EXPECT_EQ(m.emcy->error_code, 0x0000) << "the drive sent the error reset";
}

TEST(SimDrive, ASilentHeartbeatARefusedEnableAndAStoppedNode) {
  {
    Master m;
    m.bring_up();
    m.wait(0.1);
    EXPECT_EQ(m.heartbeat.lost(m.now), 0);
    m.drive.set_heartbeat_silent(true);  // the last heartbeat came at most 20 ms (its period) before
    m.wait(0.029);
    EXPECT_EQ(m.heartbeat.lost(m.now), 0) << "within the 50 ms consumer time of the last heartbeat";
    m.wait(0.022);
    EXPECT_EQ(m.heartbeat.lost(m.now), Master::kNode) << "51 ms of silence";
  }
  {
    Master m;
    m.drive.set_refuse_enable(true);
    m.bring_up();
    for (int k = 0; k < 50; ++k) {
      m.cycle(300, true);  // the target torque sent anyway
      ASSERT_EQ(m.drive.commanded_torque_per_mille(), 0);
    }
    EXPECT_EQ(canopen::drive_state(m.statusword), DriveState::kSwitchOnDisabled)
        << "the master reads where the drive stays: a bring-up times out here";
  }
  {
    Master m;  // enabled, then NMT stopped: the torque goes off (6007h = 2), and stays off
    m.bring_up();
    for (int k = 0; k < 8; ++k) m.cycle(100);
    ASSERT_EQ(m.drive.commanded_torque_per_mille(), 100);
    ASSERT_EQ(m.port.send(canopen::nmt_frame(canopen::NmtCommand::kStop, Master::kNode)), BusStatus::kOk);
    m.wait(0.001);
    EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0);
    EXPECT_EQ(m.drive.state(), DriveState::kSwitchOnDisabled);
    ASSERT_EQ(m.port.send(canopen::nmt_frame(canopen::NmtCommand::kStart, Master::kNode)), BusStatus::kOk);
    m.wait(0.001);
    EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0) << "started again, it does not resume on its own";
  }
  {
    Master m;  // enabled in another mode than cyclic synchronous torque: no torque
    m.bring_up();
    ASSERT_EQ(m.transfer(false, canopen::kModesOfOperationIndex, 0, 8, 1), canopen::SdoClient::State::kDone);
    for (int k = 0; k < 8; ++k) m.cycle(100, true);
    EXPECT_EQ(m.drive.state(), DriveState::kOperationEnabled);
    EXPECT_EQ(m.drive.commanded_torque_per_mille(), 0);
  }
  {
    Master m;
    m.bring_up();
    ASSERT_EQ(m.port.send(canopen::nmt_frame(canopen::NmtCommand::kStop, Master::kNode)), BusStatus::kOk);
    m.wait(0.03);
    EXPECT_EQ(m.heartbeat.state(Master::kNode), canopen::NmtState::kStopped);
    EXPECT_EQ(m.transfer(true, 0x1000, 0), canopen::SdoClient::State::kTimedOut) << "a stopped node has no SDO";
    const int before = m.tpdo1;
    m.cycle(100);
    EXPECT_EQ(m.tpdo1, before) << "nor PDOs";
  }
}

TEST(SimDrive, ItsPdoParametersChangeOnlyAsCia301AllowsEachRefusalWithItsAbortCode) {
  using S = canopen::SdoClient::State;
  Master m;
  m.heartbeat.start(0.0);
  m.drive.power_on(0.0);
  m.wait(0.002);
  auto refused = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size) -> std::uint32_t {
    const S st = m.transfer(false, index, sub, value, size);
    return st == S::kAborted ? m.sdo.abort_code() : 0U;
  };
  EXPECT_EQ(refused(0x1A00, 0, 0, 1), 0x08000022U) << "TPDO1 is valid: its mapping is not changed";
  EXPECT_EQ(refused(0x1A00, 1, 0x60640020, 4), 0x08000022U) << "its count is not 0";
  EXPECT_EQ(refused(0x1800, 1, 0x190, 4), 0x06090030U) << "a valid PDO's identifier does not change";
  EXPECT_EQ(refused(0x1800, 1, 0x20000185U, 4), 0x06090030U) << "29-bit identifiers are not supported";
  EXPECT_EQ(refused(0x1800, 2, 255, 1), 0x06090030U) << "event-driven TPDOs are not simulated";
  ASSERT_EQ(refused(0x1800, 1, 0x80000183U, 4), 0U) << "switched off";
  ASSERT_EQ(refused(0x1A00, 0, 0, 1), 0U) << "mapping cleared";
  EXPECT_EQ(refused(0x1A00, 1, 0x10000020, 4), 0x06040041U) << "1000h is not mappable";
  EXPECT_EQ(refused(0x1A00, 1, 0x60640010, 4), 0x06040041U) << "6064h is 32 bits, not 16";
  EXPECT_EQ(refused(0x1A00, 1, 0x60400010, 4), 0x06040041U) << "the controlword is an RPDO's";
  EXPECT_EQ(refused(0x1A00, 5, 0x60410010, 4), 0x06090011U) << "it maps 4 objects at most";
  for (std::uint8_t sub = 1; sub <= 3; ++sub) ASSERT_EQ(refused(0x1A00, sub, 0x60640020, 4), 0U);
  EXPECT_EQ(refused(0x1A00, 0, 3, 1), 0x06040042U) << "96 bits do not fit a frame";
  EXPECT_EQ(refused(0x1A00, 0, 5, 1), 0x06090031U);
  ASSERT_EQ(refused(0x1A00, 2, 0x60410010, 4), 0U);
  ASSERT_EQ(refused(0x1A00, 3, 0x60770010, 4), 0U);
  ASSERT_EQ(refused(0x1A00, 0, 3, 1), 0U) << "position, statusword, torque actual: 64 bits";
  ASSERT_EQ(refused(0x1800, 2, 2, 1), 0U) << "every 2nd SYNC";
  ASSERT_EQ(refused(0x1800, 1, 0x183, 4), 0U) << "switched on";
  ASSERT_EQ(m.transfer(false, 0x1801, 1, 0x80000283U, 4), S::kDone);  // TPDO2 and TPDO3 off
  ASSERT_EQ(m.transfer(false, 0x1802, 1, 0x80000383U, 4), S::kDone);
  ASSERT_EQ(m.port.send(canopen::nmt_frame(canopen::NmtCommand::kStart, Master::kNode)), BusStatus::kOk);
  m.drive.set_actual(0x01020304, 0, -2);
  can::LoopbackBus::Endpoint& sniffer = m.bus.connect();
  std::vector<Frame> seen;
  auto syncs = [&](int n) {
    for (int k = 0; k < n; ++k) {
      ASSERT_EQ(m.port.send(canopen::sync_frame()), BusStatus::kOk);
      m.wait(0.001);
      Frame f{};
      while (sniffer.receive(f) == BusStatus::kOk) {
        if ((can::standard_id(f) & 0x780) >= 0x180 && (can::standard_id(f) & 0x780) <= 0x480) seen.push_back(f);
      }
    }
  };
  syncs(6);
  ASSERT_EQ(seen.size(), 3U) << "TPDO1 alone, on every 2nd SYNC";
  const Frame& t = seen.back();
  EXPECT_EQ(can::standard_id(t), 0x183);
  ASSERT_EQ(t.len, 8);
  const std::uint8_t expect[8] = {0x04, 0x03, 0x02, 0x01, 0x40, 0x00, 0xFE, 0xFF};  // position, statusword, torque
  for (int i = 0; i < 8; ++i) EXPECT_EQ(t.data[i], expect[i]) << "byte " << i;
  // late TPDOs: each SYNC's answer 3 ms after it
  seen.clear();
  m.drive.set_pdo_delay(0.003);
  ASSERT_EQ(m.port.send(canopen::sync_frame()), BusStatus::kOk);
  m.wait(0.001);
  ASSERT_EQ(m.port.send(canopen::sync_frame()), BusStatus::kOk);  // the 8th: answered
  m.wait(0.002);
  Frame f{};
  while (sniffer.receive(f) == BusStatus::kOk) seen.push_back(f);
  EXPECT_TRUE(std::none_of(seen.begin(), seen.end(), [](const Frame& x) { return can::standard_id(x) == 0x183; }))
      << "not yet: 2 ms after its SYNC";
  m.wait(0.0015);
  while (sniffer.receive(f) == BusStatus::kOk) seen.push_back(f);
  EXPECT_EQ(std::count_if(seen.begin(), seen.end(), [](const Frame& x) { return can::standard_id(x) == 0x183; }), 1);
  // an RPDO shorter than its mapping is not processed: EMCY 8210h
  m.emcy.reset();
  const std::uint8_t cw[1] = {0x06};
  ASSERT_EQ(m.port.send(can::make_frame(0x200 + Master::kNode, cw, 1)), BusStatus::kOk);
  m.wait(0.001);
  ASSERT_TRUE(m.emcy.has_value());
  EXPECT_EQ(m.emcy->error_code, 0x8210);
}

}  // namespace
