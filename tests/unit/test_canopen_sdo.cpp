// CiA 301 segmented SDO transfers (§7.2.4.3.3-4, §7.2.4.3.6-7), client and
// server, over the loopback bus: every frame on the bus checked byte for byte
// (a sniffer sees them all, in order), a 30-byte VISIBLE_STRING uploaded end to
// end, the lengths around the 7-byte segment, a segmented download read back,
// each protocol error's abort (toggle 0503 0000h, out of memory 0504 0005h,
// length 0607 0010h / 0607 0012h, command 0504 0001h, timeout 0504 0000h) sent
// and reported, frames of another node or object ignored, expedited transfers
// exactly as before, and the decoders refusing malformed segment frames.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

using namespace backdrive::hal;
using can::BusStatus;
using can::Frame;
using canopen::ObjectEntry;
using canopen::SdoClient;
using canopen::SdoKind;
namespace ac = canopen::abort_code;

constexpr int kNode = 5;

Frame frame(std::uint32_t id, std::vector<std::uint8_t> bytes) { return can::make_frame(id, bytes.data(), bytes.size()); }

/// "585: 41 08 10 00 1E 00 00 00": a frame as the tests compare it.
std::string hex(const Frame& f) {
  char buf[64];
  int at = std::snprintf(buf, sizeof buf, "%03X:", can::standard_id(f));
  for (int i = 0; i < f.len; ++i) at += std::snprintf(buf + at, sizeof buf - static_cast<std::size_t>(at), " %02X", f.data[i]);
  return buf;
}
/// The same, built: identifier, command byte, then `chars` as data, zero-padded to 8 bytes.
std::string seg(std::uint32_t id, std::uint8_t cmd, const std::string& chars) {
  std::uint8_t d[8] = {cmd};
  for (std::size_t i = 0; i < chars.size() && i < 7; ++i) d[1 + i] = static_cast<std::uint8_t>(chars[i]);
  return hex(can::make_frame(id, d, 8));
}
std::string hexb(std::uint32_t id, std::vector<std::uint8_t> bytes) { return hex(frame(id, std::move(bytes))); }

std::string text_of(const std::uint8_t* d, int n) {
  if (d == nullptr || n < 0) return "(none)";
  return std::string(reinterpret_cast<const char*>(d), static_cast<std::size_t>(n));
}

/// A client and a server on one loopback bus, a sniffer logging every frame.
struct Rig {
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& master = bus.connect();
  can::LoopbackBus::Endpoint& slave = bus.connect();
  can::LoopbackBus::Endpoint& sniffer = bus.connect();
  canopen::ObjectDictionary<8> od;
  canopen::SdoServer<8> server{slave, kNode, od};
  SdoClient client{master, kNode, 0.05};
  const ObjectEntry* written = nullptr;
  int serve_frames = -1;  // frames the server still reads (-1: every one; 0: silent, frames stay queued)
  std::vector<std::string> log;

  Rig() {
    od.add({0x6041, 0, 2, true, false, 0x0250});  // statusword: read-only
    od.add({0x6060, 0, 1, true, true, 0});        // modes of operation
    od.add(ObjectEntry::text(0x1008, 0, "backdrive simdrive 1008h, SDO!"));  // 30 bytes, read-only
    od.add(ObjectEntry::text(0x2000, 0, "", true, true, 32));                // a writable string of up to 32 bytes
    od.add(ObjectEntry::text(0x2001, 0, "", true, true, 16));                // ... of up to 16
  }
  /// The bytes in use of object index:00 (−1: no such object).
  int size_of(std::uint16_t index) {
    const ObjectEntry* e = od.find(index, 0);
    return e == nullptr ? -1 : e->size;
  }
  /// Deliver what is on the bus until it is quiet, polling the client at `now_s`; the sniffer's frames to `log`.
  void pump(double now_s) {
    Frame f{};
    for (int k = 0; k < 100; ++k) {
      bool moved = false;
      while (serve_frames != 0 && slave.receive(f) == BusStatus::kOk) {
        if (serve_frames > 0) --serve_frames;
        server.on_frame(f, &written);
        moved = true;
      }
      while (master.receive(f) == BusStatus::kOk) {
        client.on_frame(f);
        moved = true;
      }
      client.poll(now_s);
      if (!moved) break;
    }
    drain();
  }
  static void flush(can::LoopbackBus::Endpoint& e) {
    Frame f{};
    while (e.receive(f) == BusStatus::kOk) {
    }
  }
  void drain() {
    Frame f{};
    while (sniffer.receive(f) == BusStatus::kOk) log.push_back(hex(f));
  }
  /// The log since the last take.
  std::vector<std::string> take() {
    drain();
    std::vector<std::string> out;
    out.swap(log);
    return out;
  }
  /// A frame from the "server" (hand-crafted) straight to the client (what was queued for it is dropped first).
  bool to_client(const Frame& f) {
    flush(master);
    EXPECT_EQ(slave.send(f), BusStatus::kOk);
    Frame got{};
    EXPECT_EQ(master.receive(got), BusStatus::kOk);
    return client.on_frame(got);
  }
  /// A frame from the "client" (hand-crafted) straight to the server (what was queued for it is dropped first).
  bool to_server(const Frame& f) {
    flush(slave);
    EXPECT_EQ(master.send(f), BusStatus::kOk);
    Frame got{};
    EXPECT_EQ(slave.receive(got), BusStatus::kOk);
    return server.on_frame(got, &written);
  }
};

