#pragma once
// The master's side of one CiA 402 drive: bring-up and the cyclic exchange.
//
// Bring-up, non-blocking (begin(), then on_frame() for what the bus receives
// and poll() with the time), each step with its timeout:
//   1. boot-up      NMT reset communication to the node; its boot-up message
//   2. configure    by SDO: 1000h must be a CiA 402 device (profile 0192h);
//                   6060h = 10 (cyclic synchronous torque), checked in 6061h;
//                   6007h = 2 (abort connection option: disable voltage when
//                   the drive loses NMT operational or its link); the PDO
//                   layout read back and checked (1400h/1600h, 1800h/1A00h,
//                   1801h/1A01h: COB-IDs, transmission types, mappings);
//                   1017h = the heartbeat period the master watches
//   3. start        NMT start; its heartbeat reports operational
//   4. enable       each cycle the controlword toward operation enabled, chosen
//                   from the statusword of a TPDO1 received in this phase
//                   (never open-loop, never from an old one); a state that
//                   does not move on within transition_timeout_s, or an enable
//                   that takes longer than enable_timeout_s in all, fails the
//                   bring-up. A drive in fault (or an EMCY) fails it too: a
//                   fault present at bring-up is for the operator to clear
//                   (reset_faults_at_bring_up: true lets the master reset it)
// A failure leaves the drive told to disable voltage (no torque) and says
// which node, which step and why (the CiA 301 abort text of a refused SDO,
// the state a drive stayed in and its statusword). begin() may be called
// again: every step starts afresh.
//
// Cyclic, once enabled: write_cycle(torque) sends RPDO1 (controlword,
// target torque in ‰ of rated, clamped to ±max_torque_per_mille); the TPDOs
// give statusword, position, velocity and torque. A fault (text() says
// which): a lost heartbeat; a heartbeat that is not operational (the drive
// was stopped or reset: its boot-up); no TPDO1 within pdo_timeout_s of a SYNC
// (note_sync() tells the master of each SYNC it sent); an EMCY; a
// drive that leaves operation enabled. The torque sent is then zero and the
// command is disable voltage.
//
// The PDO layout is SimDrive's fixed mapping (sim_drive.hpp). The bring-up
// reads it back and fails, with the object and what it should be, on a drive
// mapped otherwise; writing the mapping by SDO is the next step of issue 11. Everything after the
// constructor is noexcept and allocation-free (the texts are fixed buffers).

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <cstdint>
#include <cstdio>
#include <optional>

namespace backdrive::hal::canopen {

struct DriveMasterConfig {
  int node = 1;
  double sdo_timeout_s = 0.1;
  double bootup_timeout_s = 1.0;
  double start_timeout_s = 0.5;
  double transition_timeout_s = 0.1;  // per CiA 402 transition while enabling
  double enable_timeout_s = 1.0;      // the whole enable
  std::uint16_t heartbeat_ms = 20;    // written to the drive's 1017h
  double heartbeat_timeout_s = 0.05;  // the consumer time (> heartbeat_ms)
  double pdo_timeout_s = 0.01;        // operational: no TPDO1 for this long is a fault
  std::int16_t max_torque_per_mille = 1000;  // the target torque's bound [‰ of rated]
  bool reset_faults_at_bring_up = false;
};

class DriveMaster {
 public:
  enum class Phase : std::uint8_t { kIdle, kBootUp, kConfigure, kStart, kEnable, kOperational, kFailed, kFault, kStopped };

  DriveMaster(can::CanBus& bus, const DriveMasterConfig& c) noexcept
      : bus_(bus), c_(c), sdo_(bus, c.node, c.sdo_timeout_s) {}

  /// Start (or restart) the bring-up at time now_s.
  void begin(double now_s) noexcept {
    text_[0] = '\0';
    emcy_.reset();
    sdo_.reset();
    heartbeat_ = HeartbeatMonitor{};
    config_step_ = 0;
    transfer_open_ = false;
    booted_ = false;
    have_status_ = false;
    sync_owed_ = false;
    statusword_ = 0;
    last_cw_ = 0;
    last_state_ = DriveState::kUnknown;
    enter(Phase::kBootUp, now_s);
    if (!valid_node(c_.node) || !heartbeat_.watch(c_.node, c_.heartbeat_timeout_s)) {
      fail(now_s, "the node id must be 1..127 and the heartbeat consumer time > 0");
      return;
    }
    enable_start_s_ = now_s;
    (void)bus_.send(nmt_frame(NmtCommand::kResetCommunication, c_.node));
  }

