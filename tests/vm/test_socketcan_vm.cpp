// The SocketCAN bus on the real Linux CAN stack (issue 11, ctest -L vm). This
// suite runs inside the VM of tools/vm/can-vm.sh, whose kernel has can,
// can-raw and vcan, with vcan0 up; tests/CMakeLists.txt boots it. Against
// can-utils (cansend, candump): frames both ways, kernel filters, receive
// timestamps, the kernel's drop count, CAN FD, an interface that goes down.

#include "backdrive/hal/socketcan/socketcan_bus.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace backdrive::hal::can;
using namespace std::chrono_literals;

int shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::int64_t realtime_ns() {
  ::timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Waits (up to 5 s) for `n` lines in `path`.
std::vector<std::string> wait_for_lines(const std::string& path, std::size_t n) {
  for (int i = 0; i < 500; ++i) {
    auto l = lines_of(path);
    if (l.size() >= n) return l;
    std::this_thread::sleep_for(10ms);
  }
  return lines_of(path);
}

// Receives until a frame arrives or 2 s pass.
BusStatus receive_within(SocketCanBus& bus, Frame& f) {
  for (int i = 0; i < 2000; ++i) {
    const BusStatus s = bus.receive(f);
    if (s != BusStatus::kEmpty) return s;
    std::this_thread::sleep_for(1ms);
  }
  return BusStatus::kEmpty;
}

class SocketCanVm : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::getenv("BACKDRIVE_IN_VM") == nullptr) {
      GTEST_SKIP() << "runs inside tools/vm/can-vm.sh (ctest -L vm)";
    }
  }
};

TEST_F(SocketCanVm, ReceivesWhatCansendSendsWithTheKernelsTimestamp) {
  SocketCanBus bus("vcan0");
  Frame f{};
  EXPECT_EQ(bus.receive(f), BusStatus::kEmpty) << "a non-blocking socket with nothing waiting";
  const std::int64_t before = realtime_ns();
  ASSERT_EQ(shell("cansend vcan0 181#0102030405060708"), 0);
  ASSERT_EQ(shell("cansend vcan0 12345678#AABB"), 0);
  const std::int64_t after = realtime_ns();
  ASSERT_EQ(receive_within(bus, f), BusStatus::kOk);
  EXPECT_EQ(standard_id(f), 0x181);
  ASSERT_EQ(f.len, 8);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], i + 1);
  EXPECT_GE(bus.last_timestamp_ns(), before);
  EXPECT_LE(bus.last_timestamp_ns(), after);
  ASSERT_EQ(receive_within(bus, f), BusStatus::kOk);
  EXPECT_EQ(f.can_id, 0x12345678U | CAN_EFF_FLAG) << "an extended frame keeps its flag and 29 bits";
  EXPECT_EQ(standard_id(f), -1);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(bus.counters().received, 2U);
  EXPECT_EQ(bus.counters().rx_dropped, 0U);
}

TEST_F(SocketCanVm, CandumpSeesWhatTheBusSends) {
  const std::string log = std::string(std::getenv("TMPDIR")) + "/candump.log";
  std::remove(log.c_str());
  ASSERT_EQ(shell("(timeout 5 candump -L -n 3 vcan0 > " + log + " &)"), 0);
  std::this_thread::sleep_for(1s);  // candump binds (the emulated CPU is slow to start a process)
  SocketCanBus bus("vcan0");
  const std::uint8_t pdo[] = {0x0F, 0x00, 0xE8, 0x03};
  ASSERT_EQ(bus.send(make_frame(0x201, pdo, sizeof pdo)), BusStatus::kOk);
  ASSERT_EQ(bus.send(make_frame(0x080, nullptr, 0)), BusStatus::kOk);  // SYNC
  Frame ext{};
  ext.can_id = 0x1ABCDEF0U | CAN_EFF_FLAG;
  ext.len = 1;
  ext.data[0] = 0x42;
  ASSERT_EQ(bus.send(ext), BusStatus::kOk);
  const auto lines = wait_for_lines(log, 3);
  ASSERT_EQ(lines.size(), 3U);
  EXPECT_NE(lines[0].find("vcan0 201#0F00E803"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("vcan0 080#"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("vcan0 1ABCDEF0#42"), std::string::npos) << lines[2];
  EXPECT_EQ(bus.counters().sent, 3U);
  Frame f{};
  EXPECT_EQ(bus.receive(f), BusStatus::kEmpty) << "a socket does not receive its own frames by default";
}

TEST_F(SocketCanVm, KernelFiltersPassOnlyTheDrivesIdentifiers) {
  SocketCanOptions only_tpdos;
  only_tpdos.filters = {{0x180, 0x7F0}, {0x700, 0x7F0}};  // TPDO1 and heartbeat of nodes 0-15
  SocketCanBus filtered("vcan0", only_tpdos);
  SocketCanBus all("vcan0");
  ASSERT_EQ(shell("cansend vcan0 181#01 && cansend vcan0 281#02 && cansend vcan0 701#05 && "
                  "cansend vcan0 191#03 && cansend vcan0 080#"),
            0);
  std::vector<int> seen;
  Frame f{};
  while (receive_within(filtered, f) == BusStatus::kOk) {
    seen.push_back(standard_id(f));
    if (seen.size() == 2) break;
  }
  EXPECT_EQ(seen, (std::vector<int>{0x181, 0x701}));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(filtered.receive(f), BusStatus::kEmpty) << "0x281, 0x191 and SYNC were filtered out";
  int unfiltered = 0;
  while (receive_within(all, f) == BusStatus::kOk && ++unfiltered < 5) {
  }
  EXPECT_EQ(unfiltered, 5);
}

TEST_F(SocketCanVm, TwoBusesTalkBothWaysAndReceiveOwnIsAnOption) {
  SocketCanOptions own;
  own.receive_own = true;
  SocketCanBus master("vcan0", own);
  SocketCanBus drive("vcan0");
  const std::uint8_t sdo[] = {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0};
  ASSERT_EQ(master.send(make_frame(0x601, sdo, 8)), BusStatus::kOk);
  Frame f{};
  ASSERT_EQ(receive_within(drive, f), BusStatus::kOk);
  EXPECT_EQ(standard_id(f), 0x601);
  ASSERT_EQ(receive_within(master, f), BusStatus::kOk);
  EXPECT_EQ(standard_id(f), 0x601) << "with receive_own the master sees its own request";
  const std::uint8_t reply[] = {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0};
  ASSERT_EQ(drive.send(make_frame(0x581, reply, 8)), BusStatus::kOk);
  ASSERT_EQ(receive_within(master, f), BusStatus::kOk);
  EXPECT_EQ(standard_id(f), 0x581);
  EXPECT_EQ(f.data[4], 0x37);
}

TEST_F(SocketCanVm, FramesTheKernelDroppedAreCounted) {
  SocketCanOptions small;
  small.receive_buffer_bytes = 4096;  // the kernel doubles it; a few dozen frames fit
  SocketCanBus slow("vcan0", small);
  SocketCanBus sender("vcan0");
  int sent = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::uint8_t b[] = {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8)};
    if (sender.send(make_frame(0x300, b, 2)) == BusStatus::kOk) ++sent;
  }
  std::uint64_t got = 0;
  Frame f{};
  while (slow.receive(f) == BusStatus::kOk) ++got;
  // The kernel's drop count travels with each frame it queues (SO_RXQ_OVFL), so the
  // frames queued before the drops carry the old count: the next frame brings the news.
  const std::uint8_t marker[] = {0xFF};
  ASSERT_EQ(sender.send(make_frame(0x301, marker, 1)), BusStatus::kOk);
  ++sent;
  ASSERT_EQ(receive_within(slow, f), BusStatus::kOk);
  ++got;
  EXPECT_EQ(standard_id(f), 0x301);
  EXPECT_GT(slow.counters().rx_dropped, 0U) << "a 4 KiB buffer cannot hold 2000 frames";
  EXPECT_LT(got, 1000U);
  EXPECT_EQ(got + slow.counters().rx_dropped, static_cast<std::uint64_t>(sent))
      << "every frame is either received or counted as dropped";
}

