#pragma once
// The SDO protocol's two ends (CiA 301 §7.2.4), expedited transfers (objects
// of up to 4 bytes: everything a servo's bring-up writes and reads):
//
//   SdoClient  the master's end: one transfer at a time to one node, never
//              blocking: start it, feed it the frames the bus receives, poll
//              it with the time; it ends done, aborted by the server (with
//              the CiA 301 abort code and its text), or timed out (then it
//              sends the abort 0504 0000h itself, as CiA 301 asks).
//   SdoServer  a slave's end over an ObjectDictionary: answers uploads and
//              downloads, and aborts with the code CiA 301 gives for each
//              refusal (no object, no sub-index, read-only, write-only,
//              length mismatch, a segmented transfer it does not serve).
//
// Both are noexcept and allocate nothing after construction.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"

#include <array>
#include <cstdint>
#include <optional>

namespace backdrive::hal::canopen {

namespace abort_code {
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kCommand = 0x05040001;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kLength = 0x06070010;
inline constexpr std::uint32_t kLengthHigh = 0x06070012;
inline constexpr std::uint32_t kLengthLow = 0x06070013;
inline constexpr std::uint32_t kNoSubindex = 0x06090011;
}  // namespace abort_code

class SdoClient {
 public:
  enum class State : std::uint8_t { kIdle, kBusy, kDone, kAborted, kTimedOut };

  SdoClient(can::CanBus& bus, int node, double timeout_s = 0.1) noexcept
      : bus_(bus), node_(node), timeout_s_(timeout_s > 0.0 ? timeout_s : 0.1) {}

  /// Forget any transfer (a new bring-up): idle, nothing pending.
  void reset() noexcept {
    state_ = State::kIdle;
    value_ = 0;
    size_ = 0;
    abort_ = 0;
  }

  /// Write `size` (1..4) bytes of `value` to index:sub. False while a transfer is under way or the send failed.
  bool start_download(std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size, double now_s) noexcept {
    return start(sdo_download_request(node_, index, sub, value, size), index, sub, false, now_s);
  }
  /// Read index:sub (up to 4 bytes, expedited).
  bool start_upload(std::uint16_t index, std::uint8_t sub, double now_s) noexcept {
    return start(sdo_upload_request(node_, index, sub), index, sub, true, now_s);
  }

  /// A frame from the bus; true if it was this transfer's answer.
  bool on_frame(const can::Frame& f) noexcept {
    if (state_ != State::kBusy) return false;
    const std::optional<Sdo> s = decode_sdo(f);
    if (!s || s->node != node_ || can::standard_id(f) != static_cast<int>(kSdoTxBase) + node_) return false;
    if (s->index != index_ || s->subindex != sub_) return false;  // an answer to another transfer
    if (s->kind == SdoKind::kAbort) {
      abort_ = s->value;
      state_ = State::kAborted;
    } else if (upload_ && s->kind == SdoKind::kUploadResponse) {
      if (!s->expedited) {  // a segmented transfer: not served yet; abort it (CiA 301: command not valid)
        (void)bus_.send(sdo_abort(node_, index_, sub_, abort_code::kCommand, false));
        abort_ = abort_code::kCommand;
        state_ = State::kAborted;
      } else {
        value_ = s->value;
        size_ = s->size;
        state_ = State::kDone;
      }
    } else if (!upload_ && s->kind == SdoKind::kDownloadResponse) {
      state_ = State::kDone;
    } else {
      return false;
    }
    return true;
  }

  /// The time now: a transfer unanswered for timeout_s is aborted (0504 0000h sent to the server).
  void poll(double now_s) noexcept {
    if (state_ == State::kBusy && now_s - started_s_ > timeout_s_) {
      (void)bus_.send(sdo_abort(node_, index_, sub_, abort_code::kTimeout, false));
      abort_ = abort_code::kTimeout;
      state_ = State::kTimedOut;
    }
  }

