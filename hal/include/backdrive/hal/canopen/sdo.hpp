#pragma once
// The SDO protocol's two ends (CiA 301 §7.2.4), expedited and segmented
// transfers (§7.2.4.3; block transfers are not served):
//
//   SdoClient  the master's end: one transfer at a time to one node, never
//              blocking: start it, feed it the frames the bus receives, poll
//              it with the time; it ends done, aborted (by the server, or by
//              itself on a protocol error, which it sends to the server:
//              toggle 0503 0000h, command 0504 0001h, out of memory
//              0504 0005h, length 0607 0010h), or timed out (then it sends
//              the abort 0504 0000h itself, as CiA 301 asks). A segmented
//              upload (an object of more than 4 bytes: a VISIBLE_STRING such
//              as 1008h) is read into a fixed buffer of kMaxData bytes; a
//              download of more than 4 bytes is sent in segments.
//   SdoServer  a slave's end over an ObjectDictionary: answers uploads and
//              downloads, expedited for the numbers of up to 4 bytes and
//              segmented for the byte-string objects longer than that, and
//              aborts with the code CiA 301 gives for each refusal (no
//              object, no sub-index, read-only, write-only, length mismatch,
//              toggle, a command it does not serve).
//
// Both are noexcept and allocate nothing after construction.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace backdrive::hal::canopen {

namespace abort_code {  // CiA 301 §7.2.4.3.17, Table 22
inline constexpr std::uint32_t kToggle = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kCommand = 0x05040001;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kLength = 0x06070010;
inline constexpr std::uint32_t kLengthHigh = 0x06070012;
inline constexpr std::uint32_t kLengthLow = 0x06070013;
inline constexpr std::uint32_t kNoSubindex = 0x06090011;
}  // namespace abort_code

namespace detail {
inline std::uint32_t pack_le(const std::uint8_t* d, std::size_t n) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n && i < 4; ++i) v |= static_cast<std::uint32_t>(d[i]) << (8 * i);
  return v;
}
inline void unpack_le(std::uint32_t v, std::uint8_t* d, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n && i < 4; ++i) d[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
}  // namespace detail

class SdoClient {
 public:
  enum class State : std::uint8_t { kIdle, kBusy, kDone, kAborted, kTimedOut };
  /// The most bytes one transfer carries (a segmented upload's buffer; a download's copy).
  static constexpr std::size_t kMaxData = 64;

  SdoClient(can::CanBus& bus, int node, double timeout_s = 0.1) noexcept
      : bus_(bus), node_(node), timeout_s_(timeout_s > 0.0 ? timeout_s : 0.1) {}

  /// Forget any transfer (a new bring-up): idle, nothing pending.
  void reset() noexcept {
    state_ = State::kIdle;
    value_ = 0;
    size_ = 0;
    abort_ = 0;
    answered_ = false;
  }

  /// Write `size` (1..4) bytes of `value` to index:sub. False while a transfer is under way or the send failed.
  bool start_download(std::uint16_t index, std::uint8_t sub, std::uint32_t value, int size, double now_s) noexcept {
    segmented_ = false;
    return start(sdo_download_request(node_, index, sub, value, size), index, sub, Phase::kInitiateDownload, now_s);
  }
  /// Write the `n` bytes at `data` to index:sub: expedited when n is 1..4, segmented otherwise
  /// (CiA 301 §7.2.4.3.3-4; the bytes are copied). False while a transfer is under way, when n
  /// exceeds kMaxData (or data is null with n > 0), or when the send failed.
  bool start_download_bytes(std::uint16_t index, std::uint8_t sub, const std::uint8_t* data, std::size_t n,
                            double now_s) noexcept {
    if (state_ == State::kBusy || n > kMaxData || (data == nullptr && n > 0)) return false;
    if (n >= 1 && n <= 4) {
      segmented_ = false;
      return start(sdo_download_request(node_, index, sub, detail::pack_le(data, n), static_cast<int>(n)), index, sub,
                   Phase::kInitiateDownload, now_s);
    }
    for (std::size_t i = 0; i < n; ++i) data_[i] = data[i];
    segmented_ = true;
    total_ = n;
    return start(sdo_download_segmented_request(node_, index, sub, static_cast<std::uint32_t>(n)), index, sub,
                 Phase::kInitiateDownload, now_s);
  }
  /// Read index:sub: expedited (up to 4 bytes, value()), or segmented when the server says so
  /// (up to kMaxData bytes, data()); size() is the number of bytes either way.
  bool start_upload(std::uint16_t index, std::uint8_t sub, double now_s) noexcept {
    return start(sdo_upload_request(node_, index, sub), index, sub, Phase::kInitiateUpload, now_s);
  }

