#pragma once
// Fault bits, named beside their bits (as libfranka names its error flags):
// one table that the safety supervisor raises, the loop logs (BD_EVENT code,
// BD_STATE fault_bits), the tools print (`fault_names` in --json) and
// docs/safety.md lists. Adding a fault means adding a row here.

#include <array>
#include <cstddef>
#include <cstdint>

namespace backdrive {

enum FaultBits : std::uint32_t {
  kFaultNone = 0,
  kFaultNaN = 1u << 0,
  kFaultSensorRange = 1u << 1,
  kFaultEncoderFrozen = 1u << 2,
  kFaultForceSaturated = 1u << 3,
  kFaultTorqueLimit = 1u << 4,
  kFaultForceLimit = 1u << 5,
  kFaultVelocityLimit = 1u << 6,
  kFaultWorkspace = 1u << 7,
  kFaultStaleData = 1u << 8,
  kFaultMissedTicks = 1u << 9,
  kFaultEstop = 1u << 10,
  kFaultDevice = 1u << 11,
  kFaultOverrun = 1u << 12,
  kFaultIkFailed = 1u << 13,
  kFaultOperatorStop = 1u << 14,
};

struct FaultDescription {
  std::uint32_t bit;
  const char* name;       // stable identifier (tools' JSON, logs)
  const char* condition;  // what raises it (docs/safety.md)
};

inline constexpr std::array<FaultDescription, 15> kFaultTable{{
    {kFaultNaN, "nan", "NaN or Inf in the state, the raw readings, the reference or the law's torque"},
    {kFaultSensorRange, "sensor_range", "joint position beyond its range plus margin, or |F_e| beyond the sensor's range"},
    {kFaultEncoderFrozen, "encoder_frozen", "raw encoder reading unchanged while the force or the drive's velocity says it moves"},
    {kFaultForceSaturated, "force_saturated", "a raw F/T component at the sensor's clip level"},
    {kFaultTorqueLimit, "torque_limit", "the law asks for more than the actuator torque limit"},
    {kFaultForceLimit, "force_limit", "the law's endpoint force (gravity compensation excluded) beyond force_limit_N"},
    {kFaultVelocityLimit, "velocity_limit", "joint or handle speed beyond its limit"},
    {kFaultWorkspace, "workspace", "the handle deeper than workspace_fault_depth beyond the workspace box"},
    {kFaultStaleData, "stale_data", "the device timestamp did not advance for max_stale_ticks reads"},
    {kFaultMissedTicks, "missed_ticks", "max_missed_ticks or more schedule slots passed without a tick (a stall)"},
    {kFaultEstop, "estop", "the e-stop is pressed"},
    {kFaultDevice, "device", "the device's read() did not return kOk"},
    {kFaultOverrun, "overrun", "loop.max_consecutive_overruns ticks in a row ended after their deadline"},
    {kFaultIkFailed, "ik_failed", "the law could not map its reference to joint space (inverse kinematics failed)"},
    {kFaultOperatorStop, "operator_stop", "an operator's stop from the command channel (TickTiming::operator_stop)"},
}};

/// The name of one bit ("unknown" for a bit not in the table).
constexpr const char* fault_name(std::uint32_t bit) noexcept {
  for (const auto& f : kFaultTable) {
    if (f.bit == bit) return f.name;
  }
  return "unknown";
}

/// Every bit of the table, or-ed.
constexpr std::uint32_t all_fault_bits() noexcept {
  std::uint32_t b = 0;
  for (const auto& f : kFaultTable) b |= f.bit;
  return b;
}

/// The names of the set bits, comma-separated, into `buf` (always NUL-terminated,
/// truncated if short). Returns the length written. noexcept, no allocation.
inline std::size_t format_fault_names(std::uint32_t bits, char* buf, std::size_t size) noexcept {
  if (size == 0) return 0;
  std::size_t n = 0;
  for (const auto& f : kFaultTable) {
    if ((bits & f.bit) == 0U) continue;
    if (n > 0 && n + 1 < size) buf[n++] = ',';
    for (const char* c = f.name; *c != '\0' && n + 1 < size; ++c) buf[n++] = *c;
  }
  buf[n] = '\0';
  return n;
}

}  // namespace backdrive
