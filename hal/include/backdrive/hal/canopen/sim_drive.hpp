#pragma once
// A simulated CANopen servo drive (a CiA 301 slave with the CiA 402 profile),
// for the unit tests of the master and, next, for backdrive-simdrive. It
// speaks the standard, not a private dialect:
//   - NMT: boot-up message at power-on and on reset, pre-operational →
//     operational on start, stopped on stop;
//   - an SDO server over its object dictionary (tools/simdrive/backdrive-simdrive.eds
//     describes it, CiA 306; a unit test holds the two equal);
//   - a heartbeat producer at 1017h;
//   - the CiA 402 state machine of cia402.hpp driven by its controlword;
//   - PDOs on SYNC while operational;
//   - EMCY on an injected fault, and the error reset after a fault reset.
//
// The PDO mapping is fixed for now (configurable mapping by SDO is the next
// step of issue 11; the objects are the ones a cyclic-torque drive maps):
//   RPDO1 (200h + node, 4 bytes): controlword 6040h (u16), target torque 6071h (i16, ‰ of rated);
//                                 synchronous: it takes effect at the next SYNC
//   TPDO1 (180h + node, 8 bytes): statusword 6041h (u16), position actual 6064h (i32), torque actual 6077h (i16)
//   TPDO2 (280h + node, 4 bytes): velocity actual 606Ch (i32)
// The torque it applies (commanded_torque_per_mille) is the target torque
// only while the node is NMT operational and operation is enabled in cyclic
// synchronous torque mode (6060h = 10), zero otherwise. Leaving NMT
// operational while enabled disables voltage (abort connection option 6007h
// = 2). Reset node restores every object's power-on value, reset
// communication those of 1000h-1FFFh. Faults for tests: a silent heartbeat,
// a drive that refuses to enable, a fault with its EMCY code.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <cstddef>
#include <cstdint>

namespace backdrive::hal::canopen {

struct SimDriveOptions {
  int node = 1;
  std::uint16_t heartbeat_ms = 100;     // 1017h at power-on (0: none)
  std::uint32_t vendor_id = 0x000000BD;  // 1018h:1
};

class SimDrive {
 public:
  static constexpr std::uint32_t kDeviceType = 0x00020192;  // 1000h: CiA 402, servo drive
  static constexpr std::size_t kDictionarySize = 48;

  SimDrive(can::CanBus& bus, const SimDriveOptions& o) noexcept : bus_(bus), o_(o), sdo_(bus, o.node, od_) {
    init_dictionary(o);
    power_on_od_ = od_;
  }
  /// The dictionary's power-on values from now on (a test's change survives a reset node).
  void keep_as_power_on() noexcept { power_on_od_ = od_; }

 private:
  void init_dictionary(const SimDriveOptions& o) noexcept {
    const auto node = static_cast<std::uint32_t>(o.node);
    od_.add({0x1000, 0, 4, true, false, kDeviceType});
    od_.add({0x1001, 0, 1, true, false, 0});  // error register (bit 0: generic error)
    od_.add({0x1017, 0, 2, true, true, o.heartbeat_ms});
    od_.add({0x1018, 0, 1, true, false, 1});  // identity: highest sub-index
    od_.add({0x1018, 1, 4, true, false, o.vendor_id});
    // The fixed PDO layout, readable so that a master can check it (DriveMaster does):
    // communication parameters (COB-ID, transmission type 1: every SYNC) and mappings.
    od_.add({0x1400, 0, 1, true, false, 2});
    od_.add({0x1400, 1, 4, true, false, kRpdoBase[0] + node});
    od_.add({0x1400, 2, 1, true, false, 1});
    od_.add({0x1600, 0, 1, true, false, 2});
    od_.add({0x1600, 1, 4, true, false, 0x60400010});  // controlword, 16 bits
    od_.add({0x1600, 2, 4, true, false, 0x60710010});  // target torque, 16 bits
    od_.add({0x1800, 0, 1, true, false, 2});
    od_.add({0x1800, 1, 4, true, false, kTpdoBase[0] + node});
    od_.add({0x1800, 2, 1, true, false, 1});
    od_.add({0x1801, 0, 1, true, false, 2});
    od_.add({0x1801, 1, 4, true, false, kTpdoBase[1] + node});
    od_.add({0x1801, 2, 1, true, false, 1});
    od_.add({0x1A00, 0, 1, true, false, 3});
    od_.add({0x1A00, 1, 4, true, false, 0x60410010});  // statusword, 16 bits
    od_.add({0x1A00, 2, 4, true, false, 0x60640020});  // position actual, 32 bits
    od_.add({0x1A00, 3, 4, true, false, 0x60770010});  // torque actual, 16 bits
    od_.add({0x1A01, 0, 1, true, false, 1});
    od_.add({0x1A01, 1, 4, true, false, 0x606C0020});  // velocity actual, 32 bits
    od_.add({0x6502, 0, 4, true, false, 0x00000200});  // supported drive modes: cyclic synchronous torque (bit 9)
    od_.add({kControlwordIndex, 0, 2, true, true, 0});
    od_.add({kStatuswordIndex, 0, 2, true, false, statusword_bits(DriveState::kSwitchOnDisabled)});
    od_.add({kModesOfOperationIndex, 0, 1, true, true, 0});
    od_.add({0x6007, 0, 2, true, true, 2});   // abort connection option: disable voltage (the only one simulated)
    od_.add({0x6061, 0, 1, true, false, 0});  // modes of operation display
    od_.add({0x6071, 0, 2, true, true, 0});   // target torque
    od_.add({0x6064, 0, 4, true, false, 0});  // position actual
    od_.add({0x606C, 0, 4, true, false, 0});  // velocity actual
    od_.add({0x6077, 0, 2, true, false, 0});  // torque actual
  }