  /// A frame from the bus (every frame may be offered: foreign ones are ignored).
  /// True when it was this drive's (its SDO answer, heartbeat, EMCY or TPDO).
  bool on_frame(const can::Frame& f, double now_s) noexcept {
    if (sdo_.on_frame(f)) return true;
    if (const auto hb = decode_heartbeat(f); hb && hb->node == c_.node) {
      heartbeat_.on_frame(f, now_s);
      if (hb->state == NmtState::kBootUp) booted_ = true;
      return true;
    }
    if (const auto e = decode_emcy(f); e && e->node == c_.node) {
      emcy_ = e;
      if (e->error_code != 0 && phase_ == Phase::kOperational) {
        fault(now_s, "EMCY %04Xh (error register %02Xh)", e->error_code, e->error_register);
      } else if (e->error_code != 0 && phase_ != Phase::kFailed && phase_ != Phase::kFault &&
                 phase_ != Phase::kStopped && phase_ != Phase::kIdle && !c_.reset_faults_at_bring_up) {
        fail(now_s, "bring-up: EMCY %04Xh (error register %02Xh)", e->error_code, e->error_register);
      }
      return true;
    }
    const int id = can::standard_id(f);
    const bool cyclic = phase_ == Phase::kEnable || phase_ == Phase::kOperational;  // PDOs of this bring-up only
    if (cyclic && id == static_cast<int>(kTpdoBase[0]) + c_.node && f.len == 8) {
      statusword_ = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
      position_ = static_cast<std::int32_t>(le32(f.data + 2));
      torque_ = static_cast<std::int16_t>(f.data[6] | (f.data[7] << 8));
      have_status_ = true;
      last_status_s_ = now_s;
      sync_owed_ = false;
      return true;
    }
    if (cyclic && id == static_cast<int>(kTpdoBase[1]) + c_.node && f.len == 4) {
      velocity_ = static_cast<std::int32_t>(le32(f.data));
      return true;
    }
    return false;
  }

  /// Timeouts and the next bring-up step; call every cycle.
  void poll(double now_s) noexcept {
    sdo_.poll(now_s);
    switch (phase_) {
      case Phase::kBootUp:
        if (booted_) {
          enter(Phase::kConfigure, now_s);
        } else if (now_s - phase_start_s_ > c_.bootup_timeout_s) {
          fail(now_s, "boot-up: no boot-up message within %d ms of the NMT reset", ms(c_.bootup_timeout_s));
        }
        break;
      case Phase::kConfigure: configure(now_s); break;
      case Phase::kStart: {
        const auto s = heartbeat_.state(c_.node);
        if (s && *s == NmtState::kOperational) {
          enter(Phase::kEnable, now_s);
          enable_start_s_ = now_s;
          have_status_ = false;
          last_state_ = DriveState::kUnknown;
        } else if (now_s - phase_start_s_ > c_.start_timeout_s) {
          fail(now_s, "start: not operational within %d ms of NMT start", ms(c_.start_timeout_s));
        }
        break;
      }
      case Phase::kEnable: {
        const DriveState s = drive_state(statusword_);
        if (have_status_ && s == DriveState::kOperationEnabled) {
          enter(Phase::kOperational, now_s);
        } else if (have_status_ && (s == DriveState::kFault || s == DriveState::kFaultReactionActive) &&
                   !c_.reset_faults_at_bring_up) {
          fail(now_s, "enable: the drive is in '%s' (statusword %04Xh); clear its fault first", to_string(s),
               statusword_);
        } else if (now_s - enable_start_s_ > c_.enable_timeout_s) {
          fail(now_s, "enable: not enabled within %d ms (now '%s', statusword %04Xh)", ms(c_.enable_timeout_s),
               to_string(s), statusword_);
        } else if (have_status_ && s != last_state_) {
          last_state_ = s;
          state_since_s_ = now_s;
        } else if (now_s - (have_status_ ? state_since_s_ : phase_start_s_) > c_.transition_timeout_s) {
          fail(now_s, "enable: the drive stayed in '%s' (statusword %04Xh) for %d ms", to_string(s), statusword_,
               ms(c_.transition_timeout_s));
        }
        break;
      }
      case Phase::kOperational: {
        const auto nmt = heartbeat_.state(c_.node);
        if (heartbeat_.lost(now_s) == c_.node) {
          fault(now_s, "heartbeat lost (none for %d ms)", ms(c_.heartbeat_timeout_s));
        } else if (!nmt || *nmt != NmtState::kOperational) {
          fault(now_s, "the drive is no longer NMT operational (heartbeat state %02Xh: stopped or reset)",
                nmt ? static_cast<unsigned>(*nmt) : 0U);
        } else if (sync_owed_ && now_s - sync_owed_since_s_ > c_.pdo_timeout_s) {
          fault(now_s, "no status PDO (TPDO1) for %d ms after a SYNC", ms(c_.pdo_timeout_s));
        } else if (drive_state(statusword_) != DriveState::kOperationEnabled) {
          fault(now_s, "the drive left operation enabled: '%s' (statusword %04Xh)", to_string(drive_state(statusword_)),
                statusword_);
        }
        break;
      }
      case Phase::kIdle:
      case Phase::kFailed:
      case Phase::kFault:
      case Phase::kStopped: break;
    }
  }