  State state() const noexcept { return state_; }
  bool busy() const noexcept { return state_ == State::kBusy; }
  /// The value read (kDone after an upload) and its size in bytes (0: not indicated).
  std::uint32_t value() const noexcept { return value_; }
  int size() const noexcept { return size_; }
  /// The abort code (kAborted: the server's; kTimedOut: 0504 0000h) and its CiA 301 text.
  std::uint32_t abort_code() const noexcept { return abort_; }
  const char* abort_text() const noexcept { return sdo_abort_text(abort_); }
  int node() const noexcept { return node_; }

 private:
  bool start(const can::Frame& request, std::uint16_t index, std::uint8_t sub, bool upload, double now_s) noexcept {
    if (state_ == State::kBusy) return false;
    index_ = index;
    sub_ = sub;
    upload_ = upload;
    value_ = 0;
    size_ = 0;
    abort_ = 0;
    started_s_ = now_s;
    if (bus_.send(request) != can::BusStatus::kOk) {
      state_ = State::kIdle;
      return false;
    }
    state_ = State::kBusy;
    return true;
  }

  can::CanBus& bus_;
  int node_;
  double timeout_s_;
  State state_ = State::kIdle;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  bool upload_ = false;
  std::uint32_t value_ = 0;
  int size_ = 0;
  std::uint32_t abort_ = 0;
  double started_s_ = 0.0;
};

/// One object of up to 4 bytes in a slave's dictionary.
struct ObjectEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 4;  // bytes (1..4)
  bool readable = true;
  bool writable = true;
  std::uint32_t value = 0;
};

/// A fixed-capacity object dictionary (found by index and sub-index).
template <std::size_t Capacity>
class ObjectDictionary {
 public:
  /// Add (or replace) an entry; false when full. Outside the loop.
  bool add(const ObjectEntry& e) noexcept {
    if (ObjectEntry* found = find(e.index, e.subindex)) {
      *found = e;
      return true;
    }
    if (count_ == Capacity) return false;
    entries_[count_++] = e;
    return true;
  }
  ObjectEntry* find(std::uint16_t index, std::uint8_t sub) noexcept {
    for (std::size_t i = 0; i < count_; ++i) {
      if (entries_[i].index == index && entries_[i].subindex == sub) return &entries_[i];
    }
    return nullptr;
  }
  bool has_index(std::uint16_t index) const noexcept {
    for (std::size_t i = 0; i < count_; ++i) {
      if (entries_[i].index == index) return true;
    }
    return false;
  }
  /// The entries, in the order they were added (for a listing such as an EDS check).
  std::size_t size() const noexcept { return count_; }
  const ObjectEntry& entry(std::size_t i) const noexcept { return entries_[i < count_ ? i : 0]; }
  std::optional<std::uint32_t> value(std::uint16_t index, std::uint8_t sub) noexcept {
    const ObjectEntry* e = find(index, sub);
    if (e == nullptr) return std::nullopt;
    return e->value;
  }

 private:
  std::array<ObjectEntry, Capacity> entries_{};
  std::size_t count_ = 0;
};

template <std::size_t Capacity>
class SdoServer {
 public:
  SdoServer(can::CanBus& bus, int node, ObjectDictionary<Capacity>& od) noexcept : bus_(bus), node_(node), od_(od) {}

