#pragma once
// CiA 402 (drives and motion control): the drive's state as its statusword
// (6041h) reports it, and the controlword (6040h) that takes it one step
// toward `operation enabled`, or toward a stop. The master drives the state
// machine by reading the statusword every cycle and sending the command for
// the state it reads (never open-loop: a drive that does not follow stays
// where it is, and the caller's timeout turns that into a bring-up error).
// Pure functions, noexcept. The drive's side of the machine (drive_transition,
// statusword_bits) is here too, for the simulated drive: one table of
// CiA 402-2's transitions for both ends.
//
// Statusword (CiA 402-2 Table 30; x: bits that do not matter):
//   not ready to switch on   xxxx xxxx x0xx 0000   (sw & 0x4F) == 0x00
//   switch on disabled       xxxx xxxx x1xx 0000   (sw & 0x4F) == 0x40
//   ready to switch on       xxxx xxxx x01x 0001   (sw & 0x6F) == 0x21
//   switched on              xxxx xxxx x01x 0011   (sw & 0x6F) == 0x23
//   operation enabled        xxxx xxxx x01x 0111   (sw & 0x6F) == 0x27
//   quick stop active        xxxx xxxx x00x 0111   (sw & 0x6F) == 0x07
//   fault reaction active    xxxx xxxx x0xx 1111   (sw & 0x4F) == 0x0F
//   fault                    xxxx xxxx x0xx 1000   (sw & 0x4F) == 0x08
// Controlword commands (CiA 402-2 Table 28): shutdown 0x06, switch on 0x07,
// enable operation 0x0F, disable voltage 0x00, quick stop 0x02, disable
// operation 0x07, fault reset 0x80 (its rising edge).

#include <cstdint>

namespace backdrive::hal::canopen {

inline constexpr std::uint16_t kControlwordIndex = 0x6040;
inline constexpr std::uint16_t kStatuswordIndex = 0x6041;
inline constexpr std::uint16_t kModesOfOperationIndex = 0x6060;
inline constexpr std::int8_t kCyclicSynchronousTorque = 10;  // 6060h value: CST

enum class DriveState : std::uint8_t {
  kUnknown,  // a statusword that is none of the eight
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

constexpr DriveState drive_state(std::uint16_t sw) noexcept {
  if ((sw & 0x4F) == 0x00) return DriveState::kNotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return DriveState::kSwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return DriveState::kReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return DriveState::kSwitchedOn;
  if ((sw & 0x6F) == 0x27) return DriveState::kOperationEnabled;
  if ((sw & 0x6F) == 0x07) return DriveState::kQuickStopActive;
  if ((sw & 0x4F) == 0x0F) return DriveState::kFaultReactionActive;
  if ((sw & 0x4F) == 0x08) return DriveState::kFault;
  return DriveState::kUnknown;
}

constexpr const char* to_string(DriveState s) noexcept {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return "not ready to switch on";
    case DriveState::kSwitchOnDisabled: return "switch on disabled";
    case DriveState::kReadyToSwitchOn: return "ready to switch on";
    case DriveState::kSwitchedOn: return "switched on";
    case DriveState::kOperationEnabled: return "operation enabled";
    case DriveState::kQuickStopActive: return "quick stop active";
    case DriveState::kFaultReactionActive: return "fault reaction active";
    case DriveState::kFault: return "fault";
    case DriveState::kUnknown: break;
  }
  return "unknown statusword";
}

namespace controlword {
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kFaultReset = 0x0080;
}  // namespace controlword

/// The controlword that moves a drive in state `s` one transition toward operation enabled.
/// `fault_reset_high`: the previous command had bit 7 set. A fault is reset on bit 7's rising
/// edge, so the reset alternates 0x80 with 0x00 until the drive leaves the fault state.
constexpr std::uint16_t command_toward_enabled(DriveState s, bool fault_reset_high) noexcept {
  switch (s) {
    case DriveState::kSwitchOnDisabled: return controlword::kShutdown;       // transition 2
    case DriveState::kReadyToSwitchOn: return controlword::kSwitchOn;        // transition 3
    case DriveState::kSwitchedOn: return controlword::kEnableOperation;      // transition 4
    case DriveState::kOperationEnabled: return controlword::kEnableOperation;  // hold
    case DriveState::kFault: return fault_reset_high ? controlword::kDisableVoltage : controlword::kFaultReset;  // 15
    case DriveState::kQuickStopActive: return controlword::kDisableVoltage;  // transition 12
    case DriveState::kNotReadyToSwitchOn:  // the drive moves on by itself (transition 1)
    case DriveState::kFaultReactionActive:  // ... to fault (transition 14)
    case DriveState::kUnknown: break;
  }
  return controlword::kDisableVoltage;
}

/// The controlword that takes the torque off: disable voltage from any state (transitions 7, 9, 10, 12).
constexpr std::uint16_t command_torque_off() noexcept { return controlword::kDisableVoltage; }

/// The statusword's state bits for state s (bits 0-3, 5, 6; the others zero): what a drive reports.
constexpr std::uint16_t statusword_bits(DriveState s) noexcept {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return 0x0000;
    case DriveState::kSwitchOnDisabled: return 0x0040;
    case DriveState::kReadyToSwitchOn: return 0x0021;
    case DriveState::kSwitchedOn: return 0x0023;
    case DriveState::kOperationEnabled: return 0x0027;
    case DriveState::kQuickStopActive: return 0x0007;
    case DriveState::kFaultReactionActive: return 0x000F;
    case DriveState::kFault: return 0x0008;
    case DriveState::kUnknown: break;
  }
  return 0x0008;
}

