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
// Its PDOs are configurable by SDO as CiA 301 §7.5.2.35-36 asks (four RPDOs
// and four TPDOs, up to 4 objects each, 64 bits at most): a mapping is
// changed only with its PDO switched off (COB-ID bit 31) and its count at 0,
// and only with objects it can map (RPDO: 6040h, 6060h, 6071h; TPDO: 6041h,
// 6061h, 6064h, 606Ch, 6077h), each at its own length; anything else is
// refused with the CiA 301 abort code. TPDOs go out on every n-th SYNC
// (transmission type n = 1..240) with the objects packed in mapping order; an
// RPDO of type 0-240 takes effect at the next SYNC, of type 254/255 at once;
// an RPDO shorter than its mapping is not processed (EMCY 8210h). Its
// power-on mapping is a generic drive's, not backdrive's (RPDO1: controlword;
// RPDO2: controlword + mode; TPDO1: statusword; TPDO2: statusword + mode
// display; TPDO3: statusword + position; TPDO4 off), so a master must write
// its own layout (DriveMaster writes pdo.hpp's).
// The torque it applies (commanded_torque_per_mille) is the target torque
// only while the node is NMT operational and operation is enabled in cyclic
// synchronous torque mode (6060h = 10), zero otherwise. Leaving NMT
// operational while enabled disables voltage (abort connection option 6007h
// = 2). Reset node restores every object's power-on value, reset
// communication those of 1000h-1FFFh (the PDOs included). Faults for tests and
// backdrive-simdrive: a silent heartbeat, a drive that refuses to enable, a
// fault with its EMCY code, silent TPDOs, TPDOs sent late.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/pdo.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <array>

#include <cstddef>
#include <cstdint>

namespace backdrive::hal::canopen {

struct SimDriveOptions {
  int node = 1;
  std::uint16_t heartbeat_ms = 100;     // 1017h at power-on (0: none)
  std::uint32_t vendor_id = 0x000000BD;  // 1018h:1
  int pdos = 4;                          // RPDOs and TPDOs it has, each (1..4; fewer: a smaller drive)
};

class SimDrive {
 public:
  static constexpr std::uint32_t kDeviceType = 0x00020192;  // 1000h: CiA 402, servo drive
  static constexpr std::size_t kDictionarySize = 96;
  static constexpr int kPdos = 4;  // RPDOs and TPDOs each

  SimDrive(can::CanBus& bus, const SimDriveOptions& o) noexcept : bus_(bus), o_(o), sdo_(bus, o.node, od_) {
    init_dictionary(o);
    power_on_od_ = od_;
    // The objects every cycle touches, found once (the dictionary's slots never move).
    heartbeat_time_ = od_.find(0x1017, 0);
    statusword_ = od_.find(kStatuswordIndex, 0);
    position_ = od_.find(0x6064, 0);
    velocity_ = od_.find(0x606C, 0);
    torque_ = od_.find(0x6077, 0);
    refresh_pdos();
  }
  SimDrive(const SimDrive&) = delete;  // the cached objects point into its own dictionary
  SimDrive& operator=(const SimDrive&) = delete;
  /// The dictionary's power-on values from now on (a test's change survives a reset node).
  void keep_as_power_on() noexcept { power_on_od_ = od_; }