// ---- segmented upload, end to end

TEST(SdoSegmented, AThirtyByteStringIsUploadedInFiveSegmentsWithAlternatingToggles) {
  Rig r;
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  r.pump(0.001);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone) << r.client.abort_text();
  EXPECT_EQ(r.client.size(), 30);
  EXPECT_EQ(text_of(r.client.data(), r.client.size()), "backdrive simdrive 1008h, SDO!");
  EXPECT_EQ(r.take(), (std::vector<std::string>{
                          "605: 40 08 10 00 00 00 00 00",  // initiate upload 1008h:00
                          "585: 41 08 10 00 1E 00 00 00",  // segmented, 30 bytes (e = 0, s = 1)
                          "605: 60 00 00 00 00 00 00 00",  // upload segment, t = 0
                          seg(0x585, 0x00, "backdri"),     // t = 0, n = 0, c = 0
                          "605: 70 00 00 00 00 00 00 00",  // t = 1
                          seg(0x585, 0x10, "ve simd"),
                          "605: 60 00 00 00 00 00 00 00",
                          seg(0x585, 0x00, "rive 10"),
                          "605: 70 00 00 00 00 00 00 00",
                          seg(0x585, 0x10, "08h, SD"),
                          "605: 60 00 00 00 00 00 00 00",
                          seg(0x585, 0x0B, "O!"),  // t = 0, n = 5 unused bytes, c = 1
                      }));
  EXPECT_FALSE(r.server.transfer_open());
}

TEST(SdoSegmented, EveryLengthAroundTheSegmentSizeComesBackWhole) {
  // 0 and 5..64 segmented (n = 7·segments − length in the last one), 1..4 expedited (the server's choice)
  for (int len : {0, 1, 2, 3, 4, 5, 6, 7, 8, 13, 14, 15, 21, 28, 63, 64}) {
    SCOPED_TRACE("length " + std::to_string(len));
    Rig r;
    std::uint8_t content[64] = {};
    for (int i = 0; i < len; ++i) content[i] = static_cast<std::uint8_t>(0xA0 + i);
    ASSERT_TRUE(r.od.add(ObjectEntry::octets(0x2002, 3, content, static_cast<std::size_t>(len))));
    ASSERT_TRUE(r.client.start_upload(0x2002, 3, 0.0));
    r.pump(0.001);
    ASSERT_EQ(r.client.state(), SdoClient::State::kDone) << r.client.abort_text();
    ASSERT_EQ(r.client.size(), len);
    EXPECT_EQ(std::memcmp(r.client.data(), content, static_cast<std::size_t>(len)), 0);
    const auto log = r.take();
    if (len >= 1 && len <= 4) {
      ASSERT_EQ(log.size(), 2U);
      const std::uint8_t cmd = static_cast<std::uint8_t>(0x43 | ((4 - len) << 2));  // scs 2, n, e = s = 1
      std::vector<std::uint8_t> expect = {cmd, 0x02, 0x20, 0x03, 0, 0, 0, 0};
      for (int i = 0; i < len; ++i) expect[4 + static_cast<std::size_t>(i)] = content[i];
      EXPECT_EQ(log[1], hexb(0x585, expect));
      std::uint32_t v = 0;
      for (int i = 0; i < len; ++i) v |= static_cast<std::uint32_t>(content[i]) << (8 * i);
      EXPECT_EQ(r.client.value(), v);
      continue;
    }
    const int segments = len == 0 ? 1 : (len + 6) / 7;
    ASSERT_EQ(log.size(), 2U + 2U * static_cast<std::size_t>(segments));
    EXPECT_EQ(log[1], hexb(0x585, {0x41, 0x02, 0x20, 0x03, static_cast<std::uint8_t>(len), 0, 0, 0}));
    for (int k = 0; k < segments; ++k) {
      const bool t = k % 2 == 1, last = k == segments - 1;
      const int bytes = last ? len - 7 * k : 7;
      EXPECT_EQ(log[2 + 2 * static_cast<std::size_t>(k)], hexb(0x605, {static_cast<std::uint8_t>(t ? 0x70 : 0x60), 0, 0, 0, 0, 0, 0, 0}));
      std::vector<std::uint8_t> expect(8, 0);
      expect[0] = static_cast<std::uint8_t>((t ? 0x10 : 0) | ((7 - bytes) << 1) | (last ? 1 : 0));
      for (int i = 0; i < bytes; ++i) expect[1 + static_cast<std::size_t>(i)] = content[7 * k + i];
      EXPECT_EQ(log[3 + 2 * static_cast<std::size_t>(k)], hexb(0x585, expect)) << "segment " << k;
    }
    if (len == 14) {
      EXPECT_EQ(log[5], seg(0x585, 0x11, "\xA7\xA8\xA9\xAA\xAB\xAC\xAD")) << "a full last segment: n = 0, c = 1";
    }
  }
}