  /// A frame from the bus; true if it was an SDO request to this node (answered).
  /// `written` (optional) receives the entry a download changed.
  bool on_frame(const can::Frame& f, const ObjectEntry** written = nullptr) noexcept {
    if (can::standard_id(f) != static_cast<int>(kSdoRxBase) + node_) return false;
    const std::optional<Sdo> s = decode_sdo(f);
    if (!s) {
      // a request this server cannot read (a segmented or block transfer, a bad specifier)
      const std::uint16_t index = f.len >= 3 ? static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8)) : 0;
      const std::uint8_t sub = f.len >= 4 ? f.data[3] : 0;
      (void)bus_.send(sdo_abort(node_, index, sub, abort_code::kCommand, true));
      return true;
    }
    if (s->kind == SdoKind::kAbort) return true;  // the client gave up: nothing to answer
    ObjectEntry* e = od_.find(s->index, s->subindex);
    const std::uint32_t missing = od_.has_index(s->index) ? abort_code::kNoSubindex : abort_code::kNoObject;
    if (s->kind == SdoKind::kUploadRequest) {
      if (e == nullptr) return refuse(*s, missing);
      if (!e->readable) return refuse(*s, abort_code::kWriteOnly);
      (void)bus_.send(sdo_upload_response(node_, s->index, s->subindex, e->value, e->size));
      return true;
    }
    if (s->kind == SdoKind::kDownloadRequest) {
      if (e == nullptr) return refuse(*s, missing);
      if (!e->writable) return refuse(*s, abort_code::kReadOnly);
      if (s->size != 0 && s->size != e->size) {
        return refuse(*s, s->size > e->size ? abort_code::kLengthHigh : abort_code::kLengthLow);
      }
      const std::uint32_t mask = e->size >= 4 ? 0xFFFFFFFFU : ((1U << (8 * e->size)) - 1U);
      e->value = s->value & mask;
      if (written != nullptr) *written = e;
      (void)bus_.send(sdo_download_response(node_, s->index, s->subindex));
      return true;
    }
    return refuse(*s, abort_code::kCommand);  // a server's frame on the client's identifier
  }

 private:
  bool refuse(const Sdo& s, std::uint32_t code) noexcept {
    (void)bus_.send(sdo_abort(node_, s.index, s.subindex, code, true));
    return true;
  }

  can::CanBus& bus_;
  int node_;
  ObjectDictionary<Capacity>& od_;
};

/// The heartbeat consumer (CiA 301 §7.2.8.3.2, object 1016h): a node whose heartbeat is older
/// than its consumer time is lost (a fault for the loop); a boot-up message after the node was
/// seen operational means it reset.
class HeartbeatMonitor {
 public:
  static constexpr int kMaxNodes = 8;

  /// Watch `node` with `timeout_s` (the consumer heartbeat time); false when full.
  bool watch(int node, double timeout_s) noexcept {
    if (!valid_node(node) || !(timeout_s > 0.0) || count_ == kMaxNodes) return false;
    nodes_[count_++] = Watched{node, timeout_s};
    return true;
  }
  /// A frame from the bus; true if it was a watched node's heartbeat or boot-up.
  bool on_frame(const can::Frame& f, double now_s) noexcept {
    const std::optional<Heartbeat> hb = decode_heartbeat(f);
    if (!hb) return false;
    for (int i = 0; i < count_; ++i) {
      Watched& w = nodes_[i];
      if (w.node != hb->node) continue;
      if (hb->state == NmtState::kBootUp && w.seen) w.rebooted = true;
      w.seen = true;
      w.last_s = now_s;
      w.state = hb->state;
      return true;
    }
    return false;
  }
  /// The first watched node that is lost at `now_s` (never seen within its timeout of
  /// the start, or silent for longer than it), or 0 when none is.
  int lost(double now_s) const noexcept {
    for (int i = 0; i < count_; ++i) {
      const Watched& w = nodes_[i];
      if (now_s - (w.seen ? w.last_s : start_s_) > w.timeout_s) return w.node;
    }
    return 0;
  }
  /// The first watched node that sent a boot-up after it had been seen (it reset), or 0.
  int rebooted() const noexcept {
    for (int i = 0; i < count_; ++i) {
      if (nodes_[i].rebooted) return nodes_[i].node;
    }
    return 0;
  }
  /// The time the watch starts (a node is lost if it is not heard from within its timeout of it).
  void start(double now_s) noexcept { start_s_ = now_s; }
  std::optional<NmtState> state(int node) const noexcept {
    for (int i = 0; i < count_; ++i) {
      if (nodes_[i].node == node && nodes_[i].seen) return nodes_[i].state;
    }
    return std::nullopt;
  }

 private:
  struct Watched {
    int node = 0;
    double timeout_s = 0.0;
    double last_s = 0.0;
    bool seen = false;
    bool rebooted = false;
    NmtState state = NmtState::kBootUp;
  };
  std::array<Watched, kMaxNodes> nodes_{};
  int count_ = 0;
  double start_s_ = 0.0;
};

}  // namespace backdrive::hal::canopen