  /// RPDO1 for this cycle: the controlword the phase asks for, and the torque (‰ of rated)
  /// only while operational. Before the bring-up reaches enable, nothing is sent.
  can::BusStatus write_cycle(std::int16_t torque_per_mille) noexcept {
    if (phase_ != Phase::kEnable && phase_ != Phase::kOperational && phase_ != Phase::kFailed &&
        phase_ != Phase::kFault && phase_ != Phase::kStopped) {
      return can::BusStatus::kOk;
    }
    std::uint16_t cw = command_torque_off();
    std::int16_t t = 0;
    if (phase_ == Phase::kEnable) cw = command_toward_enabled(drive_state(statusword_), (last_cw_ & 0x80) != 0);
    if (phase_ == Phase::kOperational) {
      cw = controlword::kEnableOperation;
      const std::int16_t lim = c_.max_torque_per_mille > 0 ? c_.max_torque_per_mille : 0;
      t = torque_per_mille > lim ? lim : (torque_per_mille < -lim ? static_cast<std::int16_t>(-lim) : torque_per_mille);
    }
    last_cw_ = cw;
    const std::uint8_t d[4] = {static_cast<std::uint8_t>(cw), static_cast<std::uint8_t>(cw >> 8),
                               static_cast<std::uint8_t>(static_cast<std::uint16_t>(t)),
                               static_cast<std::uint8_t>(static_cast<std::uint16_t>(t) >> 8)};
    return bus_.send(can::make_frame(kRpdoBase[0] + static_cast<std::uint32_t>(c_.node), d, 4));
  }

  /// The master stops the drive (a normal shutdown, or another drive failed):
  /// disable voltage now and in every later cycle, no torque. `why` becomes the
  /// text unless the drive already has one of its own. begin() starts afresh.
  void stop(double now_s, const char* why) noexcept {
    if (phase_ == Phase::kIdle) return;
    if (text_[0] == '\0' && why != nullptr) say("%s", why);
    enter(Phase::kStopped, now_s);
    (void)write_cycle(0);
  }

  /// The master sent a SYNC at now_s: a TPDO1 is owed. The PDO timeout runs from
  /// the first SYNC sent since the last TPDO1, so a pause in the SYNCs (the loop
  /// starting) is not a lost drive.
  void note_sync(double now_s) noexcept {
    if (!sync_owed_) {
      sync_owed_ = true;
      sync_owed_since_s_ = now_s;
    }
  }

  Phase phase() const noexcept { return phase_; }
  bool operational() const noexcept { return phase_ == Phase::kOperational; }
  /// Why the bring-up failed or the drive faulted ("node 3: enable: ..."); empty otherwise.
  const char* text() const noexcept { return text_; }
  DriveState state() const noexcept { return drive_state(statusword_); }
  std::uint16_t statusword() const noexcept { return statusword_; }
  std::int32_t position() const noexcept { return position_; }
  std::int32_t velocity() const noexcept { return velocity_; }
  std::int16_t torque_actual() const noexcept { return torque_; }
  const std::optional<Emergency>& last_emcy() const noexcept { return emcy_; }
  int node() const noexcept { return c_.node; }