  /// A frame from the bus; true if it was this transfer's (an answer, or a protocol error that
  /// aborted it). Answers naming another object, and while the transfer is being initiated any
  /// frame that is not its answer, are not this transfer's (they may be late answers to an
  /// earlier one); once segments flow, any other frame from the server aborts it (0504 0001h).
  bool on_frame(const can::Frame& f) noexcept {
    if (state_ != State::kBusy) return false;
    if (can::standard_id(f) != static_cast<int>(kSdoTxBase) + node_) return false;
    const std::optional<Sdo> s = decode_sdo(f);
    const bool in_segments = phase_ == Phase::kUploadSegments || phase_ == Phase::kDownloadSegments;
    if (!s) {
      if (!in_segments) return false;
      return fail(abort_code::kCommand);
    }
    if (has_multiplexer(s->kind) && (s->index != index_ || s->subindex != sub_)) return false;  // another object's
    if (s->kind == SdoKind::kAbort) {
      abort_ = s->value;
      state_ = State::kAborted;
      return true;
    }
    switch (phase_) {
      case Phase::kInitiateUpload: {
        if (s->kind != SdoKind::kUploadResponse) return false;
        if (s->expedited) {
          value_ = s->value;
          size_ = s->size;
          detail::unpack_le(value_, data_.data(), 4);
          state_ = State::kDone;
          return true;
        }
        // CiA 301 §7.2.4.3.6: a segmented upload; the size, when indicated, must fit the buffer
        if (s->size_indicated && s->value > kMaxData) return fail(abort_code::kOutOfMemory);
        size_indicated_ = s->size_indicated;
        total_ = s->value;
        received_ = 0;
        toggle_ = false;
        phase_ = Phase::kUploadSegments;
        answered_ = true;
        (void)bus_.send(sdo_upload_segment_request(node_, toggle_));  // a lost send: the timeout ends it
        return true;
      }
      case Phase::kInitiateDownload: {
        if (s->kind != SdoKind::kDownloadResponse) return false;
        if (!segmented_) {
          state_ = State::kDone;
          return true;
        }
        sent_ = 0;
        toggle_ = false;
        phase_ = Phase::kDownloadSegments;
        send_download_segment();
        return true;
      }
      case Phase::kUploadSegments: {  // CiA 301 §7.2.4.3.7
        if (s->kind != SdoKind::kUploadSegmentResponse) return fail(abort_code::kCommand);
        if (s->toggle != toggle_) return fail(abort_code::kToggle);
        if (size_indicated_ && received_ + s->data_len > total_) return fail(abort_code::kLength);
        if (received_ + s->data_len > kMaxData) return fail(abort_code::kOutOfMemory);
        for (std::size_t i = 0; i < s->data_len; ++i) data_[received_ + i] = s->data[i];
        received_ += s->data_len;
        if (s->last) {
          if (size_indicated_ && received_ != total_) return fail(abort_code::kLength);
          size_ = static_cast<int>(received_);
          state_ = State::kDone;
          return true;
        }
        toggle_ = !toggle_;
        answered_ = true;
        (void)bus_.send(sdo_upload_segment_request(node_, toggle_));
        return true;
      }
      case Phase::kDownloadSegments: {  // CiA 301 §7.2.4.3.4
        if (s->kind != SdoKind::kDownloadSegmentResponse) return fail(abort_code::kCommand);
        if (s->toggle != toggle_) return fail(abort_code::kToggle);
        if (sent_ == total_) {
          state_ = State::kDone;
          return true;
        }
        toggle_ = !toggle_;
        send_download_segment();
        return true;
      }
    }
    return false;
  }

  /// The time now: a transfer unanswered for timeout_s (from its start, or from the last
  /// segment answered before this poll) is aborted (0504 0000h sent to the server).
  void poll(double now_s) noexcept {
    if (state_ != State::kBusy) return;
    if (answered_) {  // on_frame has no clock: a segment answered since the last poll restarts the timer now
      answered_ = false;
      started_s_ = now_s;
    }
    if (now_s - started_s_ > timeout_s_) {
      (void)bus_.send(sdo_abort(node_, index_, sub_, abort_code::kTimeout, false));
      abort_ = abort_code::kTimeout;
      state_ = State::kTimedOut;
    }
  }