// ---- segmented download

TEST(SdoSegmented, ADownloadIsWrittenWhenItsLastSegmentCameAndReadsBack) {
  Rig r;
  const std::string name = "left knee, 2 kN!!!!!";  // 20 bytes
  ASSERT_EQ(name.size(), 20U);
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(name.data());
  r.serve_frames = 2;  // the initiate and the first segment only
  ASSERT_TRUE(r.client.start_download_bytes(0x2000, 0, bytes, name.size(), 0.0));
  EXPECT_FALSE(r.client.start_download_bytes(0x2000, 0, bytes, name.size(), 0.0)) << "one transfer at a time";
  r.pump(0.001);
  EXPECT_TRUE(r.client.busy());
  EXPECT_TRUE(r.server.transfer_open());
  EXPECT_EQ(r.written, nullptr) << "not written before its last segment";
  EXPECT_EQ(r.size_of(0x2000), 0);
  r.serve_frames = -1;
  r.pump(0.002);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone) << r.client.abort_text();
  EXPECT_EQ(r.take(), (std::vector<std::string>{
                          "605: 21 00 20 00 14 00 00 00",  // initiate download, segmented, 20 bytes
                          "585: 60 00 20 00 00 00 00 00",
                          seg(0x605, 0x00, "left kn"),  // t = 0
                          "585: 20 00 00 00 00 00 00 00",
                          seg(0x605, 0x10, "ee, 2 k"),  // t = 1
                          "585: 30 00 00 00 00 00 00 00",
                          seg(0x605, 0x03, "N!!!!!"),  // t = 0, n = 1, c = 1
                          "585: 20 00 00 00 00 00 00 00",
                      }));
  ASSERT_NE(r.written, nullptr);
  EXPECT_EQ(r.written->index, 0x2000);
  EXPECT_EQ(r.size_of(0x2000), 20);
  EXPECT_EQ(text_of(r.od.bytes(0x2000, 0), 20), name);
  EXPECT_FALSE(r.server.transfer_open());
  ASSERT_TRUE(r.client.start_upload(0x2000, 0, 0.003));
  r.pump(0.004);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(text_of(r.client.data(), r.client.size()), name);
  // a short one goes expedited, into a byte string too; and a 7-byte one in one last segment
  r.take();
  ASSERT_TRUE(r.client.start_download_bytes(0x2000, 0, bytes, 3, 0.005));
  r.pump(0.006);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 27 00 20 00 6C 65 66 00",
                                                "585: 60 00 20 00 00 00 00 00"}));
  EXPECT_EQ(r.size_of(0x2000), 3);
  ASSERT_TRUE(r.client.start_download_bytes(0x2000, 0, bytes, 7, 0.007));
  r.pump(0.008);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 21 00 20 00 07 00 00 00", "585: 60 00 20 00 00 00 00 00",
                                                seg(0x605, 0x01, "left kn"), "585: 20 00 00 00 00 00 00 00"}));
  EXPECT_EQ(text_of(r.od.bytes(0x2000, 0), r.size_of(0x2000)), "left kn");
  EXPECT_FALSE(r.client.start_download_bytes(0x2000, 0, bytes, SdoClient::kMaxData + 1, 0.009)) << "beyond the buffer";
  EXPECT_FALSE(r.client.start_download_bytes(0x2000, 0, nullptr, 5, 0.009));
  EXPECT_EQ(r.client.state(), SdoClient::State::kDone) << "a refused start changes nothing";
}

TEST(SdoSegmented, ANumberMayComeSegmentedButOnlyWithItsExactSize) {
  Rig r;
  EXPECT_TRUE(r.to_server(frame(0x605, {0x21, 0x60, 0x60, 0x00, 0x01, 0, 0, 0})));  // 6060h:00, 1 byte, segmented
  EXPECT_TRUE(r.to_server(frame(0x605, {0x0D, 0x0A, 0, 0, 0, 0, 0, 0})));            // t = 0, n = 6, c = 1: 0Ah
  ASSERT_NE(r.written, nullptr);
  EXPECT_EQ(r.od.value(0x6060, 0), 10U);
  EXPECT_TRUE(r.to_server(frame(0x605, {0x21, 0x60, 0x60, 0x00, 0x02, 0, 0, 0})));  // 2 bytes into a 1-byte object
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 21 60 60 00 01 00 00 00", "585: 60 60 60 00 00 00 00 00",
                                                "605: 0D 0A 00 00 00 00 00 00", "585: 20 00 00 00 00 00 00 00",
                                                "605: 21 60 60 00 02 00 00 00", "585: 80 60 60 00 12 00 07 06"}));
  EXPECT_FALSE(r.server.transfer_open());
}

// ---- each protocol error: the abort sent, and reported

