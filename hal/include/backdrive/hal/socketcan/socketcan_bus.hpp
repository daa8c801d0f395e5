#pragma once
// The CAN bus on Linux's SocketCAN (issue 11): a CAN_RAW socket bound to an
// interface by name (can0, vcan0, ...), non-blocking.
//
// - Kernel receive filters (CAN_RAW_FILTER), so the tick reads only the
//   identifiers its drives use.
// - Error frames (CAN_RAW_ERR_FILTER: every class) decoded into the bus's
//   state: bus-off holds until the controller restarts, and while it holds
//   every send is kError, a fault for the loop.
// - Receive timestamps (SO_TIMESTAMPNS): the kernel's time of each frame's
//   arrival, CLOCK_REALTIME nanoseconds.
// - Frames the kernel dropped because the socket's queue was full
//   (SO_RXQ_OVFL) counted in rx_dropped. The kernel attaches its count to
//   each frame it queues, so drops show with the next frame received.
// - A full transmit queue (ENOBUFS, EAGAIN) is kQueueFull and counted; a
//   send never blocks the tick.
// - CAN FD as an option (CAN_RAW_FD_FRAMES): send_fd and receive_fd carry
//   64-byte frames; the classic receive() skips (and counts) FD frames.
//
// Opening (the constructor) allocates and throws CanOpenError with a
// message that says what to do, for example on a kernel without AF_CAN.
// send/receive are noexcept, allocation-free and do one system call each:
// the device's own I/O, the only I/O the tick does.

#include <linux/can.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/can/error_frame.hpp"

namespace backdrive::hal::can {

/// Opening a SocketCAN interface failed; what() says why and what to do.
class CanOpenError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SocketCanOptions {
  /// Kernel receive filters (id, mask; CAN_INV_FILTER in the id inverts one).
  /// Empty: every frame.
  std::vector<::can_filter> filters;
  /// Receive error frames (decoded into error_state()).
  bool error_frames = true;
  /// Also receive this socket's own frames (CAN_RAW_RECV_OWN_MSGS); off, as on a wire.
  bool receive_own = false;
  /// Carry CAN FD frames (needs an FD-capable interface, MTU 72).
  bool fd = false;
  /// The socket's receive buffer in bytes (SO_RCVBUF); 0 keeps the kernel's default.
  int receive_buffer_bytes = 0;
};

class SocketCanBus final : public CanBus {
 public:
  /// Opens and binds a CAN_RAW socket to `interface` (throws CanOpenError).
  explicit SocketCanBus(const std::string& interface, const SocketCanOptions& options = {});
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  BusStatus send(const Frame& frame) noexcept override;
  /// The next classic or error frame; kEmpty when none waits.
  BusStatus receive(Frame& frame) noexcept override;
  const BusCounters& counters() const noexcept override { return counters_; }

  /// A CAN FD frame (needs options.fd).
  BusStatus send_fd(const ::canfd_frame& frame) noexcept;
  /// The next frame of either kind; `is_fd` says which (needs options.fd for FD frames).
  BusStatus receive_fd(::canfd_frame& frame, bool& is_fd) noexcept;

  /// The kernel's arrival time of the last frame received, CLOCK_REALTIME ns (−1 before one).
  std::int64_t last_timestamp_ns() const noexcept { return last_timestamp_ns_; }
  /// The error frames' running state (bus-off, error passive, counts).
  const BusErrorState& error_state() const noexcept { return error_state_; }
  /// The last error frame decoded.
  const ErrorFrame& last_error() const noexcept { return last_error_; }
  /// FD frames that the classic receive() skipped.
  std::uint64_t fd_frames_skipped() const noexcept { return fd_frames_skipped_; }
  const std::string& interface() const noexcept { return interface_; }
  int fd() const noexcept { return fd_; }

 private:
  BusStatus read_one(::canfd_frame& frame, bool& is_fd) noexcept;
  BusStatus write_bytes(const void* data, std::size_t size) noexcept;

  std::string interface_;
  bool fd_enabled_ = false;
  int fd_ = -1;
  BusCounters counters_;
  BusErrorState error_state_;
  ErrorFrame last_error_;
  std::int64_t last_timestamp_ns_ = -1;
  std::uint32_t kernel_drops_ = 0;  // SO_RXQ_OVFL's running count
  std::uint64_t fd_frames_skipped_ = 0;
};

}  // namespace backdrive::hal::can
