#pragma once
// CiA 301 (CANopen application layer) as frames: the predefined connection
// set's identifiers, NMT commands, heartbeat and boot-up, EMCY, SYNC, and the
// SDO protocol's expedited and segmented transfers and aborts (CiA 301
// §7.2.4.3; block transfers are not here), encoded and decoded. Pure
// functions on hal::can::Frame, noexcept and allocation-free, so both the
// master and a simulated slave use the same code. Decoders check the frame's
// identifier, length and reserved command bits and return std::nullopt on
// anything else: a malformed or foreign frame never becomes a value.

#include "backdrive/hal/can/can_bus.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>

namespace backdrive::hal::canopen {

using can::Frame;

// ---- the predefined connection set (CiA 301 §7.3.5): function code + node id
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdoBase[4] = {0x180, 0x280, 0x380, 0x480};  // slave → master
inline constexpr std::uint32_t kRpdoBase[4] = {0x200, 0x300, 0x400, 0x500};  // master → slave
inline constexpr std::uint32_t kSdoTxBase = 0x580;  // server (slave) → client
inline constexpr std::uint32_t kSdoRxBase = 0x600;  // client → server
inline constexpr std::uint32_t kHeartbeatBase = 0x700;

/// Node ids 1..127 (0 addresses every node in an NMT command).
constexpr bool valid_node(int node) noexcept { return node >= 1 && node <= 127; }

// ---- NMT (CiA 301 §7.2.8.3.1)
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
inline Frame nmt_frame(NmtCommand cmd, int node) noexcept {
  const std::uint8_t d[2] = {static_cast<std::uint8_t>(cmd), static_cast<std::uint8_t>(node & 0x7F)};
  return can::make_frame(kNmt, d, 2);
}

// ---- heartbeat and boot-up (CiA 301 §7.2.8.3.2): one byte, the NMT state
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
struct Heartbeat {
  int node = 0;
  NmtState state = NmtState::kBootUp;
};
inline Frame heartbeat_frame(int node, NmtState state) noexcept {
  const std::uint8_t d[1] = {static_cast<std::uint8_t>(state)};
  return can::make_frame(kHeartbeatBase + static_cast<std::uint32_t>(node), d, 1);
}
inline std::optional<Heartbeat> decode_heartbeat(const Frame& f) noexcept {
  const int id = can::standard_id(f);
  if (id < 0 || (id & 0x780) != static_cast<int>(kHeartbeatBase) || !valid_node(id & 0x7F) || f.len != 1) {
    return std::nullopt;
  }
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7 is the toggle of node guarding
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return std::nullopt;
  return Heartbeat{id & 0x7F, static_cast<NmtState>(s)};
}

// ---- SYNC (CiA 301 §7.2.5): no data, or a 1-byte counter 1..240
inline Frame sync_frame(int counter = 0) noexcept {
  const std::uint8_t d[1] = {static_cast<std::uint8_t>(counter)};
  return can::make_frame(kSync, d, counter >= 1 && counter <= 240 ? 1 : 0);  // outside 1..240: no counter
}

// ---- EMCY (CiA 301 §7.2.7): error code (LE), error register (1001h), 5 manufacturer bytes
struct Emergency {
  int node = 0;
  std::uint16_t error_code = 0;     // 0x0000: error reset / no error
  std::uint8_t error_register = 0;  // object 1001h
  std::uint8_t manufacturer[5] = {};
};
inline Frame emcy_frame(const Emergency& e) noexcept {
  std::uint8_t d[8] = {static_cast<std::uint8_t>(e.error_code & 0xFF), static_cast<std::uint8_t>(e.error_code >> 8),
                       e.error_register};
  for (int i = 0; i < 5; ++i) d[3 + i] = e.manufacturer[i];
  return can::make_frame(kEmcyBase + static_cast<std::uint32_t>(e.node), d, 8);
}
inline std::optional<Emergency> decode_emcy(const Frame& f) noexcept {
  const int id = can::standard_id(f);
  if (id < 0 || (id & 0x780) != static_cast<int>(kEmcyBase) || !valid_node(id & 0x7F) || f.len != 8) {
    return std::nullopt;
  }
  Emergency e;
  e.node = id & 0x7F;
  e.error_code = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
  e.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) e.manufacturer[i] = f.data[3 + i];
  return e;
}

