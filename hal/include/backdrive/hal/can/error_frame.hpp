#pragma once
// SocketCAN error frames (<linux/can/error.h>) decoded into the bus state the
// loop acts on. The kernel reports a controller's trouble as a frame with
// CAN_ERR_FLAG in can_id, the error classes in the id's low bits and the
// details in data[1..7]; this turns one into plain fields. Header-only,
// noexcept, no allocation: the tick can call it on every frame.

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>

namespace backdrive::hal::can {

/// What one error frame says, class by class.
struct ErrorFrame {
  bool bus_off = false;          // CAN_ERR_BUSOFF: the controller left the bus
  bool error_passive = false;    // CAN_ERR_CRTL_{RX,TX}_PASSIVE: an error counter passed 127
  bool error_warning = false;    // CAN_ERR_CRTL_{RX,TX}_WARNING: an error counter passed 96
  bool back_to_active = false;   // CAN_ERR_CRTL_ACTIVE: back to error active
  bool restarted = false;        // CAN_ERR_RESTARTED: the controller restarted after bus-off
  bool controller_overflow = false;  // CAN_ERR_CRTL_{RX,TX}_OVERFLOW: the controller's buffer overflowed
  bool protocol_violation = false;   // CAN_ERR_PROT: a bit, form or stuff error on the wire
  bool no_ack = false;           // CAN_ERR_ACK: nobody acknowledged a frame (no other node, or a cable)
  bool tx_timeout = false;       // CAN_ERR_TX_TIMEOUT
  bool transceiver = false;      // CAN_ERR_TRX: a transceiver's wiring fault
  bool lost_arbitration = false; // CAN_ERR_LOSTARB
  std::uint8_t tx_error_count = 0;  // data[6] with CAN_ERR_CNT
  std::uint8_t rx_error_count = 0;  // data[7] with CAN_ERR_CNT
  bool counts_valid = false;
};

/// True for an error frame (a frame the kernel made, not one from the wire).
inline bool is_error_frame(const ::can_frame& f) noexcept { return (f.can_id & CAN_ERR_FLAG) != 0U; }

/// The classes and details of an error frame; all false for any other frame.
inline ErrorFrame decode_error_frame(const ::can_frame& f) noexcept {
  ErrorFrame e;
  if (!is_error_frame(f)) return e;
  const std::uint32_t cls = f.can_id & CAN_ERR_MASK;
  // The kernel always sends CAN_ERR_DLC (8) bytes; a shorter frame (not the
  // kernel's) only carries its class bits.
  const bool full = f.len >= CAN_ERR_DLC;
  e.bus_off = (cls & CAN_ERR_BUSOFF) != 0U;
  e.restarted = (cls & CAN_ERR_RESTARTED) != 0U;
  e.protocol_violation = (cls & CAN_ERR_PROT) != 0U;
  e.no_ack = (cls & CAN_ERR_ACK) != 0U;
  e.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0U;
  e.transceiver = (cls & CAN_ERR_TRX) != 0U;
  e.lost_arbitration = (cls & CAN_ERR_LOSTARB) != 0U;
  if ((cls & CAN_ERR_CRTL) != 0U && full) {
    const std::uint8_t c = f.data[1];
    e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0U;
    e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0U;
    e.controller_overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0U;
    e.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0U;
  }
  if ((cls & CAN_ERR_CNT) != 0U && full) {
    e.tx_error_count = f.data[6];
    e.rx_error_count = f.data[7];
    e.counts_valid = true;
  }
  return e;
}

/// The bus's state as error frames leave it: bus-off holds until the
/// controller restarts; error passive until it is back to active (or restarts).
struct BusErrorState {
  bool bus_off = false;
  bool error_passive = false;
  std::uint64_t protocol_violations = 0;
  std::uint64_t no_acks = 0;
  std::uint64_t controller_overflows = 0;

  void apply(const ErrorFrame& e) noexcept {
    if (e.restarted) {
      bus_off = false;
      error_passive = false;
    }
    if (e.back_to_active) error_passive = false;
    if (e.error_warning && !e.error_passive) error_passive = false;  // down from passive to warning
    if (e.bus_off) bus_off = true;
    if (e.error_passive) error_passive = true;
    if (e.protocol_violation) ++protocol_violations;
    if (e.no_ack) ++no_acks;
    if (e.controller_overflow) ++controller_overflows;
  }
};

}  // namespace backdrive::hal::can