 private:
  void init_dictionary(const SimDriveOptions& o) noexcept {
    const auto node = static_cast<std::uint32_t>(o.node);
    od_.add({0x1000, 0, 4, true, false, kDeviceType});
    od_.add({0x1001, 0, 1, true, false, 0});  // error register (bit 0: generic error)
    od_.add(ObjectEntry::text(0x1008, 0, "backdrive-simdrive"));  // manufacturer device name (read segmented)
    od_.add(ObjectEntry::text(0x1009, 0, "simulated"));           // manufacturer hardware version
    od_.add({0x1017, 0, 2, true, true, o.heartbeat_ms});
    od_.add({0x1018, 0, 1, true, false, 1});  // identity: highest sub-index
    od_.add({0x1018, 1, 4, true, false, o.vendor_id});
    // The PDOs (CiA 301 §7.5.2.33-36): communication parameters (COB-ID, transmission type) and
    // mappings, rw; a generic drive's power-on mapping (see the comment at the top).
    struct Default {
      bool transmit;
      int number;
      bool valid;
      std::uint8_t type;
      std::uint32_t map[kPdoMaxEntries];
      int count;
    };
    const Default defaults[] = {
        {false, 1, true, 255, {0x60400010}, 1},
        {false, 2, true, 255, {0x60400010, 0x60600008}, 2},
        {false, 3, false, 255, {}, 0},
        {false, 4, false, 255, {}, 0},
        {true, 1, true, 1, {0x60410010}, 1},
        {true, 2, true, 1, {0x60410010, 0x60610008}, 2},
        {true, 3, true, 1, {0x60410010, 0x60640020}, 2},
        {true, 4, false, 1, {0x60410010, 0x606C0020}, 2},
    };
    for (const Default& d : defaults) {
      if (d.number > o.pdos) continue;
      const std::uint16_t comm = static_cast<std::uint16_t>((d.transmit ? 0x1800 : 0x1400) + d.number - 1);
      const std::uint32_t cob = (d.transmit ? kTpdoBase[d.number - 1] : kRpdoBase[d.number - 1]) + node;
      od_.add({comm, 0, 1, true, false, 2});
      od_.add({comm, 1, 4, true, true, cob | (d.valid ? 0U : kPdoNotValid)});
      od_.add({comm, 2, 1, true, true, d.type});
      const std::uint16_t map = static_cast<std::uint16_t>(comm + 0x200);
      od_.add({map, 0, 1, true, true, static_cast<std::uint32_t>(d.count)});
      for (int i = 0; i < kPdoMaxEntries; ++i) {
        od_.add({map, static_cast<std::uint8_t>(i + 1), 4, true, true, i < d.count ? d.map[i] : 0U});
      }
    }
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
    for (bool& p : rpdo_pending_) p = false;
    pdo_syncs_ = 0;  // the phase of a TPDO sent every n-th SYNC starts afresh
    delayed_count_ = 0;
    nmt_ = NmtState::kPreOperational;
    refresh_pdos();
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
    send_due(now_s);
    const std::uint32_t period_ms = heartbeat_time_ != nullptr ? heartbeat_time_->value : 0U;
    if (period_ms > 0 && !heartbeat_silent_ && now_s - last_heartbeat_s_ >= 1e-3 * period_ms - 1e-9) {
      (void)bus_.send(heartbeat_frame(o_.node, nmt_));
      last_heartbeat_s_ = now_s;
    }
  }