TEST(SdoSegmented, AWrongToggleIsAbortedWith05030000hByTheClientAndByTheServer) {
  Rig r;
  r.serve_frames = 0;  // the test is the server
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x10, 'b', 'a', 'c', 'k', 'd', 'r', 'i'})));  // t = 1 where 0 is due
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kToggle);
  EXPECT_STREQ(r.client.abort_text(), "toggle bit not alternated");
  auto log = r.take();
  ASSERT_EQ(log.size(), 5U);
  EXPECT_EQ(log[2], "605: 60 00 00 00 00 00 00 00");
  EXPECT_EQ(log.back(), "605: 80 08 10 00 00 00 03 05");
  // the second segment's toggle repeated (a retransmission CiA 301 does not have)
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.1));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x00, 'b', 'a', 'c', 'k', 'd', 'r', 'i'})));
  EXPECT_TRUE(r.client.busy());
  EXPECT_TRUE(r.to_client(frame(0x585, {0x00, 'v', 'e', ' ', 's', 'i', 'm', 'd'})));
  EXPECT_EQ(r.client.abort_code(), ac::kToggle);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 00 00 03 05");
  // a download segment's response with the wrong toggle
  ASSERT_TRUE(r.client.start_download_bytes(0x2000, 0, reinterpret_cast<const std::uint8_t*>("0123456789"), 10, 0.2));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x30, 0, 0, 0, 0, 0, 0, 0})));  // t = 1 for the t = 0 segment
  EXPECT_EQ(r.client.abort_code(), ac::kToggle);
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 21 00 20 00 0A 00 00 00", "585: 60 00 20 00 00 00 00 00",
                                                seg(0x605, 0x00, "0123456"), "585: 30 00 00 00 00 00 00 00",
                                                "605: 80 00 20 00 00 00 03 05"}));

  // the server: an upload segment request with the wrong toggle
  EXPECT_TRUE(r.to_server(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.server.transfer_open());
  EXPECT_TRUE(r.to_server(frame(0x605, {0x70, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(r.server.transfer_open());
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 40 08 10 00 00 00 00 00", "585: 41 08 10 00 1E 00 00 00",
                                                "605: 70 00 00 00 00 00 00 00", "585: 80 08 10 00 00 00 03 05"}));
  // ... and a download segment with the wrong toggle: nothing written
  r.written = nullptr;
  EXPECT_TRUE(r.to_server(frame(0x605, {0x21, 0x00, 0x20, 0x00, 0x0A, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x00, '0', '1', '2', '3', '4', '5', '6'})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x09, '7', '8', '9', 0, 0, 0, 0})));  // t = 0 again, n = 4, c = 1
  EXPECT_EQ(r.take().back(), "585: 80 00 20 00 00 00 03 05");
  EXPECT_EQ(r.written, nullptr);
  EXPECT_EQ(r.size_of(0x2000), 0);
}

