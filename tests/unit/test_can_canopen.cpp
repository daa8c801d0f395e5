// The first layer of the CAN path (issue 11): the loopback bus, the bus-load
// arithmetic (against bit-stuffed frames built here with their real CRC), the
// CiA 301 frames (NMT, heartbeat, EMCY, SYNC, expedited SDO and aborts), the
// SDO client against the SDO server over the loopback bus (every refusal's
// abort code, the timeout), the heartbeat consumer, and the CiA 402 state
// machine as the master drives it (against a drive model that follows
// CiA 402-2's transitions).

#include "backdrive/hal/can/bus_load.hpp"
#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/cia402.hpp"
#include "backdrive/hal/canopen/sdo.hpp"

#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace backdrive::hal;
using can::BusStatus;
using can::Frame;

Frame frame(std::uint32_t id, std::vector<std::uint8_t> bytes) { return can::make_frame(id, bytes.data(), bytes.size()); }

std::vector<std::uint8_t> bytes(const Frame& f) { return {f.data, f.data + f.len}; }

// ---- the loopback bus

TEST(LoopbackBus, EveryOtherEndpointSeesEachFrameInOrderAndFullQueuesAreCounted) {
  can::LoopbackBus bus(4);
  auto& master = bus.connect();
  auto& a = bus.connect();
  auto& b = bus.connect();
  ASSERT_EQ(master.send(frame(0x080, {})), BusStatus::kOk);
  ASSERT_EQ(a.send(frame(0x181, {1, 2, 3})), BusStatus::kOk);
  Frame f{};
  EXPECT_EQ(a.receive(f), BusStatus::kOk);  // a sees the master's SYNC, not its own PDO
  EXPECT_EQ(can::standard_id(f), 0x080);
  EXPECT_EQ(a.receive(f), BusStatus::kEmpty);
  EXPECT_EQ(b.pending(), 2U);
  EXPECT_EQ(b.receive(f), BusStatus::kOk);
  EXPECT_EQ(can::standard_id(f), 0x080);
  EXPECT_EQ(b.receive(f), BusStatus::kOk);
  EXPECT_EQ(can::standard_id(f), 0x181);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(master.receive(f), BusStatus::kOk);
  EXPECT_EQ(can::standard_id(f), 0x181);
  // a receive queue of 4: the fifth and later frames are dropped and counted, the first four kept
  for (int i = 0; i < 6; ++i) ASSERT_EQ(master.send(frame(0x200 + static_cast<std::uint32_t>(i), {})), BusStatus::kOk);
  EXPECT_EQ(a.pending(), 4U);
  EXPECT_EQ(a.counters().rx_dropped, 2U);
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(a.receive(f), BusStatus::kOk);
    EXPECT_EQ(can::standard_id(f), 0x200 + i);
  }
  // a full transmit queue: refused, counted, nothing delivered
  master.set_tx_budget(1);
  EXPECT_EQ(master.send(frame(0x300, {})), BusStatus::kOk);
  EXPECT_EQ(master.send(frame(0x301, {})), BusStatus::kQueueFull);
  EXPECT_EQ(master.counters().tx_dropped, 1U);
  EXPECT_EQ(master.counters().sent, 8U);     // SYNC, the six, 0x300
  EXPECT_EQ(b.counters().rx_dropped, 3U);    // b never read the six: 4 kept, two and then 0x300 dropped
  EXPECT_EQ(a.pending(), 1U);                // 0x300 (0x301 was never sent)
  // an error frame is counted as such
  Frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.len = CAN_ERR_DLC;
  master.set_tx_budget(-1);
  auto& c = bus.connect();
  ASSERT_EQ(master.send(err), BusStatus::kOk);
  ASSERT_EQ(c.receive(f), BusStatus::kOk);
  EXPECT_EQ(c.counters().error_frames, 1U);
  EXPECT_EQ(can::standard_id(f), -1);
  EXPECT_THROW(can::LoopbackBus(0), std::invalid_argument);
}

// ---- bus load: the bit counts against frames stuffed here