  // --- the plant side
  void set_actual(std::int32_t position_counts, std::int32_t velocity_counts_per_s, std::int16_t torque) noexcept {
    put(position_, static_cast<std::uint32_t>(position_counts));
    put(velocity_, static_cast<std::uint32_t>(velocity_counts_per_s));
    put(torque_, static_cast<std::uint16_t>(torque));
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
  /// TPDOs sent `delay_s` after the SYNC they answer (a slow drive, a congested bus); 0: at once.
  /// At most kMaxDelayed frames wait; more are dropped (counted in delayed_dropped()).
  void set_pdo_delay(double delay_s) noexcept { pdo_delay_s_ = delay_s > 0.0 ? delay_s : 0.0; }
  std::uint64_t delayed_dropped() const noexcept { return delayed_dropped_; }
  /// TPDO frames sent since construction (every TPDO, by its mapping).
  std::uint64_t tpdos_sent() const noexcept { return tpdos_sent_; }
  /// Whether the drive can map index:sub into a TPDO (transmit) or an RPDO (CiA 301 §7.5.2.36).
  static bool mappable(bool transmit, std::uint16_t index, std::uint8_t sub) noexcept {
    if (sub != 0) return false;
    if (transmit) return index == 0x6041 || index == 0x6061 || index == 0x6064 || index == 0x606C || index == 0x6077;
    return index == kControlwordIndex || index == kModesOfOperationIndex || index == 0x6071;
  }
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
    for (bool& p : rpdo_pending_) p = false;
    delayed_count_ = 0;  // PDOs are sent only while operational
    if (state_ == DriveState::kOperationEnabled || state_ == DriveState::kQuickStopActive) {
      state_ = DriveState::kSwitchOnDisabled;
      publish_state();
    }
    nmt_ = next;
  }
  static void put(ObjectEntry* e, std::uint32_t v) noexcept {
    if (e != nullptr) e->value = v & (e->size >= 4 ? 0xFFFFFFFFU : ((1U << (8 * e->size)) - 1U));
  }
  void set(std::uint16_t index, std::uint32_t v) noexcept { put(od_.find(index, 0), v); }
  void publish_state() noexcept { put(statusword_, statusword_bits(state_)); }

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
        case 0x82: {  // reset communication: the communication objects' (1000h-1FFFh) power-on values
          for (std::size_t i = 0; i < power_on_od_.size(); ++i) {
            const ObjectEntry& p = power_on_od_.entry(i);
            if (p.index < 0x1000 || p.index > 0x1FFF) continue;
            if (ObjectEntry* e = od_.find(p.index, p.subindex)) *e = p;
          }
          restart(now_s);
          break;
        }
        default: break;
      }
      return;
    }
    if (nmt_ == NmtState::kStopped) return;  // a stopped node answers NMT only
    if (refuse_pdo_write(f)) return;
    const ObjectEntry* written = nullptr;
    if (sdo_.on_frame(f, &written)) {
      if (written != nullptr) apply_written(written->index, written->value);
      if (written != nullptr && written->index >= 0x1400 && written->index <= 0x1BFF) refresh_pdos();
      return;
    }
    if (nmt_ != NmtState::kOperational) return;
    for (int n = 0; n < kPdos; ++n) {
      const Pdo& p = rx_[static_cast<std::size_t>(n)];
      if (!p.valid || id != static_cast<int>(p.cob)) continue;
      if (f.len < p.bytes) {  // CiA 301 §7.2.2.2: not processed; EMCY 8210h (PDO not processed due to length error)
        Emergency e;
        e.node = o_.node;
        e.error_code = 0x8210;
        e.error_register = 0x11;  // generic + communication
        (void)bus_.send(emcy_frame(e));
        return;
      }
      if (p.type >= 254) {
        apply_rpdo(p, f.data);
      } else {
        for (int i = 0; i < 8; ++i) rpdo_data_[static_cast<std::size_t>(n)][static_cast<std::size_t>(i)] = f.data[i];
        rpdo_pending_[static_cast<std::size_t>(n)] = true;  // synchronous: at the next SYNC
      }
      return;
    }
    if (id == static_cast<int>(kSync)) on_sync(now_s);
  }

  void on_sync(double now_s) noexcept {
    ++syncs_;
    ++pdo_syncs_;
    for (int n = 0; n < kPdos; ++n) {
      if (!rpdo_pending_[static_cast<std::size_t>(n)]) continue;
      rpdo_pending_[static_cast<std::size_t>(n)] = false;
      apply_rpdo(rx_[static_cast<std::size_t>(n)], rpdo_data_[static_cast<std::size_t>(n)].data());
    }
    if (state_ == DriveState::kFaultReactionActive) advance_state(last_cw_);  // 14: to fault
    if (pdos_silent_) return;
    for (const Pdo& p : tx_) {
      if (!p.valid || p.type < 1 || p.type > 240 || pdo_syncs_ % p.type != 0) continue;
      std::uint8_t d[8] = {};
      const int len = pack(p, d);
      const can::Frame t = can::make_frame(p.cob, d, len);
      if (pdo_delay_s_ > 0.0) {
        delay(t, now_s + pdo_delay_s_);
      } else {
        (void)bus_.send(t);
        ++tpdos_sent_;
      }
    }
  }

  // --- the PDOs, as the dictionary configures them (refresh_pdos() reads it after each change)
  struct Pdo {
    bool valid = false;
    std::uint32_t cob = 0;   // 11-bit identifier
    std::uint32_t type = 0;  // transmission type
    int count = 0;
    int bytes = 0;
    std::array<ObjectEntry*, kPdoMaxEntries> objects{};  // nullptr: a mapped object the drive does not have
    std::array<int, kPdoMaxEntries> object_bytes{};
  };
  std::uint32_t value(std::uint16_t index, std::uint8_t sub) noexcept { return od_.value(index, sub).value_or(0); }
  void refresh_pdos() noexcept {
    for (int n = 0; n < kPdos; ++n) {
      for (const bool transmit : {false, true}) {
        Pdo& p = (transmit ? tx_ : rx_)[static_cast<std::size_t>(n)];
        p = Pdo{};
        if (n >= o_.pdos) continue;
        const auto comm = static_cast<std::uint16_t>((transmit ? 0x1800 : 0x1400) + n);
        const std::uint32_t cob = value(comm, 1);
        p.valid = (cob & kPdoNotValid) == 0;
        p.cob = cob & 0x7FF;
        p.type = value(comm, 2);
        const auto map = static_cast<std::uint16_t>(comm + 0x200);
        const std::uint32_t count = value(map, 0);
        p.count = static_cast<int>(count > kPdoMaxEntries ? kPdoMaxEntries : count);
        int bits = 0;
        for (int i = 0; i < p.count; ++i) {
          const std::uint32_t w = value(map, static_cast<std::uint8_t>(i + 1));
          p.objects[static_cast<std::size_t>(i)] = od_.find(static_cast<std::uint16_t>(w >> 16), static_cast<std::uint8_t>(w >> 8));
          p.object_bytes[static_cast<std::size_t>(i)] = static_cast<int>(w & 0xFF) / 8;
          bits += static_cast<int>(w & 0xFF);
        }
        p.bytes = bits / 8;
      }
    }
  }
  /// A TPDO's frame: the mapped objects, little-endian, in mapping order; its length.
  static int pack(const Pdo& p, std::uint8_t* d) noexcept {
    int at = 0;
    for (int i = 0; i < p.count; ++i) {
      const ObjectEntry* e = p.objects[static_cast<std::size_t>(i)];
      const std::uint32_t v = e != nullptr ? e->value : 0U;
      for (int b = 0; b < p.object_bytes[static_cast<std::size_t>(i)] && at < 8; ++b) d[at++] = static_cast<std::uint8_t>(v >> (8 * b));
    }
    return at;
  }
  /// An RPDO's data into the mapped objects, each with its effect (the controlword moves the state machine).
  void apply_rpdo(const Pdo& p, const std::uint8_t* d) noexcept {
    int at = 0;
    for (int i = 0; i < p.count; ++i) {
      std::uint32_t v = 0;
      for (int b = 0; b < p.object_bytes[static_cast<std::size_t>(i)] && at < 8; ++b) {
        v |= static_cast<std::uint32_t>(d[at++]) << (8 * b);
      }
      if (ObjectEntry* e = p.objects[static_cast<std::size_t>(i)]) {
        e->value = v;
        apply_written(e->index, v);
      }
    }
  }
  /// What a written object does.
  void apply_written(std::uint16_t index, std::uint32_t v) noexcept {
    if (index == kControlwordIndex) advance_state(static_cast<std::uint16_t>(v));
    if (index == kModesOfOperationIndex) {
      mode_ = static_cast<std::int8_t>(v);
      set(0x6061, v);
    }
    if (index == 0x6071) target_torque_ = static_cast<std::int16_t>(v);
  }
  /// CiA 301 §7.5.2.35-36: the PDO parameters a download may not change; true when refused
  /// (the abort sent). Everything else goes to the SDO server.
  bool refuse_pdo_write(const can::Frame& f) noexcept {
    if (can::standard_id(f) != static_cast<int>(kSdoRxBase) + o_.node) return false;
    const std::optional<Sdo> s = decode_sdo(f);
    if (!s || s->kind != SdoKind::kDownloadRequest || s->index < 0x1400 || s->index > 0x1BFF) return false;
    if (!s->expedited) {  // the PDO parameters are 1-4 bytes: their rules apply to expedited writes only
      (void)bus_.send(sdo_abort(o_.node, s->index, s->subindex, 0x06010000, true));  // unsupported access
      return true;
    }
    const int n = s->index & 0xFF;
    const bool transmit = s->index >= 0x1800;
    const bool mapping = (s->index & 0x0200) != 0;
    if (n >= kPdos || n >= o_.pdos) return false;  // no such PDO: the server says so
    const auto comm = static_cast<std::uint16_t>((transmit ? 0x1800 : 0x1400) + n);
    std::uint32_t code = 0;
    if (!mapping && s->subindex == 1) {
      const std::uint32_t now = value(comm, 1);
      if ((s->value & 0x20000000U) != 0) {
        code = 0x06090030;  // a 29-bit identifier: not supported
      } else if ((s->value & 0x7FF) == 0) {
        code = 0x06090030;
      } else if ((now & kPdoNotValid) == 0 && (s->value & kPdoNotValid) == 0 && (s->value & 0x7FF) != (now & 0x7FF)) {
        code = 0x06090030;  // a valid PDO's identifier changes only while it is switched off
      }
    } else if (!mapping && s->subindex == 2) {
      const bool ok = transmit ? (s->value >= 1 && s->value <= 240) : (s->value <= 240 || s->value >= 254);
      if (!ok) code = 0x06090030;  // TPDO: only synchronous types 1-240 are simulated
    } else if (mapping && s->subindex == 0) {
      if ((value(comm, 1) & kPdoNotValid) == 0) {
        code = 0x08000022;  // the PDO is valid: switch it off first
      } else if (s->value > kPdoMaxEntries) {
        code = 0x06090031;
      } else {
        int bits = 0;
        for (std::uint32_t i = 1; i <= s->value; ++i) {
          const std::uint32_t w = value(s->index, static_cast<std::uint8_t>(i));
          if (!mappable(transmit, static_cast<std::uint16_t>(w >> 16), static_cast<std::uint8_t>(w >> 8))) {
            code = 0x06040041;
          }
          bits += static_cast<int>(w & 0xFF);
        }
        if (code == 0 && bits > kPdoMaxBits) code = 0x06040042;
      }
    } else if (mapping && s->subindex >= 1 && s->subindex <= kPdoMaxEntries) {
      const auto index = static_cast<std::uint16_t>(s->value >> 16);
      const auto sub = static_cast<std::uint8_t>(s->value >> 8);
      const ObjectEntry* e = od_.find(index, sub);
      if (value(s->index, 0) != 0) {
        code = 0x08000022;  // the mapping is in use: set its count to 0 first
      } else if (s->value != 0 && (e == nullptr || !mappable(transmit, index, sub) || (s->value & 0xFF) != 8U * e->size)) {
        code = 0x06040041;
      }
    }
    if (code == 0) return false;
    (void)bus_.send(sdo_abort(o_.node, s->index, s->subindex, code, true));
    return true;
  }
  /// A TPDO to send at due_s.
  void delay(const can::Frame& f, double due_s) noexcept {
    if (delayed_count_ == kMaxDelayed) {
      ++delayed_dropped_;
      return;
    }
    delayed_[static_cast<std::size_t>(delayed_count_++)] = Delayed{f, due_s};
  }
  void send_due(double now_s) noexcept {
    int kept = 0;
    for (int i = 0; i < delayed_count_; ++i) {
      const Delayed& d = delayed_[static_cast<std::size_t>(i)];
      if (d.due_s <= now_s + 1e-9) {
        (void)bus_.send(d.frame);
        ++tpdos_sent_;
      } else {
        delayed_[static_cast<std::size_t>(kept++)] = d;
      }
    }
    delayed_count_ = kept;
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
  std::uint64_t pdo_syncs_ = 0;  // SYNCs since the last reset (the TPDOs' n-th SYNC)
  bool pdos_silent_ = false;
  std::array<Pdo, kPdos> rx_{}, tx_{};
  ObjectEntry* heartbeat_time_ = nullptr;
  ObjectEntry* statusword_ = nullptr;
  ObjectEntry* position_ = nullptr;
  ObjectEntry* velocity_ = nullptr;
  ObjectEntry* torque_ = nullptr;
  std::array<bool, kPdos> rpdo_pending_{};  // a synchronous RPDO received, for the next SYNC
  std::array<std::array<std::uint8_t, 8>, kPdos> rpdo_data_{};
  struct Delayed {
    can::Frame frame{};
    double due_s = 0.0;
  };
  static constexpr int kMaxDelayed = 2048;  // 1 s of a 1 kHz drive's TPDO1 and TPDO2
  std::array<Delayed, kMaxDelayed> delayed_{};
  int delayed_count_ = 0;
  double pdo_delay_s_ = 0.0;
  std::uint64_t delayed_dropped_ = 0, tpdos_sent_ = 0;
};

}  // namespace backdrive::hal::canopen
