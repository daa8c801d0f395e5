#pragma once
// The master's side of one CiA 402 drive: bring-up and the cyclic exchange.
//
// Bring-up, non-blocking (begin(), then on_frame() for what the bus receives
// and poll() with the time), each step with its timeout:
//   1. boot-up      NMT reset communication to the node; its boot-up message
//   2. configure    by SDO: 1000h must be a CiA 402 device (profile 0192h);
//                   1008h, the device name, read if the drive has it (a
//                   segmented upload: device_name(); an abort, such as a
//                   name longer than the client's 64 bytes, leaves it empty);
//                   6060h = 10 (cyclic synchronous torque), checked in 6061h;
//                   6007h = 2 (abort connection option: disable voltage when
//                   the drive loses NMT operational or its link); the PDO
//                   layout of pdo.hpp written (CiA 301 §7.5.2.35-36: each
//                   PDO switched off, its transmission type, the mapping
//                   cleared, written and counted, the PDO switched on at its
//                   predefined COB-ID; RPDO2-4 and TPDO3-4 switched off, or
//                   skipped when the drive has no such PDO);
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
// A drive that refuses a step fails the bring-up with the object, what the step
// was for and the drive's CiA 301 abort text ("configure: SDO write 1A00h:02
// (TPDO1: mapping position actual 6064h:00, 32 bits): object cannot be mapped
// to the PDO (06040041h)"). Everything after the constructor is noexcept and
// allocation-free (the steps and the texts are fixed arrays).

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/pdo.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <array>
#include <cstdint>
#include <cstdio>
#include <optional>

namespace backdrive::hal::canopen {

namespace detail {
/// The bring-up's SDO transfers: 5 fixed (1000h, 1008h, 6060h, 6061h, 6007h), 2 per unused PDO, per used PDO 6 (its COB-ID read, the
/// PDO off, its type, the count 0, the count, the PDO on) + its objects, and 1017h.
constexpr int bring_up_sdo_steps() noexcept {
  int n = 5 + 2 * static_cast<int>(kUnusedPdos.size()) + 1;
  for (const PdoLayout& p : kCyclicTorquePdos) n += 6 + p.count;
  return n;
}
}  // namespace detail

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
      : bus_(bus), c_(c), sdo_(bus, c.node, c.sdo_timeout_s) {
    build_steps();
  }