TEST_F(SocketCanVm, CanFdFramesAreAnOption) {
  SocketCanOptions fd;
  fd.fd = true;
  SocketCanBus a("vcan0", fd);
  SocketCanBus b("vcan0", fd);
  SocketCanBus classic("vcan0");
  ::canfd_frame big{};
  big.can_id = 0x210;
  big.len = 64;
  big.flags = CANFD_BRS;
  for (int i = 0; i < 64; ++i) big.data[i] = static_cast<std::uint8_t>(i * 3);
  ASSERT_EQ(a.send_fd(big), BusStatus::kOk);
  ::canfd_frame got{};
  bool is_fd = false;
  BusStatus s = BusStatus::kEmpty;
  for (int i = 0; i < 2000 && s == BusStatus::kEmpty; ++i) {
    s = b.receive_fd(got, is_fd);
    if (s == BusStatus::kEmpty) std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(s, BusStatus::kOk);
  EXPECT_TRUE(is_fd);
  EXPECT_EQ(got.len, 64);
  EXPECT_EQ(got.data[63], static_cast<std::uint8_t>(63 * 3));
  // the classic receive() of an FD socket skips FD frames (counted) and passes classic ones
  ASSERT_EQ(a.send_fd(big), BusStatus::kOk);
  ASSERT_EQ(shell("cansend vcan0 123#01"), 0);
  Frame f{};
  ASSERT_EQ(receive_within(b, f), BusStatus::kOk);  // the second FD frame is skipped
  EXPECT_EQ(standard_id(f), 0x123);
  EXPECT_EQ(b.fd_frames_skipped(), 1U);
  // a socket without the option never sees an FD frame, and cannot send one
  ASSERT_EQ(receive_within(classic, f), BusStatus::kOk);
  EXPECT_EQ(standard_id(f), 0x123);
  EXPECT_EQ(classic.send_fd(big), BusStatus::kError);
}

TEST_F(SocketCanVm, AnInterfaceThatGoesDownIsAnErrorAndOpeningAMissingOneSaysSo) {
  ASSERT_EQ(shell("ip link add dev bdtest0 type vcan && ip link set up bdtest0"), 0);
  {
    SocketCanBus bus("bdtest0");
    const std::uint8_t b[] = {1};
    EXPECT_EQ(bus.send(make_frame(0x100, b, 1)), BusStatus::kOk);
    ASSERT_EQ(shell("ip link set down bdtest0"), 0);
    EXPECT_EQ(bus.send(make_frame(0x100, b, 1)), BusStatus::kError) << "ENETDOWN is a bus fault, not a full queue";
    EXPECT_EQ(bus.counters().tx_dropped, 0U);
  }
  try {
    SocketCanBus down("bdtest0");
    SUCCEED();  // binding a down interface is allowed by the kernel; sending then fails as above
  } catch (const CanOpenError& e) {
    ADD_FAILURE() << e.what();
  }
  ASSERT_EQ(shell("ip link del bdtest0"), 0);
  try {
    SocketCanBus gone("bdtest0");
    FAIL() << "opened a deleted interface";
  } catch (const CanOpenError& e) {
    EXPECT_NE(std::string(e.what()).find("no CAN interface 'bdtest0'"), std::string::npos) << e.what();
  }
}

}  // namespace
