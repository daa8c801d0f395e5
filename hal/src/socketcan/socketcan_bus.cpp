#include "backdrive/hal/socketcan/socketcan_bus.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace backdrive::hal::can {
namespace {

std::string errno_text(int err) { return std::string(std::strerror(err)) + " (errno " + std::to_string(err) + ")"; }

[[noreturn]] void fail_open(const std::string& interface, const std::string& what, int err) {
  std::string msg = "SocketCAN '" + interface + "': " + what + ": " + errno_text(err);
  if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
    msg = "SocketCAN: this kernel has no AF_CAN (" + errno_text(err) +
          "). Load the CAN modules (modprobe can can_raw; and vcan for a virtual bus), "
          "or run on a kernel that has them, or use --hal sim. "
          "tools/vm/can-vm.sh runs a command in a small VM whose kernel has them.";
  } else if (err == ENODEV) {
    msg = "SocketCAN: no CAN interface '" + interface +
          "' (ip -details link show lists them). For a real bus: ip link set " + interface +
          " up type can bitrate 1000000. For a virtual one: ip link add dev " + interface +
          " type vcan && ip link set up " + interface + ".";
  } else if (err == ENETDOWN) {
    msg = "SocketCAN '" + interface + "': the interface is down: ip link set " + interface + " up";
  }
  throw CanOpenError(msg);
}

}  // namespace

SocketCanBus::SocketCanBus(const std::string& interface, const SocketCanOptions& options)
    : interface_(interface), fd_enabled_(options.fd) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    throw CanOpenError("SocketCAN: '" + interface + "' is not an interface name (1 to " +
                       std::to_string(IFNAMSIZ - 1) + " characters, like can0 or vcan0)");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) fail_open(interface, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);
  auto set = [&](int level, int name, const void* value, socklen_t size, const char* what) {
    if (::setsockopt(fd_, level, name, value, size) != 0) {
      const int err = errno;
      ::close(fd_);
      fd_ = -1;
      fail_open(interface, what, err);
    }
  };
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail_open(interface, "if_nametoindex", err == 0 ? ENODEV : err);
  }
  if (options.filters.empty()) {
    const ::can_filter all{0, 0};
    set(SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof all, "setsockopt CAN_RAW_FILTER");
  } else {
    set(SOL_CAN_RAW, CAN_RAW_FILTER, options.filters.data(),
        static_cast<socklen_t>(options.filters.size() * sizeof(::can_filter)), "setsockopt CAN_RAW_FILTER");
  }
  const ::can_err_mask_t err_mask = options.error_frames ? CAN_ERR_MASK : 0U;
  set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask, "setsockopt CAN_RAW_ERR_FILTER");
  const int own = options.receive_own ? 1 : 0;
  set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "setsockopt CAN_RAW_RECV_OWN_MSGS");
  if (options.fd) {
    const int on = 1;
    set(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on, "setsockopt CAN_RAW_FD_FRAMES (CAN FD)");
  }
  const int on = 1;
  set(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, "setsockopt SO_TIMESTAMPNS");
  set(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "setsockopt SO_RXQ_OVFL");
  if (options.receive_buffer_bytes > 0) {
    set(SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof options.receive_buffer_bytes,
        "setsockopt SO_RCVBUF");
  }
  ::sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<const ::sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail_open(interface, "bind", err);
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

BusStatus SocketCanBus::write_bytes(const void* data, std::size_t size) noexcept {
  if (error_state_.bus_off) return BusStatus::kError;
  const ssize_t n = ::write(fd_, data, size);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.sent;
    return BusStatus::kOk;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
    ++counters_.tx_dropped;
    return BusStatus::kQueueFull;
  }
  return BusStatus::kError;  // ENETDOWN (the interface went down), EINVAL (an FD frame on a classic bus), ...
}

BusStatus SocketCanBus::send(const Frame& frame) noexcept {
  if (frame.len > CAN_MAX_DLEN) return BusStatus::kError;
  return write_bytes(&frame, sizeof frame);
}

BusStatus SocketCanBus::send_fd(const ::canfd_frame& frame) noexcept {
  if (!fd_enabled_ || frame.len > CANFD_MAX_DLEN) return BusStatus::kError;
  return write_bytes(&frame, sizeof frame);
}

BusStatus SocketCanBus::read_one(::canfd_frame& frame, bool& is_fd) noexcept {
  alignas(::cmsghdr) char control[CMSG_SPACE(sizeof(::timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  ::iovec iov{&frame, sizeof frame};
  ::msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return BusStatus::kEmpty;
    return BusStatus::kError;
  }
  if (n == static_cast<ssize_t>(CANFD_MTU)) {
    is_fd = true;
  } else if (n == static_cast<ssize_t>(CAN_MTU)) {
    is_fd = false;
  } else {
    return BusStatus::kError;  // not a frame the kernel makes
  }
  for (::cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      ::timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      last_timestamp_ns_ = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      counters_.rx_dropped += static_cast<std::uint32_t>(drops - kernel_drops_);  // wraps like the kernel's
      kernel_drops_ = drops;
    }
  }
  ++counters_.received;
  if ((frame.can_id & CAN_ERR_FLAG) != 0U) {
    ++counters_.error_frames;
    ::can_frame classic{};
    std::memcpy(&classic, &frame, sizeof classic);
    last_error_ = decode_error_frame(classic);
    error_state_.apply(last_error_);
  }
  return BusStatus::kOk;
}

BusStatus SocketCanBus::receive_fd(::canfd_frame& frame, bool& is_fd) noexcept {
  frame = {};
  return read_one(frame, is_fd);
}

BusStatus SocketCanBus::receive(Frame& frame) noexcept {
  for (;;) {
    ::canfd_frame any{};
    bool is_fd = false;
    const BusStatus s = read_one(any, is_fd);
    if (s != BusStatus::kOk) return s;
    if (is_fd) {
      ++fd_frames_skipped_;
      continue;
    }
    std::memcpy(&frame, &any, sizeof frame);
    return BusStatus::kOk;
  }
}

}  // namespace backdrive::hal::can