 public:

  /// Power on (or reset node): every object at its power-on value, boot-up message,
  /// pre-operational, CiA 402 to switch on disabled.
  void power_on(double now_s) noexcept {
    if (powered_) {
      od_ = power_on_od_;
      mode_ = 0;
      target_torque_ = 0;
    }
    restart(now_s);
  }

 private:
  /// Reset communication (and the tail of power-on): boot-up, pre-operational, switch on disabled.
  void restart(double now_s) noexcept {
    nmt_ = NmtState::kPreOperational;
    state_ = DriveState::kNotReadyToSwitchOn;
    advance_state(controlword::kDisableVoltage);
    (void)bus_.send(heartbeat_frame(o_.node, NmtState::kBootUp));
    last_heartbeat_s_ = now_s;
    powered_ = true;
  }

 public:

  /// Everything received since the last step answered, then the heartbeat if due.
  void step(double now_s) noexcept {
    if (!powered_) return;
    can::Frame f{};
    while (bus_.receive(f) == can::BusStatus::kOk) handle(f, now_s);
    const std::uint32_t period_ms = od_.value(0x1017, 0).value_or(0);
    if (period_ms > 0 && !heartbeat_silent_ && now_s - last_heartbeat_s_ >= 1e-3 * period_ms - 1e-9) {
      (void)bus_.send(heartbeat_frame(o_.node, nmt_));
      last_heartbeat_s_ = now_s;
    }
  }

  // --- the plant side
  void set_actual(std::int32_t position_counts, std::int32_t velocity_counts_per_s, std::int16_t torque) noexcept {
    set(0x6064, static_cast<std::uint32_t>(position_counts));
    set(0x606C, static_cast<std::uint32_t>(velocity_counts_per_s));
    set(0x6077, static_cast<std::uint16_t>(torque));
  }
  /// The torque the drive applies [‰ of rated]: the target only in operation enabled, mode 10.
  std::int16_t commanded_torque_per_mille() const noexcept {
    if (nmt_ != NmtState::kOperational || state_ != DriveState::kOperationEnabled ||
        mode_ != kCyclicSynchronousTorque) {
      return 0;
    }
    return target_torque_;
  }
  DriveState state() const noexcept { return state_; }
  /// SYNCs received while NMT operational since power-on (answered with TPDOs unless
  /// they are silenced); the plant advances one cycle per SYNC.
  std::uint64_t syncs() const noexcept { return syncs_; }
  NmtState nmt() const noexcept { return nmt_; }
  ObjectDictionary<kDictionarySize>& dictionary() noexcept { return od_; }

  // --- faults for tests
  void set_heartbeat_silent(bool silent) noexcept { heartbeat_silent_ = silent; }
  /// A drive that stays in switch on disabled whatever it is told (a bring-up must fail on it).
  void set_refuse_enable(bool refuse) noexcept { refuse_enable_ = refuse; }
  /// TPDOs no longer answer SYNC (a drive whose PDOs are lost; its heartbeat goes on).
  void set_pdos_silent(bool silent) noexcept { pdos_silent_ = silent; }
  /// A fault: fault reaction, then fault; EMCY with `emcy_code` (error register bit 0, generic).
  void raise_fault(std::uint16_t emcy_code) noexcept {
    state_ = DriveState::kFaultReactionActive;
    publish_state();
    Emergency e;
    e.node = o_.node;
    e.error_code = emcy_code;
    e.error_register = 0x01;
    set(0x1001, e.error_register);
    (void)bus_.send(emcy_frame(e));
    fault_pending_emcy_reset_ = true;
  }

 private:
  /// Leaving NMT operational while enabled: disable voltage (6007h = 2).
  void leave_operational(NmtState next) noexcept {
    rpdo_pending_ = false;
    if (state_ == DriveState::kOperationEnabled || state_ == DriveState::kQuickStopActive) {
      state_ = DriveState::kSwitchOnDisabled;
      publish_state();
    }
    nmt_ = next;
  }
  void set(std::uint16_t index, std::uint32_t v) noexcept {
    if (ObjectEntry* e = od_.find(index, 0)) e->value = v & (e->size >= 4 ? 0xFFFFFFFFU : ((1U << (8 * e->size)) - 1U));
  }
  void publish_state() noexcept { set(kStatuswordIndex, statusword_bits(state_)); }