  State state() const noexcept { return state_; }
  bool busy() const noexcept { return state_ == State::kBusy; }
  /// The value read (kDone after an expedited upload; 0 after a segmented one).
  std::uint32_t value() const noexcept { return value_; }
  /// The bytes read (kDone after an upload): an expedited upload's `size()` bytes of value()
  /// (little-endian), or a segmented upload's.
  const std::uint8_t* data() const noexcept { return data_.data(); }
  /// The number of bytes read (kDone after an upload; an expedited one that did not indicate its size: 0).
  int size() const noexcept { return size_; }
  /// The abort code (kAborted: the server's or the client's own, sent to the server;
  /// kTimedOut: 0504 0000h) and its CiA 301 text.
  std::uint32_t abort_code() const noexcept { return abort_; }
  const char* abort_text() const noexcept { return sdo_abort_text(abort_); }
  int node() const noexcept { return node_; }

 private:
  enum class Phase : std::uint8_t { kInitiateUpload, kInitiateDownload, kUploadSegments, kDownloadSegments };

  bool start(const can::Frame& request, std::uint16_t index, std::uint8_t sub, Phase phase, double now_s) noexcept {
    if (state_ == State::kBusy) return false;
    index_ = index;
    sub_ = sub;
    phase_ = phase;
    value_ = 0;
    size_ = 0;
    abort_ = 0;
    answered_ = false;
    started_s_ = now_s;
    if (bus_.send(request) != can::BusStatus::kOk) {
      state_ = State::kIdle;
      return false;
    }
    state_ = State::kBusy;
    return true;
  }
  /// The client's own abort: sent to the server, and the transfer ends kAborted with `code`.
  bool fail(std::uint32_t code) noexcept {
    (void)bus_.send(sdo_abort(node_, index_, sub_, code, false));
    abort_ = code;
    state_ = State::kAborted;
    return true;
  }
  void send_download_segment() noexcept {
    const std::size_t n = total_ - sent_ > kSdoSegmentBytes ? kSdoSegmentBytes : total_ - sent_;
    const bool last = sent_ + n == total_;
    (void)bus_.send(sdo_download_segment(node_, toggle_, data_.data() + sent_, n, last));
    sent_ += n;
    answered_ = true;
  }

  can::CanBus& bus_;
  int node_;
  double timeout_s_;
  State state_ = State::kIdle;
  Phase phase_ = Phase::kInitiateUpload;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  std::uint32_t value_ = 0;
  int size_ = 0;
  std::uint32_t abort_ = 0;
  double started_s_ = 0.0;
  bool answered_ = false;  // a segment answered since the last poll
  // a segmented transfer
  bool segmented_ = false;       // the download under way is segmented
  bool size_indicated_ = false;  // the upload's initiate indicated its size (total_)
  bool toggle_ = false;          // the toggle of the segment requested or sent last
  std::size_t total_ = 0;        // the bytes of the transfer (a download's; an upload's indicated size)
  std::size_t received_ = 0;     // an upload's bytes received
  std::size_t sent_ = 0;         // a download's bytes sent
  std::array<std::uint8_t, kMaxData> data_{};
};

/// The most bytes a byte-string object holds (VISIBLE_STRING, OCTET_STRING, DOMAIN).
inline constexpr std::size_t kMaxObjectBytes = 64;