TEST(SdoSegmented, AnUploadLargerThanTheClientsBufferIsAbortedWith05040005h) {
  Rig r;
  r.serve_frames = 0;
  // the size indicated: refused at once
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x41, 0, 0, 0})));  // 65 bytes
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kOutOfMemory);
  EXPECT_STREQ(r.client.abort_text(), "out of memory");
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 40 08 10 00 00 00 00 00", "585: 41 08 10 00 41 00 00 00",
                                                "605: 80 08 10 00 05 00 04 05"}));
  // 64 bytes indicated fit
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.1));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x40, 0, 0, 0})));
  EXPECT_TRUE(r.client.busy());
  r.client.reset();
  // the size not indicated (s = 0): refused at the segment that overflows (the tenth: 70 bytes)
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.2));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  for (int k = 0; k < 9; ++k) {
    EXPECT_TRUE(r.to_client(frame(0x585, {static_cast<std::uint8_t>(k % 2 ? 0x10 : 0x00), 1, 2, 3, 4, 5, 6, 7})));
    ASSERT_TRUE(r.client.busy()) << k;
  }
  EXPECT_TRUE(r.to_client(frame(0x585, {0x11, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kOutOfMemory);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 05 00 04 05");
}

TEST(SdoSegmented, SegmentsLongerOrShorterThanTheIndicatedSizeAreAbortedWith06070010h) {
  Rig r;
  r.serve_frames = 0;
  // the client: 10 bytes indicated, 14 sent
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x11, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_EQ(r.client.abort_code(), ac::kLength);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 10 00 07 06");
  // ... 10 indicated, 7 and the end
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.1));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x01, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kLength);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 10 00 07 06");
  // the server: 10 bytes indicated, 14 sent; then 10 indicated, 3 sent
  EXPECT_TRUE(r.to_server(frame(0x605, {0x21, 0x00, 0x20, 0x00, 0x0A, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x11, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_EQ(r.take().back(), "585: 80 00 20 00 10 00 07 06");
  EXPECT_TRUE(r.to_server(frame(0x605, {0x21, 0x00, 0x20, 0x00, 0x0A, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x09, 1, 2, 3, 0, 0, 0, 0})));
  EXPECT_EQ(r.take().back(), "585: 80 00 20 00 10 00 07 06");
  EXPECT_EQ(r.written, nullptr);
  EXPECT_EQ(r.size_of(0x2000), 0);
}

TEST(SdoSegmented, ADownloadLargerThanTheObjectIsAbortedWith06070012h) {
  Rig r;
  const std::string text = "twenty bytes, no less";  // 21
  ASSERT_TRUE(r.client.start_download_bytes(0x2001, 0, reinterpret_cast<const std::uint8_t*>(text.data()), 17, 0.0));
  r.pump(0.001);
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kLengthHigh);
  EXPECT_STREQ(r.client.abort_text(), "data type does not match, length of service parameter too high");
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 21 01 20 00 11 00 00 00", "585: 80 01 20 00 12 00 07 06"}));
  EXPECT_EQ(r.size_of(0x2001), 0);
  EXPECT_FALSE(r.server.transfer_open());
  // exactly its 16 bytes fit
  ASSERT_TRUE(r.client.start_download_bytes(0x2001, 0, reinterpret_cast<const std::uint8_t*>(text.data()), 16, 0.01));
  r.pump(0.011);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone) << r.client.abort_text();
  EXPECT_EQ(text_of(r.od.bytes(0x2001, 0), 16), text.substr(0, 16));
  // the size not indicated: refused at the segment that overflows the object, nothing written
  r.take();
  r.written = nullptr;
  EXPECT_TRUE(r.to_server(frame(0x605, {0x20, 0x01, 0x20, 0x00, 0, 0, 0, 0})));  // e = 0, s = 0
  EXPECT_TRUE(r.to_server(frame(0x605, {0x00, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x10, 'h', 'i', 'j', 'k', 'l', 'm', 'n'})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x01, 'o', 'p', 'q', 'r', 's', 't', 'u'})));  // 21 > 16
  EXPECT_EQ(r.take(), (std::vector<std::string>{
                          "605: 20 01 20 00 00 00 00 00", "585: 60 01 20 00 00 00 00 00",
                          seg(0x605, 0x00, "abcdefg"), "585: 20 00 00 00 00 00 00 00",
                          seg(0x605, 0x10, "hijklmn"), "585: 30 00 00 00 00 00 00 00",
                          seg(0x605, 0x01, "opqrstu"), "585: 80 01 20 00 12 00 07 06"}));
  EXPECT_EQ(r.written, nullptr);
  EXPECT_EQ(text_of(r.od.bytes(0x2001, 0), 16), text.substr(0, 16));
  // a read-only string is refused as a number is
  ASSERT_TRUE(r.client.start_download_bytes(0x1008, 0, reinterpret_cast<const std::uint8_t*>(text.data()), 8, 0.02));
  r.pump(0.021);
  EXPECT_EQ(r.client.abort_code(), ac::kReadOnly);
}

TEST(SdoSegmented, ATransferStalledBetweenSegmentsTimesOutAndTheClientSendsTheAbort) {
  Rig r;
  r.serve_frames = 3;  // the initiate and two segment requests, then silence
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 1.0));
  r.pump(1.03);  // the answers come 30 ms after the start
  EXPECT_TRUE(r.client.busy());
  r.pump(1.07);  // 70 ms after the start, but 40 ms after the last answered segment
  EXPECT_TRUE(r.client.busy()) << "each answered segment restarts the 50 ms timeout";
  r.pump(1.09);
  EXPECT_EQ(r.client.state(), SdoClient::State::kTimedOut);
  EXPECT_EQ(r.client.abort_code(), ac::kTimeout);
  EXPECT_STREQ(r.client.abort_text(), "SDO protocol timed out");
  const auto log = r.take();
  ASSERT_EQ(log.size(), 8U);  // initiate, 2 × (request, segment), the third request, the abort
  EXPECT_EQ(log[6], "605: 60 00 00 00 00 00 00 00");
  EXPECT_EQ(log[7], "605: 80 08 10 00 00 00 04 05");
  // the server was left with the transfer open (it has no clock): the abort closes it
  EXPECT_TRUE(r.server.transfer_open());
  r.serve_frames = -1;
  r.pump(1.1);  // the third request, then the abort
  EXPECT_FALSE(r.server.transfer_open());
  // a transfer stalled without the abort is replaced by the next initiate
  r.take();
  EXPECT_TRUE(r.to_server(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_TRUE(r.server.transfer_open());
  EXPECT_TRUE(r.to_server(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0})));  // t = 0 again: a new transfer
  EXPECT_EQ(r.take().back(), seg(0x585, 0x00, "backdri"));
}