  void advance_state(std::uint16_t cw) noexcept {
    DriveState next = drive_transition(state_, cw, last_cw_);
    if (refuse_enable_ && next == DriveState::kReadyToSwitchOn) next = state_;
    if (state_ == DriveState::kFault && next == DriveState::kSwitchOnDisabled && fault_pending_emcy_reset_) {
      Emergency e;  // error reset
      e.node = o_.node;
      (void)bus_.send(emcy_frame(e));
      set(0x1001, 0);
      fault_pending_emcy_reset_ = false;
    }
    state_ = next;
    last_cw_ = cw;
    publish_state();
  }

  void handle(const can::Frame& f, double now_s) noexcept {
    const int id = can::standard_id(f);
    if (id < 0) return;
    if (id == static_cast<int>(kNmt) && f.len == 2 && (f.data[1] == 0 || f.data[1] == o_.node)) {
      switch (f.data[0]) {
        case 0x01: nmt_ = NmtState::kOperational; break;
        case 0x02: leave_operational(NmtState::kStopped); break;
        case 0x80: leave_operational(NmtState::kPreOperational); break;
        case 0x81: power_on(now_s); break;
        case 0x82: {  // reset communication: the communication objects' power-on values
          if (ObjectEntry* hb = od_.find(0x1017, 0)) hb->value = o_.heartbeat_ms;
          restart(now_s);
          break;
        }
        default: break;
      }
      return;
    }
    if (nmt_ == NmtState::kStopped) return;  // a stopped node answers NMT only
    const ObjectEntry* written = nullptr;
    if (sdo_.on_frame(f, &written)) {
      if (written != nullptr && written->index == kControlwordIndex) advance_state(static_cast<std::uint16_t>(written->value));
      if (written != nullptr && written->index == kModesOfOperationIndex) {
        mode_ = static_cast<std::int8_t>(written->value);
        set(0x6061, written->value);
      }
      if (written != nullptr && written->index == 0x6071) target_torque_ = static_cast<std::int16_t>(written->value);
      return;
    }
    if (nmt_ != NmtState::kOperational) return;
    if (id == static_cast<int>(kRpdoBase[0]) + o_.node && f.len == 4) {
      // a synchronous RPDO (transmission type 1): it takes effect at the next SYNC
      pending_cw_ = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
      pending_torque_ = static_cast<std::int16_t>(f.data[2] | (f.data[3] << 8));
      rpdo_pending_ = true;
      return;
    }
    if (id == static_cast<int>(kSync)) {
      ++syncs_;
      if (rpdo_pending_) {
        rpdo_pending_ = false;
        target_torque_ = pending_torque_;
        set(0x6071, static_cast<std::uint16_t>(target_torque_));
        set(kControlwordIndex, pending_cw_);
        advance_state(pending_cw_);
      }
      if (state_ == DriveState::kFaultReactionActive) advance_state(last_cw_);  // 14: to fault
      const std::uint32_t sw = od_.value(kStatuswordIndex, 0).value_or(0);
      const std::uint32_t pos = od_.value(0x6064, 0).value_or(0), vel = od_.value(0x606C, 0).value_or(0);
      const std::uint32_t tq = od_.value(0x6077, 0).value_or(0);
      const std::uint8_t t1[8] = {static_cast<std::uint8_t>(sw), static_cast<std::uint8_t>(sw >> 8),
                                  static_cast<std::uint8_t>(pos), static_cast<std::uint8_t>(pos >> 8),
                                  static_cast<std::uint8_t>(pos >> 16), static_cast<std::uint8_t>(pos >> 24),
                                  static_cast<std::uint8_t>(tq), static_cast<std::uint8_t>(tq >> 8)};
      const std::uint8_t t2[4] = {static_cast<std::uint8_t>(vel), static_cast<std::uint8_t>(vel >> 8),
                                  static_cast<std::uint8_t>(vel >> 16), static_cast<std::uint8_t>(vel >> 24)};
      if (pdos_silent_) return;
      (void)bus_.send(can::make_frame(kTpdoBase[0] + static_cast<std::uint32_t>(o_.node), t1, 8));
      (void)bus_.send(can::make_frame(kTpdoBase[1] + static_cast<std::uint32_t>(o_.node), t2, 4));
    }
  }

  can::CanBus& bus_;
  SimDriveOptions o_;
  ObjectDictionary<kDictionarySize> od_;
  ObjectDictionary<kDictionarySize> power_on_od_;
  SdoServer<kDictionarySize> sdo_;
  NmtState nmt_ = NmtState::kBootUp;
  DriveState state_ = DriveState::kNotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
  std::int8_t mode_ = 0;
  std::int16_t target_torque_ = 0;
  double last_heartbeat_s_ = 0.0;
  bool powered_ = false;
  bool heartbeat_silent_ = false;
  bool refuse_enable_ = false;
  bool fault_pending_emcy_reset_ = false;
  std::uint64_t syncs_ = 0;
  bool pdos_silent_ = false;
  bool rpdo_pending_ = false;  // an RPDO1 received, for the next SYNC
  std::uint16_t pending_cw_ = 0;
  std::int16_t pending_torque_ = 0;
};

}  // namespace backdrive::hal::canopen