/// A drive's next state for controlword cw (CiA 402-2 Figure 8, the drive's side; prev: the
/// controlword before, for the fault reset's rising edge). The automatic transitions (1: not
/// ready → switch on disabled; 14: fault reaction → fault) happen on any call.
constexpr DriveState drive_transition(DriveState s, std::uint16_t cw, std::uint16_t prev) noexcept {
  const bool disable_voltage = (cw & 0x0082) == 0x0000;
  const bool quick_stop = (cw & 0x0086) == 0x0002;
  const bool shutdown = (cw & 0x0087) == 0x0006;
  const bool switch_on = (cw & 0x008F) == 0x0007;
  const bool enable = (cw & 0x008F) == 0x000F;
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return DriveState::kSwitchOnDisabled;               // 1
    case DriveState::kSwitchOnDisabled: return shutdown ? DriveState::kReadyToSwitchOn : s;  // 2
    case DriveState::kReadyToSwitchOn:  // 3, 3 + 4 ("switch on + enable operation"), 7
      return switch_on ? DriveState::kSwitchedOn
             : enable  ? DriveState::kOperationEnabled
             : (disable_voltage || quick_stop) ? DriveState::kSwitchOnDisabled
                                               : s;
    case DriveState::kSwitchedOn:  // 4, 6, 10
      return enable ? DriveState::kOperationEnabled
             : shutdown ? DriveState::kReadyToSwitchOn
             : (disable_voltage || quick_stop) ? DriveState::kSwitchOnDisabled
                                               : s;
    case DriveState::kOperationEnabled:  // 5, 8, 9, 11
      return enable ? s
             : switch_on ? DriveState::kSwitchedOn
             : shutdown ? DriveState::kReadyToSwitchOn
             : quick_stop ? DriveState::kQuickStopActive
             : disable_voltage ? DriveState::kSwitchOnDisabled
                               : s;
    case DriveState::kQuickStopActive: return disable_voltage ? DriveState::kSwitchOnDisabled : s;  // 12
    case DriveState::kFaultReactionActive: return DriveState::kFault;                            // 14
    case DriveState::kFault:  // 15: bit 7's rising edge
      return (cw & 0x80) != 0 && (prev & 0x80) == 0 ? DriveState::kSwitchOnDisabled : s;
    case DriveState::kUnknown: break;
  }
  return s;
}

}  // namespace backdrive::hal::canopen