TEST(SdoSegmented, AnUnexpectedCommandIsAbortedWith05040001h) {
  Rig r;
  r.serve_frames = 0;
  // the client, mid-upload: an expedited answer to the same object, then a download segment's response
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x4B, 0x08, 0x10, 0x00, 1, 2, 0, 0})));
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), ac::kCommand);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 01 00 04 05");
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.1));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x20, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(r.client.abort_code(), ac::kCommand);
  // ... and a frame of no SDO kind (a block transfer's) on the server's identifier
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.2));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0xC0, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(r.client.abort_code(), ac::kCommand);
  EXPECT_EQ(r.take().back(), "605: 80 08 10 00 01 00 04 05");
  // the server: segments with no transfer open, and a segment of the other direction
  EXPECT_TRUE(r.to_server(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7})));  // a download segment in an upload
  EXPECT_FALSE(r.server.transfer_open());
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 60 00 00 00 00 00 00 00", "585: 80 00 00 00 01 00 04 05",
                                                "605: 00 01 02 03 04 05 06 07", "585: 80 00 00 00 01 00 04 05",
                                                "605: 40 08 10 00 00 00 00 00", "585: 41 08 10 00 1E 00 00 00",
                                                "605: 00 01 02 03 04 05 06 07", "585: 80 08 10 00 01 00 04 05"}));
}

// ---- what is not a segmented transfer's

TEST(SdoSegmented, ExpeditedTransfersAreExactlyAsBefore) {
  Rig r;
  ASSERT_TRUE(r.client.start_download(0x6060, 0, 10, 1, 0.0));
  r.pump(0.001);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  ASSERT_NE(r.written, nullptr);
  EXPECT_EQ(r.written->index, 0x6060);
  ASSERT_TRUE(r.client.start_upload(0x6041, 0, 0.002));
  r.pump(0.003);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.client.value(), 0x0250U);
  EXPECT_EQ(r.client.size(), 2);
  EXPECT_EQ(r.client.data()[0], 0x50);
  EXPECT_EQ(r.client.data()[1], 0x02);
  const std::uint8_t two[2] = {0x0B, 0x00};
  ASSERT_TRUE(r.client.start_download_bytes(0x6060, 0, two, 1, 0.004));
  r.pump(0.005);
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.od.value(0x6060, 0), 11U);
  ASSERT_TRUE(r.client.start_download_bytes(0x6060, 0, two, 2, 0.006));  // 2 bytes into a 1-byte number
  r.pump(0.007);
  EXPECT_EQ(r.client.abort_code(), ac::kLengthHigh);
  EXPECT_EQ(r.take(), (std::vector<std::string>{
                          "605: 2F 60 60 00 0A 00 00 00", "585: 60 60 60 00 00 00 00 00",
                          "605: 40 41 60 00 00 00 00 00", "585: 4B 41 60 00 50 02 00 00",
                          "605: 2F 60 60 00 0B 00 00 00", "585: 60 60 60 00 00 00 00 00",
                          "605: 2B 60 60 00 0B 00 00 00", "585: 80 60 60 00 12 00 07 06"}));
}