// ---- SDO (CiA 301 §7.2.4.3): expedited and segmented transfers, and the abort
//
// Byte 0 of every SDO frame is the command: the command specifier in bits 7-5
// (ccs from the client on 600h + node, scs from the server on 580h + node),
// then per specifier:
//   initiate download  ccs 1  bit 4 x, n bits 3-2, e bit 1, s bit 0       (§7.2.4.3.3)
//                      scs 3  bits 4-0 x                                  (response)
//   download segment   ccs 0  t bit 4, n bits 3-1, c bit 0; 7 data bytes  (§7.2.4.3.4)
//                      scs 1  t bit 4, bits 3-0 x                         (response)
//   initiate upload    ccs 2  bits 4-0 x                                  (§7.2.4.3.6)
//                      scs 2  bit 4 x, n bits 3-2, e bit 1, s bit 0       (response)
//   upload segment     ccs 3  t bit 4, bits 3-0 x                         (§7.2.4.3.7)
//                      scs 0  t bit 4, n bits 3-1, c bit 0; 7 data bytes  (response)
//   abort              cs 4   bits 4-0 x; 4-byte abort code               (§7.2.4.3.17)
// x bits are "not used, always 0": a frame with one set does not decode. An
// initiate frame carries the multiplexer (index LE in bytes 1-2, sub-index in
// byte 3) and its data or the transfer's size (LE, bytes 4-7, when s = 1); a
// segment carries no multiplexer (it belongs to the one transfer open on that
// SDO channel) and up to 7 bytes, the last n of its 7 data bytes unused.
// The reserved data bytes of the frames that have no data (responses,
// segment requests) are sent as 0 and not checked on receipt.

/// What one SDO frame is, as the client (the master) sees the server's frames and the server the client's.
/// (The segment kinds come after the initiate kinds and the abort, whose values are unchanged.)
enum class SdoKind : std::uint8_t {
  kDownloadRequest,          // client, initiate download: expedited (data in the frame) or segmented (the size)
  kDownloadResponse,         // server: initiate download answered (expedited: written)
  kUploadRequest,            // client, initiate upload: read
  kUploadResponse,           // server: the value (expedited) or the size of a segmented transfer
  kAbort,                    // either side: the transfer is aborted, with a CiA 301 abort code
  kDownloadSegmentRequest,   // client: one segment of a segmented download (toggle, data, last)
  kDownloadSegmentResponse,  // server: that segment received (toggle)
  kUploadSegmentRequest,     // client: the next segment of a segmented upload, please (toggle)
  kUploadSegmentResponse,    // server: one segment of a segmented upload (toggle, data, last)
};

/// The largest number of data bytes one SDO segment carries (CiA 301 §7.2.4.3.4, §7.2.4.3.7).
inline constexpr std::size_t kSdoSegmentBytes = 7;

struct Sdo {
  SdoKind kind = SdoKind::kAbort;
  int node = 0;
  std::uint16_t index = 0;   // initiate frames and aborts only (a segment has no multiplexer: 0)
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;   // expedited data (little-endian, `size` bytes), the abort code, or a segmented
                             // initiate's size (when size_indicated)
  std::uint8_t size = 0;     // expedited data bytes (1..4; 0: size not indicated)
  bool expedited = true;     // false: an initiate (download request, upload response) that opens a segmented transfer
  bool size_indicated = false;  // a segmented initiate with s = 1: `value` is the transfer's size in bytes
  bool toggle = false;       // segments and segment responses/requests: the toggle bit t
  bool last = false;         // a segment with data: c = 1, no more segments to follow
  std::uint8_t data_len = 0;  // a segment with data: its data bytes (0..7; 7 − n)
  std::uint8_t data[kSdoSegmentBytes] = {};
};