/// The bits of a standard data frame from SOF to the end of the CRC (the stuffed part), CRC-15 included.
std::vector<int> stuffed_part(std::uint32_t id, const std::uint8_t* data, int n) {
  std::vector<int> b;
  auto put = [&](std::uint32_t v, int bits) {
    for (int i = bits - 1; i >= 0; --i) b.push_back(static_cast<int>((v >> i) & 1U));
  };
  put(0, 1);   // SOF
  put(id, 11);
  put(0, 1);   // RTR
  put(0, 1);   // IDE
  put(0, 1);   // r0
  put(static_cast<std::uint32_t>(n), 4);
  for (int i = 0; i < n; ++i) put(data[i], 8);
  std::uint32_t crc = 0;  // CRC-15, polynomial 0x4599 (ISO 11898-1)
  for (int bit : b) {
    const std::uint32_t next = static_cast<std::uint32_t>(bit) ^ ((crc >> 14) & 1U);
    crc = (crc << 1) & 0x7FFF;
    if (next != 0U) crc ^= 0x4599;
  }
  put(crc, 15);
  return b;
}

/// Stuff bits a CAN controller inserts: one after every five equal bits (the stuff bit counts in the next run).
int stuff_bits(const std::vector<int>& bits) {
  int count = 0, run = 0, last = -1;
  for (int bit : bits) {
    if (bit == last) {
      ++run;
    } else {
      last = bit;
      run = 1;
    }
    if (run == 5) {
      ++count;
      last = 1 - bit;  // the stuff bit, opposite
      run = 1;
    }
  }
  return count;
}

TEST(BusLoad, FrameBitsAreTheStuffedFramesAndSevenEightByteFramesFitInOneMillisecond) {
  EXPECT_EQ(can::classic_frame_bits(8).nominal, 111);    // issue 11: 111 µs at 1 Mbit/s
  EXPECT_EQ(can::classic_frame_bits(8).worst_case, 135);  // ... to 135 µs
  EXPECT_EQ(can::classic_frame_bits(0).nominal, 47);
  EXPECT_EQ(can::classic_frame_bits(8, true).nominal, 131);
  // frames built bit by bit: their stuff bits never exceed the bound, and some reach it
  std::mt19937 rng(11);
  for (int n = 0; n <= 8; ++n) {
    int most = 0;
    for (int k = 0; k < 4000; ++k) {
      std::uint8_t d[8];
      const bool uniform = k % 2 == 0;  // runs of equal bits stuff the most
      for (int i = 0; i < 8; ++i) d[i] = uniform ? static_cast<std::uint8_t>(k % 4 == 0 ? 0x00 : 0xFF)
                                                 : static_cast<std::uint8_t>(rng());
      const std::uint32_t id = uniform ? (k % 4 == 0 ? 0x000U : 0x7FFU) : rng() & 0x7FFU;
      const auto part = stuffed_part(id, d, n);
      ASSERT_EQ(static_cast<int>(part.size()) + 13, can::classic_frame_bits(n).nominal);
      const int s = stuff_bits(part);
      ASSERT_LE(static_cast<int>(part.size()) + 13 + s, can::classic_frame_bits(n).worst_case) << n;
      most = std::max(most, s);
    }
    // and it is not loose: frames of equal bytes come within 10 bits of it (the bound itself
    // needs runs of four between stuff bits throughout, which the fixed bits and the CRC rarely allow)
    EXPECT_GE(static_cast<int>(can::classic_frame_bits(n).nominal) + most,
              can::classic_frame_bits(n).worst_case - 10)
        << "n = " << n;
  }
  can::CycleTraffic seven, eight;
  seven.frames[8] = 7;
  eight.frames[8] = 8;
  const auto l7 = can::cycle_load(seven, 1e6, 1e-3, 1.0), l8 = can::cycle_load(eight, 1e6, 1e-3, 1.0);
  EXPECT_NEAR(l7.worst_case_s, 945e-6, 1e-12);
  EXPECT_NEAR(l7.nominal_s, 777e-6, 1e-12);
  EXPECT_TRUE(l7.fits);
  EXPECT_FALSE(l8.fits);
  EXPECT_FALSE(can::cycle_load(seven, 1e6, 1e-3, 0.7).fits);  // with headroom for SDO, EMCY, heartbeats
  EXPECT_FALSE(can::cycle_load(seven, 0.0, 1e-3, 1.0).fits);
}