  /// Start (or restart) the bring-up at time now_s.
  void begin(double now_s) noexcept {
    text_[0] = '\0';
    emcy_.reset();
    sdo_.reset();
    heartbeat_ = HeartbeatMonitor{};
    config_step_ = 0;
    cob_id_read_ = 0;
    name_[0] = '\0';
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
    if (steps_overflowed_) {
      fail(now_s, "internal error: the bring-up's SDO steps exceed their table (drive_master.hpp)");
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
    if (cyclic && id == static_cast<int>(kStatusPdo.cob_id(c_.node)) && f.len == kStatusPdo.bytes()) {
      statusword_ = static_cast<std::uint16_t>(le16(f.data + kStatusPdo.offset_of(kStatuswordIndex)));
      position_ = static_cast<std::int32_t>(le32(f.data + kStatusPdo.offset_of(0x6064)));
      torque_ = static_cast<std::int16_t>(le16(f.data + kStatusPdo.offset_of(0x6077)));
      have_status_ = true;
      last_status_s_ = now_s;
      sync_owed_ = false;
      return true;
    }
    if (cyclic && id == static_cast<int>(kVelocityPdo.cob_id(c_.node)) && f.len == kVelocityPdo.bytes()) {
      velocity_ = static_cast<std::int32_t>(le32(f.data + kVelocityPdo.offset_of(0x606C)));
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
    std::uint8_t d[8] = {};
    put16(d + kCommandPdo.offset_of(kControlwordIndex), cw);
    put16(d + kCommandPdo.offset_of(0x6071), static_cast<std::uint16_t>(t));
    return bus_.send(can::make_frame(kCommandPdo.cob_id(c_.node), d, kCommandPdo.bytes()));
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
  /// The drive's manufacturer device name (1008h, read at bring-up); empty if it has none.
  const char* device_name() const noexcept { return name_; }

 private:
  static int ms(double seconds) noexcept {
    const double v = 1e3 * seconds;
    return v > 1e6 ? 1000000 : (v > 0.0 ? static_cast<int>(v + 0.5) : 0);
  }
  static std::uint16_t le16(const std::uint8_t* d) noexcept {
    return static_cast<std::uint16_t>(d[0] | (d[1] << 8));
  }
  static void put16(std::uint8_t* d, std::uint16_t v) noexcept {
    d[0] = static_cast<std::uint8_t>(v & 0xFF);
    d[1] = static_cast<std::uint8_t>(v >> 8);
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

  // The configuration by SDO: one transfer per step, the steps built once (build_steps).
  struct Step {
    enum class Kind : std::uint8_t {
      kCheck,       // upload, (value & mask) within [lo, hi]
      kWrite,       // download `value`
      kReadCobId,   // upload a PDO's COB-ID (kept for the next step); an absent PDO skips both
      kDisablePdo,  // download the COB-ID just read with bit 31 set (not valid)
      kReadName,    // upload 1008h, the device name (a segmented transfer); a drive without it skips it
      kEnablePdo,   // download the predefined COB-ID, valid, keeping the read COB-ID's bit 30 (RTR not allowed)
    };
    Kind kind = Kind::kWrite;
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint32_t value = 0;  // a download's value
    int size = 0;             // a download's size [bytes]
    std::uint32_t mask = 0, lo = 0, hi = 0;
    const char* what = "";              // what the step does, for a message
    const PdoLayout* pdo = nullptr;     // the PDO it configures, if any
    const PdoEntry* entry = nullptr;    // the mapped object it writes, if any
  };
  static constexpr int kMaxSteps = detail::bring_up_sdo_steps();

  void add_step(const Step& s) noexcept {
    if (step_count_ < kMaxSteps) {
      steps_[static_cast<std::size_t>(step_count_++)] = s;
    } else {
      steps_overflowed_ = true;  // bring_up_sdo_steps() miscounted: begin() refuses to run a partial bring-up
    }
  }
  /// The bring-up's SDO steps (CiA 301 §7.5.2.35-36 for the PDOs: switch the PDO
  /// off, its transmission type, the mapping cleared, its objects, their count,
  /// the PDO on at the COB-ID of the predefined connection set).
  void build_steps() noexcept {
    using K = Step::Kind;
    step_count_ = 0;
    add_step({K::kCheck, 0x1000, 0, 0, 0, 0xFFFF, 0x0192, 0x0192, "the device type"});
    add_step({K::kReadName, 0x1008, 0, 0, 0, 0, 0, 0, "the manufacturer device name"});
    add_step({K::kWrite, kModesOfOperationIndex, 0, static_cast<std::uint32_t>(kCyclicSynchronousTorque), 1, 0, 0, 0,
              "the mode of operation (cyclic synchronous torque)"});
    add_step({K::kCheck, 0x6061, 0, 0, 0, 0xFF, 10, 10, "the mode of operation display"});
    add_step({K::kWrite, 0x6007, 0, 2, 2, 0, 0, 0, "the abort connection option (disable voltage)"});
    for (const PdoLayout& p : kUnusedPdos) {
      add_step({K::kReadCobId, p.communication_index(), 1, 0, 0, 0, 0, 0, "switching off an unused PDO", &p});
      add_step({K::kDisablePdo, p.communication_index(), 1, 0, 4, 0, 0, 0, "switching off an unused PDO", &p});
    }
    for (const PdoLayout& p : kCyclicTorquePdos) {
      const std::uint16_t comm = p.communication_index(), map = p.mapping_index();
      add_step({K::kReadCobId, comm, 1, 0, 0, 0, 0, 0, "switching the PDO off to map it", &p});
      add_step({K::kDisablePdo, comm, 1, 0, 4, 0, 0, 0, "switching the PDO off to map it", &p});
      add_step({K::kWrite, comm, 2, p.transmission_type, 1, 0, 0, 0, "its transmission type (synchronous)", &p});
      add_step({K::kWrite, map, 0, 0, 1, 0, 0, 0, "clearing its mapping", &p});
      for (int i = 0; i < p.count; ++i) {
        const PdoEntry& e = p.entries[static_cast<std::size_t>(i)];
        add_step({K::kWrite, map, static_cast<std::uint8_t>(i + 1), e.word(), 4, 0, 0, 0, "mapping", &p, &e});
      }
      add_step({K::kWrite, map, 0, static_cast<std::uint32_t>(p.count), 1, 0, 0, 0, "the number of mapped objects", &p});
      add_step({K::kEnablePdo, comm, 1, p.cob_id(c_.node), 4, 0, 0, 0, "switching the PDO on", &p});
    }
    add_step({K::kWrite, 0x1017, 0, c_.heartbeat_ms, 2, 0, 0, 0, "the producer heartbeat time"});
  }

  /// The device name read, up to a NUL (printable ASCII kept, the rest shown as '?').
  void keep_name(const std::uint8_t* d, std::size_t n) noexcept {
    std::size_t k = 0;
    for (; d != nullptr && k < n && k + 1 < sizeof name_ && d[k] != 0; ++k) {  // a NUL ends it
      name_[k] = d[k] >= 0x20 && d[k] < 0x7F ? static_cast<char>(d[k]) : '?';
    }
    name_[k] = '\0';
  }

  /// "1A00h:02 (TPDO1: mapping position actual 6064h:00, 32 bits)" for a message.
  void describe(const Step& s, char* out, std::size_t n) const noexcept {
    if (s.entry != nullptr) {
      std::snprintf(out, n, "%04Xh:%02X (%s: mapping %s %04Xh:%02X, %d bits)", static_cast<unsigned>(s.index),
                    static_cast<unsigned>(s.sub), s.pdo->name, s.entry->name, static_cast<unsigned>(s.entry->index),
                    static_cast<unsigned>(s.entry->sub), static_cast<int>(s.entry->bits));
    } else if (s.pdo != nullptr) {
      std::snprintf(out, n, "%04Xh:%02X (%s: %s)", static_cast<unsigned>(s.index), static_cast<unsigned>(s.sub),
                    s.pdo->name, s.what);
    } else {
      std::snprintf(out, n, "%04Xh:%02X (%s)", static_cast<unsigned>(s.index), static_cast<unsigned>(s.sub), s.what);
    }
  }

  void configure(double now_s) noexcept {
    using K = Step::Kind;
    if (sdo_.busy()) return;
    if (transfer_open_ && (sdo_.state() == SdoClient::State::kAborted || sdo_.state() == SdoClient::State::kTimedOut)) {
      transfer_open_ = false;
      const Step& s = steps_[static_cast<std::size_t>(config_step_)];
      const std::uint32_t code = sdo_.abort_code();
      const bool absent = sdo_.state() == SdoClient::State::kAborted &&
                          (code == abort_code::kNoObject || code == abort_code::kNoSubindex);
      if (absent && s.kind == K::kReadCobId && s.pdo != nullptr && s.pdo->count == 0) {
        config_step_ += 2;  // the drive has no such PDO: nothing to switch off
      } else if (s.kind == K::kReadName && sdo_.state() == SdoClient::State::kAborted) {
        config_step_ += 1;  // 1008h is optional (CiA 301) and only informative: absent, or too long to keep
      } else {
        char where[112];
        describe(s, where, sizeof where);
        fail(now_s, "configure: SDO %s %s: %s (%08Xh)",
             s.kind == K::kCheck || s.kind == K::kReadCobId || s.kind == K::kReadName ? "read" : "write",
             where, sdo_.abort_text(), static_cast<unsigned>(code));
        return;
      }
    } else if (sdo_.state() == SdoClient::State::kDone && transfer_open_) {
      transfer_open_ = false;
      const Step& s = steps_[static_cast<std::size_t>(config_step_)];
      const std::uint32_t v = sdo_.value() & s.mask;
      if (s.kind == K::kCheck && (v < s.lo || v > s.hi)) {
        if (s.index == 0x1000) {
          fail(now_s, "configure: device type 1000h = %08Xh, not a CiA 402 drive (profile 0192h)", sdo_.value());
        } else {
          fail(now_s, "configure: modes of operation display 6061h = %u after 6060h = 10 (cyclic synchronous torque)",
               sdo_.value());
        }
        return;
      }
      if (s.kind == K::kReadCobId) cob_id_read_ = sdo_.value();
      if (s.kind == K::kReadName) keep_name(sdo_.data(), static_cast<std::size_t>(sdo_.size()));
      ++config_step_;
    }
    if (config_step_ >= step_count_) {
      heartbeat_.start(now_s);
      (void)bus_.send(nmt_frame(NmtCommand::kStart, c_.node));
      enter(Phase::kStart, now_s);
      return;
    }
    const Step& s = steps_[static_cast<std::size_t>(config_step_)];
    bool started = false;
    switch (s.kind) {
      case K::kCheck:
      case K::kReadName:
      case K::kReadCobId: started = sdo_.start_upload(s.index, s.sub, now_s); break;
      case K::kWrite: started = sdo_.start_download(s.index, s.sub, s.value, s.size, now_s); break;
      case K::kDisablePdo: started = sdo_.start_download(s.index, s.sub, cob_id_read_ | kPdoNotValid, 4, now_s); break;
      case K::kEnablePdo:
        started = sdo_.start_download(s.index, s.sub, (cob_id_read_ & kPdoNoRtr) | s.value, 4, now_s);
        break;
    }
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
  std::array<Step, kMaxSteps> steps_{};
  int step_count_ = 0;
  bool steps_overflowed_ = false;
  int config_step_ = 0;
  std::uint32_t cob_id_read_ = 0;  // the COB-ID a kReadCobId step read
  bool transfer_open_ = false;
  bool booted_ = false;
  bool have_status_ = false;
  DriveState last_state_ = DriveState::kUnknown;
  std::uint16_t statusword_ = 0, last_cw_ = 0;
  std::int32_t position_ = 0, velocity_ = 0;
  std::int16_t torque_ = 0;
  std::optional<Emergency> emcy_;
  char text_[256] = {};
  char name_[48] = {};
};

}  // namespace backdrive::hal::canopen