/// One object in a slave's dictionary: a number of up to 4 bytes in `value` (built with the
/// six leading members, `{index, sub, size, readable, writable, value}`), or a byte string
/// (capacity > 0: a VISIBLE_STRING 0009h, OCTET_STRING 000Ah or DOMAIN 000Fh, CiA 301 data types) whose `size`
/// bytes are in `bytes`: uploaded expedited when they are 1..4, segmented otherwise, and
/// written by a download of up to `capacity` bytes (its length becomes `size`).
struct ObjectEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 4;  // bytes: a number's 1..4, a byte string's 0..capacity
  bool readable = true;
  bool writable = true;
  std::uint32_t value = 0;  // a number's value (a byte string's: unused, 0)
  std::uint8_t capacity = 0;  // a byte string's most bytes (1..kMaxObjectBytes); 0: a number
  std::uint8_t bytes[kMaxObjectBytes] = {};

  bool is_bytes() const noexcept { return capacity > 0; }

  /// A byte string of `n` bytes at `data` (more than `room` are cut), with room for `room`
  /// bytes (its capacity, clamped to 1..kMaxObjectBytes; 0: kMaxObjectBytes).
  static ObjectEntry octets(std::uint16_t object_index, std::uint8_t object_sub, const std::uint8_t* data,
                            std::size_t n, bool can_read = true, bool can_write = false, std::size_t room = 0) noexcept {
    ObjectEntry e;
    e.index = object_index;
    e.subindex = object_sub;
    e.readable = can_read;
    e.writable = can_write;
    e.capacity = static_cast<std::uint8_t>(room == 0 || room > kMaxObjectBytes ? kMaxObjectBytes : room);
    const std::size_t cap = e.capacity;
    const std::size_t len = data == nullptr ? 0 : (n > cap ? cap : n);
    for (std::size_t i = 0; i < len; ++i) e.bytes[i] = data[i];
    e.size = static_cast<std::uint8_t>(len);
    return e;
  }
  /// A VISIBLE_STRING (e.g. 1008h, manufacturer device name): the characters of `chars` up to
  /// its terminating NUL (which is not part of the object), cut at `room`.
  static ObjectEntry text(std::uint16_t object_index, std::uint8_t object_sub, const char* chars,
                          bool can_read = true, bool can_write = false, std::size_t room = 0) noexcept {
    std::size_t n = 0;
    while (chars != nullptr && chars[n] != '\0' && n < kMaxObjectBytes) ++n;
    return octets(object_index, object_sub, reinterpret_cast<const std::uint8_t*>(chars), n, can_read, can_write,
                  room);
  }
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
  /// A number's value (a byte string's is 0: see bytes()).
  std::optional<std::uint32_t> value(std::uint16_t index, std::uint8_t sub) noexcept {
    const ObjectEntry* e = find(index, sub);
    if (e == nullptr) return std::nullopt;
    return e->value;
  }
  /// A byte string's bytes (its length is the entry's size); nullptr for a number or no entry.
  const std::uint8_t* bytes(std::uint16_t index, std::uint8_t sub) noexcept {
    const ObjectEntry* e = find(index, sub);
    return e != nullptr && e->is_bytes() ? e->bytes : nullptr;
  }

 private:
  std::array<ObjectEntry, Capacity> entries_{};
  std::size_t count_ = 0;
};

/// The server end. One transfer is open at a time: a new initiate (upload or download) replaces
/// an open segmented one, and the client's abort closes it. The server has no clock, so it
/// does not time out a stalled segmented transfer (CiA 301 §7.2.4.3 lets either side abort on
/// a timeout; here the client does): it stays open until the next initiate or abort.
template <std::size_t Capacity>
class SdoServer {
 public:
  SdoServer(can::CanBus& bus, int node, ObjectDictionary<Capacity>& od) noexcept : bus_(bus), node_(node), od_(od) {}