 private:
  static int ms(double seconds) noexcept {
    const double v = 1e3 * seconds;
    return v > 1e6 ? 1000000 : (v > 0.0 ? static_cast<int>(v + 0.5) : 0);
  }
  static std::uint32_t le32(const std::uint8_t* d) noexcept {
    return static_cast<std::uint32_t>(d[0]) | (static_cast<std::uint32_t>(d[1]) << 8) |
           (static_cast<std::uint32_t>(d[2]) << 16) | (static_cast<std::uint32_t>(d[3]) << 24);
  }

  void enter(Phase p, double now_s) noexcept {
    phase_ = p;
    phase_start_s_ = now_s;
    state_since_s_ = now_s;
  }

  template <class... A>
  void say(const char* fmt, A... args) noexcept {
    const int n = std::snprintf(text_, sizeof text_, "node %d: ", c_.node);
    if (n > 0 && static_cast<std::size_t>(n) < sizeof text_) std::snprintf(text_ + n, sizeof text_ - n, fmt, args...);
  }
  template <class... A>
  void fail(double now_s, const char* fmt, A... args) noexcept {
    say(fmt, args...);
    enter(Phase::kFailed, now_s);
    (void)write_cycle(0);  // disable voltage
  }
  template <class... A>
  void fault(double now_s, const char* fmt, A... args) noexcept {
    say(fmt, args...);
    enter(Phase::kFault, now_s);
    (void)write_cycle(0);
  }