namespace detail {
inline void put_multiplexer(std::uint8_t* d, std::uint16_t index, std::uint8_t sub) noexcept {
  d[1] = static_cast<std::uint8_t>(index & 0xFF);
  d[2] = static_cast<std::uint8_t>(index >> 8);
  d[3] = sub;
}
inline void put_u32(std::uint8_t* d, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) d[4 + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
inline std::uint32_t get_u32(const std::uint8_t* d, int bytes) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint32_t>(d[4 + i]) << (8 * i);
  return v;
}
/// A segment with data (download segment request, upload segment response): t, n = 7 − bytes, c.
inline Frame segment_frame(std::uint32_t id, bool toggle, const std::uint8_t* data, std::size_t n, bool last) noexcept {
  const std::size_t len = data == nullptr ? 0 : (n > kSdoSegmentBytes ? kSdoSegmentBytes : n);
  std::uint8_t d[8] = {static_cast<std::uint8_t>((toggle ? 0x10 : 0x00) | ((kSdoSegmentBytes - len) << 1) |
                                                 (last ? 0x01 : 0x00))};
  for (std::size_t i = 0; i < len; ++i) d[1 + i] = data[i];
  return can::make_frame(id, d, 8);
}
}  // namespace detail

/// Client → server: write `size` (1..4) bytes of `value` to index:subindex, expedited.
inline Frame sdo_download_request(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                  int size) noexcept {
  const int n = size < 1 ? 1 : (size > 4 ? 4 : size);
  std::uint8_t d[8] = {static_cast<std::uint8_t>(0x23 | ((4 - n) << 2))};  // ccs 1, e = s = 1, n = 4 − size
  detail::put_multiplexer(d, index, sub);
  detail::put_u32(d, n == 4 ? value : (value & ((1U << (8 * n)) - 1U)));
  return can::make_frame(kSdoRxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Client → server: open a segmented download of `size` bytes to index:subindex
/// (CiA 301 §7.2.4.3.3: ccs 1, e = 0, s = 1, the size in bytes 4-7).
inline Frame sdo_download_segmented_request(int node, std::uint16_t index, std::uint8_t sub,
                                            std::uint32_t size) noexcept {
  std::uint8_t d[8] = {0x21};
  detail::put_multiplexer(d, index, sub);
  detail::put_u32(d, size);
  return can::make_frame(kSdoRxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Client → server: one segment of a segmented download, `n` (0..7) bytes of `data`; `last`: c = 1
/// (CiA 301 §7.2.4.3.4: ccs 0, t, n = 7 − bytes, c).
inline Frame sdo_download_segment(int node, bool toggle, const std::uint8_t* data, std::size_t n, bool last) noexcept {
  return detail::segment_frame(kSdoRxBase + static_cast<std::uint32_t>(node), toggle, data, n, last);
}
/// Server → client: the download segment with toggle `toggle` received (CiA 301 §7.2.4.3.4: scs 1, t).
inline Frame sdo_download_segment_response(int node, bool toggle) noexcept {
  const std::uint8_t d[8] = {static_cast<std::uint8_t>(0x20 | (toggle ? 0x10 : 0x00))};
  return can::make_frame(kSdoTxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Client → server: read index:subindex.
inline Frame sdo_upload_request(int node, std::uint16_t index, std::uint8_t sub) noexcept {
  std::uint8_t d[8] = {0x40};  // ccs 2
  detail::put_multiplexer(d, index, sub);
  return can::make_frame(kSdoRxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Client → server: the next segment of a segmented upload (CiA 301 §7.2.4.3.7: ccs 3, t).
inline Frame sdo_upload_segment_request(int node, bool toggle) noexcept {
  const std::uint8_t d[8] = {static_cast<std::uint8_t>(0x60 | (toggle ? 0x10 : 0x00))};
  return can::make_frame(kSdoRxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Server → client: written.
inline Frame sdo_download_response(int node, std::uint16_t index, std::uint8_t sub) noexcept {
  std::uint8_t d[8] = {0x60};  // scs 3
  detail::put_multiplexer(d, index, sub);
  return can::make_frame(kSdoTxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Server → client: the value, expedited (size 1..4).
inline Frame sdo_upload_response(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                 int size) noexcept {
  const int n = size < 1 ? 1 : (size > 4 ? 4 : size);
  std::uint8_t d[8] = {static_cast<std::uint8_t>(0x43 | ((4 - n) << 2))};  // scs 2, e = s = 1
  detail::put_multiplexer(d, index, sub);
  detail::put_u32(d, n == 4 ? value : (value & ((1U << (8 * n)) - 1U)));
  return can::make_frame(kSdoTxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Server → client: index:subindex is uploaded in segments, `size` bytes in all
/// (CiA 301 §7.2.4.3.6: scs 2, e = 0, s = 1, the size in bytes 4-7).
inline Frame sdo_upload_segmented_response(int node, std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t size) noexcept {
  std::uint8_t d[8] = {0x41};
  detail::put_multiplexer(d, index, sub);
  detail::put_u32(d, size);
  return can::make_frame(kSdoTxBase + static_cast<std::uint32_t>(node), d, 8);
}
/// Server → client: one segment of a segmented upload, `n` (0..7) bytes of `data`; `last`: c = 1
/// (CiA 301 §7.2.4.3.7: scs 0, t, n = 7 − bytes, c).
inline Frame sdo_upload_segment(int node, bool toggle, const std::uint8_t* data, std::size_t n, bool last) noexcept {
  return detail::segment_frame(kSdoTxBase + static_cast<std::uint32_t>(node), toggle, data, n, last);
}
/// Either side: abort with a CiA 301 abort code. `from_server`: on the server's identifier.
inline Frame sdo_abort(int node, std::uint16_t index, std::uint8_t sub, std::uint32_t code, bool from_server) noexcept {
  std::uint8_t d[8] = {0x80};  // cs 4
  detail::put_multiplexer(d, index, sub);
  detail::put_u32(d, code);
  return can::make_frame((from_server ? kSdoTxBase : kSdoRxBase) + static_cast<std::uint32_t>(node), d, 8);
}

/// True for the kinds whose frames carry the multiplexer (initiate frames and the abort).
constexpr bool has_multiplexer(SdoKind k) noexcept {
  return k == SdoKind::kDownloadRequest || k == SdoKind::kDownloadResponse || k == SdoKind::kUploadRequest ||
         k == SdoKind::kUploadResponse || k == SdoKind::kAbort;
}

/// One SDO frame on either identifier (0x580 + node: from the server; 0x600 + node: from the
/// client); nullopt for anything that is not a well-formed expedited or segmented transfer's
/// frame or an abort (CiA 301 §7.2.4.3): not 8 bytes, a reserved (x) command bit set, n given
/// without s in an initiate, a command specifier of the other side or of a block transfer.
inline std::optional<Sdo> decode_sdo(const Frame& f) noexcept {
  const int id = can::standard_id(f);
  if (id < 0 || f.len != 8) return std::nullopt;
  const int base = id & 0x780;
  const bool from_server = base == static_cast<int>(kSdoTxBase);
  if (!from_server && base != static_cast<int>(kSdoRxBase)) return std::nullopt;
  if (!valid_node(id & 0x7F)) return std::nullopt;
  Sdo s;
  s.node = id & 0x7F;
  const std::uint8_t cmd = f.data[0];
  const int cs = cmd >> 5;
  // segments (CiA 301 §7.2.4.3.4, §7.2.4.3.7): no multiplexer
  if (cs == 0) {  // a segment with data (download request, upload response): t, n, c
    s.kind = from_server ? SdoKind::kUploadSegmentResponse : SdoKind::kDownloadSegmentRequest;
    s.toggle = (cmd & 0x10) != 0;
    s.last = (cmd & 0x01) != 0;
    s.data_len = static_cast<std::uint8_t>(kSdoSegmentBytes - ((cmd >> 1) & 0x07));
    for (std::size_t i = 0; i < s.data_len; ++i) s.data[i] = f.data[1 + i];
    return s;
  }
  if ((from_server && cs == 1) || (!from_server && cs == 3)) {  // download segment response, upload segment request: t
    if ((cmd & 0x0F) != 0) return std::nullopt;
    s.kind = from_server ? SdoKind::kDownloadSegmentResponse : SdoKind::kUploadSegmentRequest;
    s.toggle = (cmd & 0x10) != 0;
    return s;
  }
  s.index = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
  s.subindex = f.data[3];
  const bool e = (cmd & 0x02) != 0, sz = (cmd & 0x01) != 0;
  const int n = (cmd >> 2) & 0x03;
  if (cs == 4) {  // abort, from either side
    if ((cmd & 0x1F) != 0) return std::nullopt;
    s.kind = SdoKind::kAbort;
    s.value = detail::get_u32(f.data, 4);
    return s;
  }
  if ((cs == 1 || cs == 2) && ((cmd & 0x10) != 0 || (!sz && n != 0))) return std::nullopt;  // reserved bit, n without s
  if ((cs == 1 || cs == 2) && !e && n != 0) return std::nullopt;  // n is only for expedited data (§7.2.4.3.3)
  if ((!from_server && cs == 1) || (from_server && cs == 2)) {  // initiate download request, initiate upload response
    s.kind = from_server ? SdoKind::kUploadResponse : SdoKind::kDownloadRequest;
    s.expedited = e;
    if (e) {
      s.size = static_cast<std::uint8_t>(sz ? 4 - n : 0);
      s.value = detail::get_u32(f.data, sz ? 4 - n : 4);
    } else {
      s.size_indicated = sz;
      s.value = sz ? detail::get_u32(f.data, 4) : 0;  // the segmented transfer's size, if indicated
    }
    return s;
  }
  if (!from_server && cs == 2) {
    if ((cmd & 0x1F) != 0) return std::nullopt;
    s.kind = SdoKind::kUploadRequest;
    return s;
  }
  if (from_server && cs == 3) {
    if ((cmd & 0x1F) != 0) return std::nullopt;
    s.kind = SdoKind::kDownloadResponse;
    return s;
  }
  return std::nullopt;  // a client's initiate upload response, block transfers (cs 5, 6), cs 7
}

/// The CiA 301 text of an SDO abort code (CiA 301 v4.2 Table 22); "unknown SDO abort code" otherwise.
inline const char* sdo_abort_text(std::uint32_t code) noexcept {
  switch (code) {
    case 0x05030000: return "toggle bit not alternated";
    case 0x05040000: return "SDO protocol timed out";
    case 0x05040001: return "client/server command specifier not valid or unknown";
    case 0x05040002: return "invalid block size (block mode only)";
    case 0x05040003: return "invalid sequence number (block mode only)";
    case 0x05040004: return "CRC error (block mode only)";
    case 0x05040005: return "out of memory";
    case 0x06010000: return "unsupported access to an object";
    case 0x06010001: return "attempt to read a write-only object";
    case 0x06010002: return "attempt to write a read-only object";
    case 0x06020000: return "object does not exist in the object dictionary";
    case 0x06040041: return "object cannot be mapped to the PDO";
    case 0x06040042: return "the number and length of the objects to be mapped would exceed the PDO length";
    case 0x06040043: return "general parameter incompatibility";
    case 0x06040047: return "general internal incompatibility in the device";
    case 0x06060000: return "access failed due to a hardware error";
    case 0x06070010: return "data type does not match, length of service parameter does not match";
    case 0x06070012: return "data type does not match, length of service parameter too high";
    case 0x06070013: return "data type does not match, length of service parameter too low";
    case 0x06090011: return "sub-index does not exist";
    case 0x06090030: return "invalid value for parameter (download only)";
    case 0x06090031: return "value of parameter written too high (download only)";
    case 0x06090032: return "value of parameter written too low (download only)";
    case 0x06090036: return "maximum value is less than minimum value";
    case 0x060A0023: return "resource not available: SDO connection";
    case 0x08000000: return "general error";
    case 0x08000020: return "data cannot be transferred or stored to the application";
    case 0x08000021: return "data cannot be transferred or stored to the application because of local control";
    case 0x08000022: return "data cannot be transferred or stored to the application because of the present device state";
    case 0x08000023: return "object dictionary dynamic generation failed or no object dictionary is present";
    case 0x08000024: return "no data available";
    default: return "unknown SDO abort code";
  }
}

}  // namespace backdrive::hal::canopen