// ---- CiA 301 frames

TEST(Cia301, NmtHeartbeatSyncAndEmcyFrames) {
  using namespace backdrive::hal::canopen;
  const Frame nmt = nmt_frame(NmtCommand::kStart, 5);
  EXPECT_EQ(can::standard_id(nmt), 0x000);
  EXPECT_EQ(bytes(nmt), (std::vector<std::uint8_t>{0x01, 0x05}));
  EXPECT_EQ(bytes(nmt_frame(NmtCommand::kResetCommunication, 0)), (std::vector<std::uint8_t>{0x82, 0x00}));
  const auto hb = decode_heartbeat(heartbeat_frame(3, NmtState::kOperational));
  ASSERT_TRUE(hb);
  EXPECT_EQ(hb->node, 3);
  EXPECT_EQ(hb->state, NmtState::kOperational);
  EXPECT_EQ(decode_heartbeat(frame(0x703, {0x00}))->state, NmtState::kBootUp);
  EXPECT_EQ(decode_heartbeat(frame(0x703, {0x85}))->state, NmtState::kOperational);  // node guarding's toggle bit
  EXPECT_FALSE(decode_heartbeat(frame(0x703, {0x06})));          // not a state
  EXPECT_FALSE(decode_heartbeat(frame(0x703, {0x05, 0x00})));    // wrong length
  EXPECT_FALSE(decode_heartbeat(frame(0x700, {0x05})));          // node 0
  EXPECT_FALSE(decode_heartbeat(frame(0x183, {0x05})));          // a PDO
  Frame ext = heartbeat_frame(3, NmtState::kOperational);
  ext.can_id |= CAN_EFF_FLAG;
  EXPECT_FALSE(decode_heartbeat(ext));
  EXPECT_EQ(can::standard_id(sync_frame()), 0x080);
  EXPECT_EQ(sync_frame().len, 0);
  EXPECT_EQ(bytes(sync_frame(7)), (std::vector<std::uint8_t>{7}));
  Emergency e;
  e.node = 2;
  e.error_code = 0x2310;  // CiA 402: continuous over-current
  e.error_register = 0x03;
  e.manufacturer[4] = 0xAB;
  const Frame ef = emcy_frame(e);
  EXPECT_EQ(can::standard_id(ef), 0x082);
  EXPECT_EQ(bytes(ef), (std::vector<std::uint8_t>{0x10, 0x23, 0x03, 0, 0, 0, 0, 0xAB}));
  const auto back = decode_emcy(ef);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->node, 2);
  EXPECT_EQ(back->error_code, 0x2310);
  EXPECT_EQ(back->error_register, 0x03);
  EXPECT_EQ(back->manufacturer[4], 0xAB);
  EXPECT_FALSE(decode_emcy(sync_frame()));  // SYNC shares 0x080 but is node 0
  EXPECT_FALSE(decode_emcy(frame(0x082, {0x10, 0x23})));
}

