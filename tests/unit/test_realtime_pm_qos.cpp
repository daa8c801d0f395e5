// The real-time loop's PM QoS hold (runtime::CpuLatencyHold, issue 12): while
// a real-time run lasts, /dev/cpu_dma_latency is held at the requested value
// (0 µs by default, as cyclictest does), and released when the run ends.
#include "backdrive/runtime/realtime.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <fcntl.h>
#include <unistd.h>

namespace {

using backdrive::runtime::CpuLatencyHold;

/// The kernel's current aggregate CPU latency request [µs], or -1 if unreadable.
std::int64_t current_request_us() {
  const int fd = ::open("/dev/cpu_dma_latency", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  std::int32_t v = -1;
  const bool ok = ::read(fd, &v, sizeof v) == static_cast<ssize_t>(sizeof v);
  ::close(fd);
  return ok ? v : -1;
}

TEST(RealtimePmQos, HeldWhileAliveAndReleasedAfter) {
  const std::int64_t before = current_request_us();
  if (before < 0) GTEST_SKIP() << "/dev/cpu_dma_latency is not readable here (not root)";
  {
    const CpuLatencyHold hold(0);
    ASSERT_TRUE(hold.held()) << hold.why();
    EXPECT_EQ(current_request_us(), 0);
  }
  EXPECT_EQ(current_request_us(), before);
}

TEST(RealtimePmQos, MinusOneLeavesItAlone) {
  const CpuLatencyHold hold(-1);
  EXPECT_FALSE(hold.held());
  EXPECT_TRUE(hold.why().empty());
}

}  // namespace