  /// A frame from the bus; true if it was an SDO request to this node (answered).
  /// `written` (optional) receives the entry a download changed (a segmented one's when its last segment came).
  bool on_frame(const can::Frame& f, const ObjectEntry** written = nullptr) noexcept {
    if (can::standard_id(f) != static_cast<int>(kSdoRxBase) + node_) return false;
    const std::optional<Sdo> s = decode_sdo(f);
    if (!s) {
      // a request this server cannot read (a block transfer, a bad specifier or reserved bit): the
      // open transfer's abort, or one naming the multiplexer the frame would have
      std::uint16_t index = index_;
      std::uint8_t sub = sub_;
      if (open_ == Open::kNone) {
        index = f.len >= 3 ? static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8)) : 0;
        sub = f.len >= 4 ? f.data[3] : 0;
      }
      open_ = Open::kNone;
      return send_abort(index, sub, abort_code::kCommand);
    }
    switch (s->kind) {
      case SdoKind::kAbort:  // the client gave up: nothing to answer
        open_ = Open::kNone;
        return true;
      case SdoKind::kUploadRequest:
        open_ = Open::kNone;
        return initiate_upload(*s);
      case SdoKind::kDownloadRequest:
        open_ = Open::kNone;
        return s->expedited ? download_expedited(*s, written) : initiate_download(*s);
      case SdoKind::kUploadSegmentRequest:
        return upload_segment(*s);
      case SdoKind::kDownloadSegmentRequest:
        return download_segment(*s, written);
      default:  // a server's frame on the client's identifier (decode_sdo gives none)
        open_ = Open::kNone;
        return send_abort(s->index, s->subindex, abort_code::kCommand);
    }
  }

  /// A segmented transfer is open (waiting for the client's next segment or request).
  bool transfer_open() const noexcept { return open_ != Open::kNone; }

 private:
  enum class Open : std::uint8_t { kNone, kUpload, kDownload };

  bool send_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code) noexcept {
    (void)bus_.send(sdo_abort(node_, index, sub, code, true));
    return true;
  }
  /// The open transfer aborted by the server (a protocol error): closed, the abort sent.
  bool abort_open(std::uint32_t code) noexcept {
    open_ = Open::kNone;
    return send_abort(index_, sub_, code);
  }
  /// A segment that belongs to no open transfer of its kind: 0504 0001h, naming the open
  /// transfer (which it closes) or, with none open, no object (0000h:00).
  bool protocol_error() noexcept {
    if (open_ == Open::kNone) return send_abort(0, 0, abort_code::kCommand);
    return abort_open(abort_code::kCommand);
  }
  std::uint32_t missing(std::uint16_t index) const noexcept {
    return od_.has_index(index) ? abort_code::kNoSubindex : abort_code::kNoObject;
  }

  // CiA 301 §7.2.4.3.6: initiate upload
  bool initiate_upload(const Sdo& s) noexcept {
    const ObjectEntry* e = od_.find(s.index, s.subindex);
    if (e == nullptr) return send_abort(s.index, s.subindex, missing(s.index));
    if (!e->readable) return send_abort(s.index, s.subindex, abort_code::kWriteOnly);
    if (!e->is_bytes()) {
      (void)bus_.send(sdo_upload_response(node_, s.index, s.subindex, e->value, e->size));
      return true;
    }
    std::size_t n = e->size > e->capacity ? e->capacity : e->size;  // a string's bytes in use, at most its capacity
    if (n > kMaxObjectBytes) n = kMaxObjectBytes;
    if (n >= 1 && n <= 4) {  // a short byte string: expedited
      (void)bus_.send(sdo_upload_response(node_, s.index, s.subindex, detail::pack_le(e->bytes, n),
                                          static_cast<int>(n)));
      return true;
    }
    // segmented: the object as it is now, sent from the server's copy
    for (std::size_t i = 0; i < n; ++i) buf_[i] = e->bytes[i];
    open(Open::kUpload, s, n);
    (void)bus_.send(sdo_upload_segmented_response(node_, s.index, s.subindex, static_cast<std::uint32_t>(n)));
    return true;
  }
  // CiA 301 §7.2.4.3.7: upload segment
  bool upload_segment(const Sdo& s) noexcept {
    if (open_ != Open::kUpload) return protocol_error();  // no segmented upload open
    if (s.toggle != toggle_) return abort_open(abort_code::kToggle);
    const std::size_t n = total_ - done_ > kSdoSegmentBytes ? kSdoSegmentBytes : total_ - done_;
    const bool last = done_ + n == total_;
    (void)bus_.send(sdo_upload_segment(node_, toggle_, buf_.data() + done_, n, last));
    done_ += n;
    toggle_ = !toggle_;
    if (last) open_ = Open::kNone;
    return true;
  }
  // CiA 301 §7.2.4.3.3: initiate download, expedited
  bool download_expedited(const Sdo& s, const ObjectEntry** written) noexcept {
    ObjectEntry* e = od_.find(s.index, s.subindex);
    if (e == nullptr) return send_abort(s.index, s.subindex, missing(s.index));
    if (!e->writable) return send_abort(s.index, s.subindex, abort_code::kReadOnly);
    if (e->is_bytes()) {
      const std::size_t n = s.size != 0 ? s.size : 4;  // size not indicated: the 4 bytes
      if (n > static_cast<std::size_t>(e->capacity)) return send_abort(s.index, s.subindex, abort_code::kLengthHigh);
      detail::unpack_le(s.value, e->bytes, n);
      e->size = static_cast<std::uint8_t>(n);
    } else {
      if (s.size != 0 && s.size != e->size) {
        return send_abort(s.index, s.subindex, s.size > e->size ? abort_code::kLengthHigh : abort_code::kLengthLow);
      }
      const std::uint32_t mask = e->size >= 4 ? 0xFFFFFFFFU : ((1U << (8 * e->size)) - 1U);
      e->value = s.value & mask;
    }
    if (written != nullptr) *written = e;
    (void)bus_.send(sdo_download_response(node_, s.index, s.subindex));
    return true;
  }
  // CiA 301 §7.2.4.3.3: initiate download, segmented (a number may come segmented too: its size exactly)
  bool initiate_download(const Sdo& s) noexcept {
    const ObjectEntry* e = od_.find(s.index, s.subindex);
    if (e == nullptr) return send_abort(s.index, s.subindex, missing(s.index));
    if (!e->writable) return send_abort(s.index, s.subindex, abort_code::kReadOnly);
    const std::size_t capacity = e->capacity, number = e->size;
    const std::size_t room = e->is_bytes() ? (capacity > kMaxObjectBytes ? kMaxObjectBytes : capacity) : number;
    if (s.size_indicated && s.value > room) return send_abort(s.index, s.subindex, abort_code::kLengthHigh);
    if (s.size_indicated && !e->is_bytes() && s.value < number) {
      return send_abort(s.index, s.subindex, abort_code::kLengthLow);
    }
    open(Open::kDownload, s, s.size_indicated ? s.value : room);
    size_indicated_ = s.size_indicated;
    (void)bus_.send(sdo_download_response(node_, s.index, s.subindex));
    return true;
  }
  // CiA 301 §7.2.4.3.4: download segment; the object is written when the last one came
  bool download_segment(const Sdo& s, const ObjectEntry** written) noexcept {
    if (open_ != Open::kDownload) return protocol_error();  // no segmented download open
    if (s.toggle != toggle_) return abort_open(abort_code::kToggle);
    if (done_ + s.data_len > total_) {  // more than indicated, or than the object holds
      return abort_open(size_indicated_ ? abort_code::kLength : abort_code::kLengthHigh);
    }
    for (std::size_t i = 0; i < s.data_len; ++i) buf_[done_ + i] = s.data[i];
    done_ += s.data_len;
    if (!s.last) {
      (void)bus_.send(sdo_download_segment_response(node_, toggle_));
      toggle_ = !toggle_;
      return true;
    }
    if (size_indicated_ && done_ != total_) return abort_open(abort_code::kLength);  // fewer than indicated
    ObjectEntry* e = od_.find(index_, sub_);  // found again: the dictionary may have been reset since
    if (e == nullptr) return abort_open(missing(index_));
    if (!e->writable) return abort_open(abort_code::kReadOnly);
    if (e->is_bytes()) {
      if (done_ > static_cast<std::size_t>(e->capacity)) return abort_open(abort_code::kLengthHigh);
      for (std::size_t i = 0; i < done_; ++i) e->bytes[i] = buf_[i];
      e->size = static_cast<std::uint8_t>(done_);
    } else {
      const std::size_t number = e->size;
      if (done_ != number) return abort_open(done_ > number ? abort_code::kLengthHigh : abort_code::kLengthLow);
      e->value = detail::pack_le(buf_.data(), done_);
    }
    open_ = Open::kNone;
    if (written != nullptr) *written = e;
    (void)bus_.send(sdo_download_segment_response(node_, toggle_));
    return true;
  }
  void open(Open what, const Sdo& s, std::size_t total) noexcept {
    open_ = what;
    index_ = s.index;
    sub_ = s.subindex;
    total_ = total;
    done_ = 0;
    toggle_ = false;  // CiA 301: the first segment's toggle is 0
    size_indicated_ = true;
  }

  can::CanBus& bus_;
  int node_;
  ObjectDictionary<Capacity>& od_;
  // the open segmented transfer
  Open open_ = Open::kNone;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  bool toggle_ = false;          // the toggle the next segment (request) must carry
  bool size_indicated_ = false;  // a download's size was indicated (total_ is it; else the room)
  std::size_t total_ = 0;        // an upload's bytes; a download's indicated size or room
  std::size_t done_ = 0;         // bytes sent (upload) or received (download)
  std::array<std::uint8_t, kMaxObjectBytes> buf_{};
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