TEST(Cia301, ExpeditedSdoFramesAreTheStandardBytesAndDecodeBack) {
  using namespace backdrive::hal::canopen;
  // write 6060h:00 = 10 (1 byte), 6071h:00 = -100 (2 bytes), 60FFh:00 (4 bytes) to node 1
  EXPECT_EQ(bytes(sdo_download_request(1, 0x6060, 0, 10, 1)),
            (std::vector<std::uint8_t>{0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}));
  EXPECT_EQ(bytes(sdo_download_request(1, 0x6071, 0, static_cast<std::uint16_t>(-100), 2)),
            (std::vector<std::uint8_t>{0x2B, 0x71, 0x60, 0x00, 0x9C, 0xFF, 0, 0}));
  EXPECT_EQ(bytes(sdo_download_request(1, 0x60FF, 0, 0x12345678, 4)),
            (std::vector<std::uint8_t>{0x23, 0xFF, 0x60, 0x00, 0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(can::standard_id(sdo_download_request(1, 0x6060, 0, 10, 1)), 0x601);
  EXPECT_EQ(bytes(sdo_upload_request(4, 0x1018, 1)), (std::vector<std::uint8_t>{0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(sdo_download_response(4, 0x6060, 0)), (std::vector<std::uint8_t>{0x60, 0x60, 0x60, 0, 0, 0, 0, 0}));
  for (int size = 1; size <= 4; ++size) {
    const auto up = decode_sdo(sdo_upload_response(9, 0x6041, 0, 0xA1B2C3D4U, size));
    ASSERT_TRUE(up);
    EXPECT_EQ(up->kind, SdoKind::kUploadResponse);
    EXPECT_EQ(up->node, 9);
    EXPECT_EQ(up->index, 0x6041);
    EXPECT_EQ(up->size, size);
    EXPECT_EQ(up->value, size == 4 ? 0xA1B2C3D4U : (0xA1B2C3D4U & ((1U << (8 * size)) - 1U)));
    const auto down = decode_sdo(sdo_download_request(9, 0x6040, 0, 0x0F, size));
    ASSERT_TRUE(down);
    EXPECT_EQ(down->kind, SdoKind::kDownloadRequest);
    EXPECT_EQ(down->size, size);
    EXPECT_EQ(down->value, 0x0FU);
  }
  EXPECT_EQ(bytes(sdo_upload_response(1, 0x6041, 0, 0x0237, 2)),
            (std::vector<std::uint8_t>{0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}));
  // an abort, either way, with its text
  const auto ab = decode_sdo(sdo_abort(3, 0x2000, 5, 0x06020000, true));
  ASSERT_TRUE(ab);
  EXPECT_EQ(ab->kind, SdoKind::kAbort);
  EXPECT_EQ(ab->index, 0x2000);
  EXPECT_EQ(ab->subindex, 5);
  EXPECT_EQ(ab->value, 0x06020000U);
  EXPECT_EQ(std::string(sdo_abort_text(ab->value)), "object does not exist in the object dictionary");
  EXPECT_EQ(std::string(sdo_abort_text(0x05040000)), "SDO protocol timed out");
  EXPECT_EQ(std::string(sdo_abort_text(0x12345678)), "unknown SDO abort code");
  EXPECT_EQ(can::standard_id(sdo_abort(3, 0x2000, 5, 0x08000000, false)), 0x603);
  // a segmented upload's first response: not expedited, its size
  const auto seg = decode_sdo(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x20, 0x00, 0x00, 0x00}));
  ASSERT_TRUE(seg);
  EXPECT_FALSE(seg->expedited);
  EXPECT_EQ(seg->value, 32U);
  // malformed: short, a reserved bit set, a client command on the server's identifier, node 0
  EXPECT_FALSE(decode_sdo(frame(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0})));
  EXPECT_FALSE(decode_sdo(frame(0x581, {0x61, 0x60, 0x60, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(decode_sdo(frame(0x581, {0x23, 0x60, 0x60, 0, 0, 0, 0, 0})));
  EXPECT_FALSE(decode_sdo(frame(0x600, {0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0})));
  EXPECT_FALSE(decode_sdo(frame(0x181, {0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0})));
}

TEST(Cia301, RandomFramesNeverDecodeIntoAnInconsistentValue) {
  using namespace backdrive::hal::canopen;
  std::mt19937 rng(301);
  int sdo = 0, hb = 0, emcy = 0;
  for (int k = 0; k < 400000; ++k) {
    Frame f{};
    f.can_id = rng() & (k % 10 == 0 ? 0xE0000FFFU : 0x7FFU);  // some with EFF/RTR/ERR bits
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    if (const auto s = decode_sdo(f)) {
      ++sdo;
      ASSERT_TRUE(valid_node(s->node));
      ASSERT_LE(s->size, 4);
      ASSERT_EQ(f.len, 8);
      if (s->kind == SdoKind::kAbort) {
        ASSERT_EQ(f.data[0], 0x80);
      }
      if (s->size > 0 && s->size < 4) {
        ASSERT_LT(s->value, 1U << (8 * s->size));
      }
    }
    if (const auto h = decode_heartbeat(f)) {
      ++hb;
      ASSERT_TRUE(valid_node(h->node));
    }
    if (const auto e = decode_emcy(f)) {
      ++emcy;
      ASSERT_TRUE(valid_node(e->node));
    }
  }
  EXPECT_GT(sdo, 100);  // the decoders were exercised, not only refusing
  EXPECT_GT(hb, 10);
  EXPECT_GT(emcy, 100);
}

// ---- the SDO client against the SDO server, over the loopback bus

struct SdoRig {
  can::LoopbackBus bus;
  can::LoopbackBus::Endpoint& master = bus.connect();
  can::LoopbackBus::Endpoint& slave = bus.connect();
  can::LoopbackBus::Endpoint& sniffer = bus.connect();
  canopen::ObjectDictionary<8> od;
  canopen::SdoServer<8> server{slave, 5, od};
  canopen::SdoClient client{master, 5, 0.05};
  const canopen::ObjectEntry* written = nullptr;
  bool serve = true;
  SdoRig() {
    od.add({0x6040, 0, 2, false, true, 0});     // controlword: write-only here
    od.add({0x6041, 0, 2, true, false, 0x0250});  // statusword: read-only
    od.add({0x6060, 0, 1, true, true, 0});       // modes of operation
    od.add({0x1018, 1, 4, true, false, 0x000000AB});  // identity: vendor id
  }
  /// Deliver what is on the bus until it is quiet.
  void pump(double now_s) {
    Frame f{};
    for (int k = 0; k < 10; ++k) {
      bool moved = false;
      while (serve && slave.receive(f) == BusStatus::kOk) {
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
  }
};

TEST(Sdo, ClientAndServerTransferAndEveryRefusalIsItsCia301Abort) {
  using canopen::SdoClient;
  namespace ac = canopen::abort_code;
  SdoRig r;
  ASSERT_TRUE(r.client.start_download(0x6060, 0, 10, 1, 0.0));
  EXPECT_FALSE(r.client.start_upload(0x6041, 0, 0.0)) << "one transfer at a time";
  r.pump(0.001);
  EXPECT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.od.value(0x6060, 0), 10U);
  ASSERT_NE(r.written, nullptr);
  EXPECT_EQ(r.written->index, 0x6060);
  ASSERT_TRUE(r.client.start_upload(0x6041, 0, 0.002));
  r.pump(0.003);
  EXPECT_EQ(r.client.state(), SdoClient::State::kDone);
  EXPECT_EQ(r.client.value(), 0x0250U);
  EXPECT_EQ(r.client.size(), 2);
  struct Refusal {
    bool upload;
    std::uint16_t index;
    std::uint8_t sub;
    int size;
    std::uint32_t code;
  };
  for (const Refusal& x : {Refusal{false, 0x6041, 0, 2, ac::kReadOnly}, Refusal{true, 0x6040, 0, 0, ac::kWriteOnly},
                           Refusal{true, 0x2000, 0, 0, ac::kNoObject}, Refusal{true, 0x1018, 2, 0, ac::kNoSubindex},
                           Refusal{false, 0x6060, 0, 2, ac::kLengthHigh}, Refusal{false, 0x6040, 0, 1, ac::kLengthLow}}) {
    SCOPED_TRACE(std::to_string(x.index) + ":" + std::to_string(x.sub));
    ASSERT_TRUE(x.upload ? r.client.start_upload(x.index, x.sub, 0.01) : r.client.start_download(x.index, x.sub, 1, x.size, 0.01));
    r.pump(0.011);
    EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
    EXPECT_EQ(r.client.abort_code(), x.code);
    EXPECT_STRNE(r.client.abort_text(), "unknown SDO abort code");
  }
  EXPECT_EQ(r.od.value(0x6041, 0), 0x0250U) << "a refused write changed nothing";
  // a request the server cannot serve (a block download, ccs 6) is aborted, not ignored
  // (segmented transfers are served: test_canopen_sdo.cpp)
  Frame seg = frame(0x605, {0xC2, 0x00, 0x20, 0x00, 0x10, 0, 0, 0});
  ASSERT_EQ(r.master.send(seg), BusStatus::kOk);
  Frame f{};
  while (r.sniffer.receive(f) == BusStatus::kOk) {
  }
  Frame got{};
  ASSERT_EQ(r.slave.receive(got), BusStatus::kOk);
  EXPECT_TRUE(r.server.on_frame(got));
  ASSERT_EQ(r.sniffer.receive(f), BusStatus::kOk);
  const auto ab = canopen::decode_sdo(f);
  ASSERT_TRUE(ab);
  EXPECT_EQ(ab->kind, canopen::SdoKind::kAbort);
  EXPECT_EQ(ab->value, ac::kCommand);
  EXPECT_EQ(ab->index, 0x2000);
}

TEST(Sdo, AnUnansweredTransferTimesOutAndTheClientSendsTheAbort) {
  using canopen::SdoClient;
  SdoRig r;
  r.serve = false;  // the drive is silent
  ASSERT_TRUE(r.client.start_upload(0x6041, 0, 1.0));
  r.pump(1.04);
  EXPECT_EQ(r.client.state(), SdoClient::State::kBusy) << "40 ms: within the 50 ms timeout";
  r.pump(1.06);
  EXPECT_EQ(r.client.state(), SdoClient::State::kTimedOut);
  EXPECT_EQ(r.client.abort_code(), canopen::abort_code::kTimeout);
  EXPECT_STREQ(r.client.abort_text(), "SDO protocol timed out");
  Frame f{}, last{};
  int frames = 0;
  while (r.sniffer.receive(f) == BusStatus::kOk) {
    last = f;
    ++frames;
  }
  ASSERT_EQ(frames, 2);  // the request, then the abort
  EXPECT_EQ(can::standard_id(last), 0x605);
  EXPECT_EQ(canopen::decode_sdo(last)->value, canopen::abort_code::kTimeout);
  // answers to another node, or to another object, are not this transfer's
  ASSERT_TRUE(r.client.start_upload(0x6041, 0, 2.0));
  ASSERT_EQ(r.slave.send(canopen::sdo_upload_response(6, 0x6041, 0, 1, 2)), BusStatus::kOk);
  ASSERT_EQ(r.slave.send(canopen::sdo_upload_response(5, 0x6040, 0, 1, 2)), BusStatus::kOk);
  r.pump(2.001);
  EXPECT_TRUE(r.client.busy());
  // a segmented answer: the client asks for the first segment (CiA 301 §7.2.4.3.7, t = 0) ...
  while (r.sniffer.receive(f) == BusStatus::kOk) {
  }
  ASSERT_EQ(r.slave.send(frame(0x585, {0x41, 0x41, 0x60, 0x00, 0x20, 0, 0, 0})), BusStatus::kOk);
  r.pump(2.002);
  EXPECT_TRUE(r.client.busy());
  ASSERT_EQ(r.sniffer.receive(f), BusStatus::kOk);  // the test's frame
  ASSERT_EQ(r.sniffer.receive(f), BusStatus::kOk);
  EXPECT_EQ(can::standard_id(f), 0x605);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x60, 0, 0, 0, 0, 0, 0, 0}));
  // ... and an expedited answer in its place is a command out of turn: the client aborts it
  ASSERT_EQ(r.slave.send(canopen::sdo_upload_response(5, 0x6041, 0, 1, 2)), BusStatus::kOk);
  r.pump(2.003);
  EXPECT_EQ(r.client.state(), SdoClient::State::kAborted);
  EXPECT_EQ(r.client.abort_code(), canopen::abort_code::kCommand);
}

TEST(Heartbeat, ALostNodeIsReportedAfterItsTimeoutAndABootUpAfterOperationIsAReset) {
  canopen::HeartbeatMonitor hb;
  ASSERT_TRUE(hb.watch(1, 0.1));
  ASSERT_TRUE(hb.watch(2, 0.1));
  EXPECT_FALSE(hb.watch(0, 0.1));
  hb.start(0.0);
  EXPECT_EQ(hb.lost(0.05), 0);
  EXPECT_TRUE(hb.on_frame(canopen::heartbeat_frame(1, canopen::NmtState::kBootUp), 0.01));
  EXPECT_TRUE(hb.on_frame(canopen::heartbeat_frame(1, canopen::NmtState::kOperational), 0.06));
  EXPECT_FALSE(hb.on_frame(canopen::heartbeat_frame(3, canopen::NmtState::kOperational), 0.06));  // not watched
  EXPECT_EQ(hb.lost(0.11), 2) << "node 2 never heard from within 100 ms of the start";
  EXPECT_TRUE(hb.on_frame(canopen::heartbeat_frame(2, canopen::NmtState::kOperational), 0.12));
  EXPECT_EQ(hb.lost(0.15), 0);
  EXPECT_EQ(hb.lost(0.161), 1) << "node 1 silent for more than 100 ms";
  EXPECT_EQ(hb.rebooted(), 0) << "its boot-up came first";
  EXPECT_EQ(hb.state(1), canopen::NmtState::kOperational);
  EXPECT_TRUE(hb.on_frame(canopen::heartbeat_frame(2, canopen::NmtState::kBootUp), 0.2));
  EXPECT_EQ(hb.rebooted(), 2);
}

// ---- CiA 402: the master's commands against a drive that follows CiA 402-2's transitions

using canopen::DriveState;

/// A drive's statusword in state s, with random bits where CiA 402 does not care.
std::uint16_t statusword(DriveState s, std::uint16_t noise) {
  // the bits CiA 402 does not care about in state s: 4, 7, 8-15, and 5 where the mask is 0x4F
  const bool mask_4f = s == DriveState::kNotReadyToSwitchOn || s == DriveState::kSwitchOnDisabled ||
                       s == DriveState::kFaultReactionActive || s == DriveState::kFault;
  const std::uint16_t free = mask_4f ? 0xFFB0 : 0xFF90;
  return static_cast<std::uint16_t>((noise & free) | canopen::statusword_bits(s));
}

DriveState drive_step(DriveState s, std::uint16_t cw, std::uint16_t prev) { return canopen::drive_transition(s, cw, prev); }

TEST(Cia402, TheDrivesTransitionsAreCia402sTable) {
  using S = DriveState;
  struct Row {
    S from;
    std::uint16_t cw, prev;
    S to;
    const char* transition;
  };
  // CiA 402-2 Figure 8 / Table 28, the commands as a master writes them
  const Row rows[] = {
      {S::kNotReadyToSwitchOn, 0x0000, 0, S::kSwitchOnDisabled, "1 (automatic)"},
      {S::kSwitchOnDisabled, 0x0006, 0, S::kReadyToSwitchOn, "2 shutdown"},
      {S::kSwitchOnDisabled, 0x000F, 0, S::kSwitchOnDisabled, "enable is not a command here"},
      {S::kReadyToSwitchOn, 0x0007, 0, S::kSwitchedOn, "3 switch on"},
      {S::kSwitchedOn, 0x000F, 0, S::kOperationEnabled, "4 enable operation"},
      {S::kOperationEnabled, 0x0007, 0, S::kSwitchedOn, "5 disable operation"},
      {S::kSwitchedOn, 0x0006, 0, S::kReadyToSwitchOn, "6 shutdown"},
      {S::kReadyToSwitchOn, 0x0000, 0, S::kSwitchOnDisabled, "7 disable voltage"},
      {S::kReadyToSwitchOn, 0x0002, 0, S::kSwitchOnDisabled, "7 quick stop"},
      {S::kOperationEnabled, 0x0006, 0, S::kReadyToSwitchOn, "8 shutdown"},
      {S::kOperationEnabled, 0x0000, 0, S::kSwitchOnDisabled, "9 disable voltage"},
      {S::kSwitchedOn, 0x0000, 0, S::kSwitchOnDisabled, "10 disable voltage"},
      {S::kOperationEnabled, 0x0002, 0, S::kQuickStopActive, "11 quick stop"},
      {S::kQuickStopActive, 0x0000, 0, S::kSwitchOnDisabled, "12 disable voltage"},
      {S::kFaultReactionActive, 0x0000, 0, S::kFault, "14 (automatic)"},
      {S::kFault, 0x0080, 0x0000, S::kSwitchOnDisabled, "15 fault reset, rising edge"},
      {S::kFault, 0x0080, 0x0080, S::kFault, "15 needs the edge"},
      {S::kFault, 0x000F, 0x0000, S::kFault, "no command leaves fault but the reset"},
      {S::kReadyToSwitchOn, 0x000F, 0, S::kOperationEnabled, "3 + 4 switch on + enable operation"},
      {S::kSwitchedOn, 0x0002, 0, S::kSwitchOnDisabled, "10 quick stop"},
      {S::kSwitchOnDisabled, 0x0106, 0, S::kReadyToSwitchOn, "2 with halt (bit 8) set: still shutdown"},
      {S::kSwitchedOn, 0x007F, 0, S::kOperationEnabled, "4 with the mode bits 4-6 set"},
      {S::kOperationEnabled, 0x000B, 0, S::kQuickStopActive, "11 quick stop with bits 0, 3 set"},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(canopen::drive_transition(r.from, r.cw, r.prev), r.to) << r.transition;
    EXPECT_EQ(canopen::drive_state(canopen::statusword_bits(r.from)), r.from) << r.transition;
  }
}

TEST(Cia402, StatuswordsDecodeWhateverTheDontCareBits) {
  std::mt19937 rng(402);
  for (DriveState s : {DriveState::kNotReadyToSwitchOn, DriveState::kSwitchOnDisabled, DriveState::kReadyToSwitchOn,
                       DriveState::kSwitchedOn, DriveState::kOperationEnabled, DriveState::kQuickStopActive,
                       DriveState::kFaultReactionActive, DriveState::kFault}) {
    for (int k = 0; k < 1000; ++k) {
      ASSERT_EQ(canopen::drive_state(statusword(s, static_cast<std::uint16_t>(rng()))), s) << canopen::to_string(s);
    }
  }
  EXPECT_EQ(canopen::drive_state(0x0067), DriveState::kUnknown);  // "enabled" with switch-on-disabled set
  EXPECT_STREQ(canopen::to_string(canopen::drive_state(0x0237)), "operation enabled");
}

TEST(Cia402, CommandsReadFromTheStatuswordBringAnyDriveToOperationEnabledAndHoldIt) {
  std::mt19937 rng(4021);
  for (DriveState start : {DriveState::kNotReadyToSwitchOn, DriveState::kSwitchOnDisabled,
                           DriveState::kReadyToSwitchOn, DriveState::kSwitchedOn, DriveState::kOperationEnabled,
                           DriveState::kQuickStopActive, DriveState::kFaultReactionActive, DriveState::kFault}) {
    for (std::uint16_t prev0 : {std::uint16_t{0x0000}, std::uint16_t{0x0080}}) {
      DriveState drive = start;
      std::uint16_t prev = prev0;
      int steps = 0;
      while (drive != DriveState::kOperationEnabled && steps < 10) {
        const DriveState seen = canopen::drive_state(statusword(drive, static_cast<std::uint16_t>(rng())));
        ASSERT_EQ(seen, drive);
        const std::uint16_t cw = canopen::command_toward_enabled(seen, (prev & 0x80) != 0);
        drive = drive_step(drive, cw, prev);
        prev = cw;
        ++steps;
      }
      EXPECT_EQ(drive, DriveState::kOperationEnabled) << "from " << canopen::to_string(start);
      EXPECT_LE(steps, 6) << "from " << canopen::to_string(start);
      for (int k = 0; k < 5; ++k) {
        const std::uint16_t cw = canopen::command_toward_enabled(drive, (prev & 0x80) != 0);
        drive = drive_step(drive, cw, prev);
        prev = cw;
      }
      EXPECT_EQ(drive, DriveState::kOperationEnabled) << "held";
      // torque off from operation enabled: disable voltage reaches switch on disabled in one step
      EXPECT_EQ(drive_step(drive, canopen::command_torque_off(), prev), DriveState::kSwitchOnDisabled);
    }
  }
}

}  // namespace
