#pragma once
// The CAN bus interface of the hardware path (issue 11) and its in-process
// loopback implementation, on Linux's own frame type.
//
// Frames are `struct can_frame` of <linux/can.h> (the kernel's CAN_RAW frame:
// can_id with the CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG bits, len, 8
// data bytes), so the SocketCAN bus hands the kernel's frames through as they
// are. A CanBus sends and receives without blocking: a full transmit queue is
// counted and reported (the kernel's ENOBUFS), never waited on, and an empty
// receive queue is `kEmpty`, so a tick never stalls on the bus.
//
// LoopbackBus is the bus of the unit tests: endpoints on one in-process bus,
// each seeing every frame the others send (as on a wire, not its own), in
// order, with a fixed-capacity receive queue per endpoint. It allocates only
// when built (connect()), never in send or receive, and takes no lock: it is
// for one thread (a test that steps master and slaves in turn).

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

namespace backdrive::hal::can {

using Frame = ::can_frame;

/// A data frame with an 11-bit identifier and up to 8 bytes (more are cut; an id above 0x7FF is masked).
inline Frame make_frame(std::uint32_t id11, const std::uint8_t* data, std::size_t len) noexcept {
  Frame f{};
  f.can_id = id11 & CAN_SFF_MASK;
  f.len = static_cast<std::uint8_t>(len > CAN_MAX_DLEN ? CAN_MAX_DLEN : len);
  if (data != nullptr && f.len > 0) std::memcpy(f.data, data, f.len);
  return f;
}

/// The 11-bit identifier of a standard data frame; -1 for an extended, remote or error frame.
inline int standard_id(const Frame& f) noexcept {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0U) return -1;
  return static_cast<int>(f.can_id & CAN_SFF_MASK);
}

enum class BusStatus : std::uint8_t {
  kOk = 0,
  kEmpty,      // receive: nothing waiting
  kQueueFull,  // send: the transmit queue is full (ENOBUFS); the frame was not sent (counted)
  kError,      // the bus failed (bus-off, the interface went down): a fault for the loop
};

struct BusCounters {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t tx_dropped = 0;  // sends refused with kQueueFull
  std::uint64_t rx_dropped = 0;  // frames lost because a receive queue was full
  std::uint64_t error_frames = 0;
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual BusStatus send(const Frame& frame) noexcept = 0;
  /// The next frame received, or kEmpty; never blocks.
  virtual BusStatus receive(Frame& frame) noexcept = 0;
  virtual const BusCounters& counters() const noexcept = 0;
};

/// An in-process bus joining endpoints; each endpoint is a CanBus.
class LoopbackBus {
 public:
  class Endpoint;

  /// `queue_capacity`: frames each endpoint's receive queue holds before it drops (and counts) more.
  explicit LoopbackBus(std::size_t queue_capacity = 256) : capacity_(queue_capacity) {
    if (capacity_ == 0) throw std::invalid_argument("LoopbackBus: a receive queue needs room for one frame");
  }
  LoopbackBus(const LoopbackBus&) = delete;
  LoopbackBus& operator=(const LoopbackBus&) = delete;

  /// A new endpoint on the bus (outside the loop: it allocates). It lives as long as the bus.
  Endpoint& connect() {
    endpoints_.push_back(std::unique_ptr<Endpoint>(new Endpoint(*this, capacity_)));
    return *endpoints_.back();
  }

  class Endpoint final : public CanBus {
   public:
    BusStatus send(const Frame& frame) noexcept override {
      if (tx_budget_ == 0) {  // a full transmit queue (tests set a budget)
        ++counters_.tx_dropped;
        return BusStatus::kQueueFull;
      }
      if (tx_budget_ > 0) --tx_budget_;
      ++counters_.sent;
      for (auto& e : bus_.endpoints_) {
        if (e.get() != this) e->deliver(frame);
      }
      return BusStatus::kOk;
    }
    BusStatus receive(Frame& frame) noexcept override {
      if (count_ == 0) return BusStatus::kEmpty;
      frame = queue_[head_];
      head_ = (head_ + 1) % queue_.size();
      --count_;
      ++counters_.received;
      if ((frame.can_id & CAN_ERR_FLAG) != 0U) ++counters_.error_frames;
      return BusStatus::kOk;
    }
    const BusCounters& counters() const noexcept override { return counters_; }
    /// Frames waiting to be received.
    std::size_t pending() const noexcept { return count_; }
    /// The next `frames` sends succeed, then the transmit queue is full (−1: unlimited).
    void set_tx_budget(long frames) noexcept { tx_budget_ = frames; }

   private:
    friend class LoopbackBus;
    Endpoint(LoopbackBus& bus, std::size_t capacity) : bus_(bus), queue_(capacity) {}
    void deliver(const Frame& f) noexcept {
      if (count_ == queue_.size()) {
        ++counters_.rx_dropped;
        return;
      }
      queue_[(head_ + count_) % queue_.size()] = f;
      ++count_;
    }
    LoopbackBus& bus_;
    std::vector<Frame> queue_;
    std::size_t head_ = 0, count_ = 0;
    long tx_budget_ = -1;
    BusCounters counters_;
  };

 private:
  std::size_t capacity_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
};

}  // namespace backdrive::hal::can