TEST(SdoSegmented, FramesOfAnotherNodeOrAnotherObjectAreIgnored) {
  Rig r;
  r.serve_frames = 0;
  ASSERT_TRUE(r.client.start_upload(0x1008, 0, 0.0));
  EXPECT_FALSE(r.to_client(frame(0x586, {0x41, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));  // node 6
  EXPECT_FALSE(r.to_client(frame(0x585, {0x41, 0x09, 0x10, 0x00, 0x1E, 0, 0, 0})));  // 1009h
  EXPECT_FALSE(r.to_client(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7})));  // a segment before the initiate's answer
  EXPECT_TRUE(r.client.busy());
  EXPECT_TRUE(r.to_client(frame(0x585, {0x41, 0x08, 0x10, 0x00, 0x08, 0, 0, 0})));  // 8 bytes
  EXPECT_FALSE(r.to_client(frame(0x586, {0x00, 1, 2, 3, 4, 5, 6, 7})));                 // node 6's segment
  EXPECT_FALSE(r.to_client(frame(0x585, {0x80, 0x00, 0x20, 0x00, 0, 0, 0x02, 0x06})));  // 2000h's abort
  EXPECT_FALSE(r.to_client(frame(0x605, {0x00, 1, 2, 3, 4, 5, 6, 7})));                 // a client's frame
  EXPECT_TRUE(r.client.busy());
  EXPECT_TRUE(r.to_client(frame(0x585, {0x00, 'a', 'b', 'c', 'd', 'e', 'f', 'g'})));
  EXPECT_TRUE(r.to_client(frame(0x585, {0x1D, 'h', 0, 0, 0, 0, 0, 0})));  // t = 1, n = 6, c = 1
  ASSERT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(text_of(r.client.data(), r.client.size()), "abcdefgh");
  EXPECT_EQ(r.take(), (std::vector<std::string>{
                          "605: 40 08 10 00 00 00 00 00", "586: 41 08 10 00 1E 00 00 00", "585: 41 09 10 00 1E 00 00 00",
                          "585: 00 01 02 03 04 05 06 07", "585: 41 08 10 00 08 00 00 00", "605: 60 00 00 00 00 00 00 00",
                          "586: 00 01 02 03 04 05 06 07", "585: 80 00 20 00 00 00 02 06", "605: 00 01 02 03 04 05 06 07",
                          "585: 00 61 62 63 64 65 66 67", "605: 70 00 00 00 00 00 00 00", "585: 1D 68 00 00 00 00 00 00"}));
  // the server: another node's requests are not its own, and leave its open transfer alone
  EXPECT_TRUE(r.to_server(frame(0x605, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_FALSE(r.to_server(frame(0x606, {0x60, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(r.to_server(frame(0x606, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_FALSE(r.to_server(frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_TRUE(r.server.transfer_open());
  EXPECT_TRUE(r.to_server(frame(0x605, {0x60, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(r.take().back(), seg(0x585, 0x00, "backdri"));
}

// ---- the frames themselves

TEST(SdoSegmentedFrames, EncodersGiveTheStandardBytesAndDecodeBack) {
  using namespace canopen;
  const std::uint8_t d[7] = {1, 2, 3, 4, 5, 6, 7};
  EXPECT_EQ(hex(sdo_download_segmented_request(5, 0x1008, 0, 30)), "605: 21 08 10 00 1E 00 00 00");
  EXPECT_EQ(hex(sdo_upload_segmented_response(5, 0x1008, 0, 300)), "585: 41 08 10 00 2C 01 00 00");
  EXPECT_EQ(hex(sdo_upload_segment_request(5, false)), "605: 60 00 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_upload_segment_request(5, true)), "605: 70 00 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_download_segment_response(5, false)), "585: 20 00 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_download_segment_response(5, true)), "585: 30 00 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_download_segment(5, true, d, 7, false)), "605: 10 01 02 03 04 05 06 07");
  EXPECT_EQ(hex(sdo_download_segment(5, false, d, 3, true)), "605: 09 01 02 03 00 00 00 00");
  EXPECT_EQ(hex(sdo_upload_segment(5, true, d, 1, true)), "585: 1D 01 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_upload_segment(5, false, d, 0, true)), "585: 0F 00 00 00 00 00 00 00");
  EXPECT_EQ(hex(sdo_upload_segment(5, false, d, 9, false)), "585: 00 01 02 03 04 05 06 07") << "at most 7";

  const auto dl = decode_sdo(sdo_download_segmented_request(5, 0x1008, 2, 30));
  ASSERT_TRUE(dl);
  EXPECT_EQ(dl->kind, SdoKind::kDownloadRequest);
  EXPECT_FALSE(dl->expedited);
  EXPECT_TRUE(dl->size_indicated);
  EXPECT_EQ(dl->value, 30U);
  EXPECT_EQ(dl->size, 0);
  EXPECT_EQ(dl->index, 0x1008);
  EXPECT_EQ(dl->subindex, 2);
  const auto unsized = decode_sdo(frame(0x605, {0x20, 0x08, 0x10, 0x00, 0xFF, 0xFF, 0, 0}));
  ASSERT_TRUE(unsized);
  EXPECT_FALSE(unsized->expedited);
  EXPECT_FALSE(unsized->size_indicated);
  EXPECT_EQ(unsized->value, 0U);
  const auto up = decode_sdo(sdo_upload_segmented_response(5, 0x1008, 0, 300));
  ASSERT_TRUE(up);
  EXPECT_EQ(up->kind, SdoKind::kUploadResponse);
  EXPECT_FALSE(up->expedited);
  EXPECT_TRUE(up->size_indicated);
  EXPECT_EQ(up->value, 300U);
  for (bool t : {false, true}) {
    const auto req = decode_sdo(sdo_upload_segment_request(5, t));
    ASSERT_TRUE(req);
    EXPECT_EQ(req->kind, SdoKind::kUploadSegmentRequest);
    EXPECT_EQ(req->toggle, t);
    EXPECT_EQ(req->index, 0);
    const auto rsp = decode_sdo(sdo_download_segment_response(5, t));
    ASSERT_TRUE(rsp);
    EXPECT_EQ(rsp->kind, SdoKind::kDownloadSegmentResponse);
    EXPECT_EQ(rsp->toggle, t);
    for (std::size_t n = 0; n <= 7; ++n) {
      for (bool last : {false, true}) {
        const auto ds = decode_sdo(sdo_download_segment(5, t, d, n, last));
        ASSERT_TRUE(ds);
        EXPECT_EQ(ds->kind, SdoKind::kDownloadSegmentRequest);
        EXPECT_EQ(ds->node, 5);
        EXPECT_EQ(ds->toggle, t);
        EXPECT_EQ(ds->last, last);
        EXPECT_EQ(ds->data_len, n);
        EXPECT_EQ(std::memcmp(ds->data, d, n), 0);
        const auto us = decode_sdo(sdo_upload_segment(5, t, d, n, last));
        ASSERT_TRUE(us);
        EXPECT_EQ(us->kind, SdoKind::kUploadSegmentResponse);
        EXPECT_EQ(us->toggle, t);
        EXPECT_EQ(us->last, last);
        EXPECT_EQ(us->data_len, n);
        EXPECT_EQ(std::memcmp(us->data, d, n), 0);
      }
    }
  }
}

TEST(SdoSegmentedFrames, MalformedSegmentFramesDoNotDecode) {
  using canopen::decode_sdo;
  // wrong length: every segment frame of 7 bytes, or of 0
  for (std::uint32_t id : {0x585U, 0x605U}) {
    for (std::uint8_t cmd : {0x00, 0x10, 0x0B, 0x20, 0x30, 0x60, 0x70, 0x21, 0x41}) {
      EXPECT_FALSE(decode_sdo(frame(id, {cmd, 1, 2, 3, 4, 5, 6}))) << std::hex << id << " " << int(cmd);
    }
    EXPECT_FALSE(decode_sdo(frame(id, {})));
  }
  // a reserved (x) bit set
  for (std::uint8_t cmd : {0x21, 0x22, 0x24, 0x28, 0x31, 0x38}) {  // download segment response: bits 3-0 are x
    EXPECT_FALSE(decode_sdo(frame(0x585, {cmd, 0, 0, 0, 0, 0, 0, 0}))) << int(cmd);
  }
  for (std::uint8_t cmd : {0x61, 0x62, 0x64, 0x68, 0x71, 0x7F}) {  // upload segment request: bits 3-0 are x
    EXPECT_FALSE(decode_sdo(frame(0x605, {cmd, 0, 0, 0, 0, 0, 0, 0}))) << int(cmd);
  }
  EXPECT_FALSE(decode_sdo(frame(0x605, {0x31, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));  // initiate download: bit 4 is x
  EXPECT_FALSE(decode_sdo(frame(0x585, {0x51, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));  // initiate upload response: bit 4
  EXPECT_FALSE(decode_sdo(frame(0x605, {0x25, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));  // segmented (e = 0) with n
  EXPECT_FALSE(decode_sdo(frame(0x585, {0x4D, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  // block transfers and cs 7 are not these transfers'
  for (std::uint8_t cmd : {0xA0, 0xA4, 0xC0, 0xC2, 0xE0}) {
    EXPECT_FALSE(decode_sdo(frame(0x605, {cmd, 0x08, 0x10, 0x00, 0, 0, 0, 0}))) << int(cmd);
    EXPECT_FALSE(decode_sdo(frame(0x585, {cmd, 0x08, 0x10, 0x00, 0, 0, 0, 0}))) << int(cmd);
  }
  // a segment of another identifier (a PDO, node 0, an extended frame)
  EXPECT_FALSE(decode_sdo(frame(0x185, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  EXPECT_FALSE(decode_sdo(frame(0x580, {0x00, 1, 2, 3, 4, 5, 6, 7})));
  Frame ext = frame(0x585, {0x00, 1, 2, 3, 4, 5, 6, 7});
  ext.can_id |= CAN_EFF_FLAG;
  EXPECT_FALSE(decode_sdo(ext));
  // and the server answers what it cannot read with 0504 0001h, naming the object the frame would
  Rig r;
  EXPECT_TRUE(r.to_server(frame(0x605, {0x61, 0x08, 0x10, 0x00, 0, 0, 0, 0})));
  EXPECT_TRUE(r.to_server(frame(0x605, {0xC2, 0x08, 0x10, 0x00, 0x1E, 0, 0, 0})));
  EXPECT_EQ(r.take(), (std::vector<std::string>{"605: 61 08 10 00 00 00 00 00", "585: 80 08 10 00 01 00 04 05",
                                                "605: C2 08 10 00 1E 00 00 00", "585: 80 08 10 00 01 00 04 05"}));
}

TEST(SdoSegmentedFrames, ObjectEntryTextMakesAByteStringAndNumbersStayAggregates) {
  const ObjectEntry name = ObjectEntry::text(0x1008, 0, "backdrive simdrive");
  EXPECT_EQ(name.index, 0x1008);
  EXPECT_EQ(name.subindex, 0);
  EXPECT_TRUE(name.is_bytes());
  EXPECT_EQ(name.size, 18);
  EXPECT_EQ(name.capacity, canopen::kMaxObjectBytes);
  EXPECT_TRUE(name.readable);
  EXPECT_FALSE(name.writable);
  EXPECT_EQ(text_of(name.bytes, name.size), "backdrive simdrive");
  const ObjectEntry cut = ObjectEntry::text(0x2000, 1, "0123456789", true, true, 4);
  EXPECT_EQ(cut.size, 4);
  EXPECT_EQ(cut.capacity, 4);
  EXPECT_TRUE(cut.writable);
  const ObjectEntry number{0x6060, 0, 1, true, true, 10};
  EXPECT_FALSE(number.is_bytes());
  EXPECT_EQ(number.capacity, 0);
  canopen::ObjectDictionary<2> od;
  ASSERT_TRUE(od.add(name));
  ASSERT_TRUE(od.add(number));
  EXPECT_EQ(od.bytes(0x6060, 0), nullptr);
  const std::uint8_t* stored = od.bytes(0x1008, 0);
  ASSERT_NE(stored, nullptr);
  EXPECT_EQ(text_of(stored, 18), "backdrive simdrive");
}

}  // namespace