  // The configuration by SDO, one transfer per step. An upload with a `what` is
  // checked: (value & mask) within [lo, hi].
  void configure(double now_s) noexcept {
    struct Step {
      bool upload;
      std::uint16_t index;
      std::uint8_t sub;
      std::uint32_t value;  // a download's value
      int size;             // a download's size [bytes]
      std::uint32_t mask, lo, hi;
      const char* what;  // what an upload must show
    };
    const auto node = static_cast<std::uint32_t>(c_.node);
    constexpr std::uint32_t kCobId = 0x800007FF;  // bit 31 (not valid) and the 11-bit identifier
    const Step steps[] = {
        {true, 0x1000, 0, 0, 0, 0xFFFF, 0x0192, 0x0192, "a CiA 402 device (profile 0192h)"},
        {false, kModesOfOperationIndex, 0, static_cast<std::uint32_t>(kCyclicSynchronousTorque), 1, 0, 0, 0, nullptr},
        {true, 0x6061, 0, 0, 0, 0xFF, 10, 10, "cyclic synchronous torque (10) after 6060h = 10"},
        {false, 0x6007, 0, 2, 2, 0, 0, 0, nullptr},  // abort connection option: disable voltage when the link is lost
        // The PDO layout the cyclic exchange relies on (sim_drive.hpp, docs/can.md), read back:
        {true, 0x1400, 1, 0, 0, kCobId, kRpdoBase[0] + node, kRpdoBase[0] + node, "RPDO1 valid at 200h + node"},
        {true, 0x1400, 2, 0, 0, 0xFF, 0, 240, "RPDO1 synchronous (transmission type 0-240)"},
        {true, 0x1600, 0, 0, 0, 0xFF, 2, 2, "RPDO1 mapping 2 objects"},
        {true, 0x1600, 1, 0, 0, 0xFFFFFFFF, 0x60400010, 0x60400010, "RPDO1 byte 0: controlword 6040h, 16 bits"},
        {true, 0x1600, 2, 0, 0, 0xFFFFFFFF, 0x60710010, 0x60710010, "RPDO1 byte 2: target torque 6071h, 16 bits"},
        {true, 0x1800, 1, 0, 0, kCobId, kTpdoBase[0] + node, kTpdoBase[0] + node, "TPDO1 valid at 180h + node"},
        {true, 0x1800, 2, 0, 0, 0xFF, 1, 1, "TPDO1 on every SYNC (transmission type 1)"},
        {true, 0x1A00, 0, 0, 0, 0xFF, 3, 3, "TPDO1 mapping 3 objects"},
        {true, 0x1A00, 1, 0, 0, 0xFFFFFFFF, 0x60410010, 0x60410010, "TPDO1 byte 0: statusword 6041h, 16 bits"},
        {true, 0x1A00, 2, 0, 0, 0xFFFFFFFF, 0x60640020, 0x60640020, "TPDO1 byte 2: position actual 6064h, 32 bits"},
        {true, 0x1A00, 3, 0, 0, 0xFFFFFFFF, 0x60770010, 0x60770010, "TPDO1 byte 6: torque actual 6077h, 16 bits"},
        {true, 0x1801, 1, 0, 0, kCobId, kTpdoBase[1] + node, kTpdoBase[1] + node, "TPDO2 valid at 280h + node"},
        {true, 0x1801, 2, 0, 0, 0xFF, 1, 1, "TPDO2 on every SYNC (transmission type 1)"},
        {true, 0x1A01, 0, 0, 0, 0xFF, 1, 1, "TPDO2 mapping 1 object"},
        {true, 0x1A01, 1, 0, 0, 0xFFFFFFFF, 0x606C0020, 0x606C0020, "TPDO2 byte 0: velocity actual 606Ch, 32 bits"},
        {false, 0x1017, 0, c_.heartbeat_ms, 2, 0, 0, 0, nullptr},
    };
    constexpr int kSteps = sizeof steps / sizeof steps[0];
    if (sdo_.busy()) return;
    if (sdo_.state() == SdoClient::State::kAborted || sdo_.state() == SdoClient::State::kTimedOut) {
      const Step& s = steps[config_step_];
      fail(now_s, "configure: SDO %s %04Xh:%02X: %s (%08Xh)", s.upload ? "read" : "write", static_cast<unsigned>(s.index),
           static_cast<unsigned>(s.sub), sdo_.abort_text(), static_cast<unsigned>(sdo_.abort_code()));
      return;
    }
    if (sdo_.state() == SdoClient::State::kDone && transfer_open_) {
      transfer_open_ = false;
      const Step& s = steps[config_step_];
      const std::uint32_t v = sdo_.value() & s.mask;
      if (s.upload && s.what != nullptr && (v < s.lo || v > s.hi)) {
        if (s.index == 0x1000) {
          fail(now_s, "configure: device type 1000h = %08Xh, not a CiA 402 drive (profile 0192h)", sdo_.value());
        } else if (s.index == 0x6061) {
          fail(now_s, "configure: modes of operation display 6061h = %u after 6060h = 10 (cyclic synchronous torque)",
               sdo_.value());
        } else {
          fail(now_s, "configure: %04Xh:%02X = %08Xh, expected %s; set the drive's PDOs as docs/can.md says",
               static_cast<unsigned>(s.index), static_cast<unsigned>(s.sub), sdo_.value(), s.what);
        }
        return;
      }
      ++config_step_;
    }
    if (config_step_ == kSteps) {
      heartbeat_.start(now_s);
      (void)bus_.send(nmt_frame(NmtCommand::kStart, c_.node));
      enter(Phase::kStart, now_s);
      return;
    }
    const Step& s = steps[config_step_];
    const bool started = s.upload ? sdo_.start_upload(s.index, s.sub, now_s)
                                  : sdo_.start_download(s.index, s.sub, s.value, s.size, now_s);
    if (!started) {
      fail(now_s, "configure: the SDO request %04Xh:%02X could not be sent (transmit queue full)", s.index, s.sub);
      return;
    }
    transfer_open_ = true;
  }

  can::CanBus& bus_;
  DriveMasterConfig c_;
  SdoClient sdo_;
  HeartbeatMonitor heartbeat_;
  Phase phase_ = Phase::kIdle;
  double phase_start_s_ = 0.0, state_since_s_ = 0.0, enable_start_s_ = 0.0, last_status_s_ = 0.0;
  double sync_owed_since_s_ = 0.0;
  bool sync_owed_ = false;  // a SYNC was sent and no TPDO1 has answered it yet
  int config_step_ = 0;
  bool transfer_open_ = false;
  bool booted_ = false;
  bool have_status_ = false;
  DriveState last_state_ = DriveState::kUnknown;
  std::uint16_t statusword_ = 0, last_cw_ = 0;
  std::int32_t position_ = 0, velocity_ = 0;
  std::int16_t torque_ = 0;
  std::optional<Emergency> emcy_;
  char text_[160] = {};
};

}  // namespace backdrive::hal::canopen
