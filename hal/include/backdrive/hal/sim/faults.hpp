#pragma once
// Scripted fault injection for the simulated device. Each event is active on
// the samples whose time t (device time of the measurement, s since configure)
// satisfies t_start <= t < t_end; an event with t_end <= t_start is a one-tick
// event: it is active on exactly one sample, the first with t >= t_start.
//
// What each kind does (see SimDevice::read and docs/sim.md):
//   encoder_dropout  joint position (and velocity) of `joint` (-1: all) reads
//                    stale: frozen at the last reading before the dropout
//   encoder_stuck    joint position of `joint` (-1: all) reads `value`
//   force_spike      `value` N is added to force axis `joint` (-1: all), sensor frame
//   force_nan        force axis `joint` (-1: all) reads NaN
//   position_nan     joint position `joint` (-1: all) reads NaN
//   missed_tick      the exchange of that tick is lost: read() returns the
//                    previous measurement unchanged (same device_time_ns) and
//                    the next write() is dropped (the previous torque is held);
//                    the following read's device_time_ns has advanced by two
//                    periods, so a watchdog sees a 0 step then a 2-period step
//   estop            the e-stop is pressed: the amplifiers are cut (zero motor
//                    torque, at once), estop_pressed reads true and read()
//                    returns Status::kDeactivate

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace backdrive::hal::sim {

enum class FaultKind : std::uint8_t {
  kEncoderDropout,
  kEncoderStuck,
  kForceSpike,
  kForceNaN,
  kPositionNaN,
  kMissedTick,
  kEstop,
};

struct FaultEvent {
  double t_start = 0.0;  // s
  double t_end = 0.0;    // s; <= t_start: one tick
  FaultKind kind = FaultKind::kEncoderDropout;
  int joint = -1;        // joint or force axis; -1 = all
  double value = 0.0;    // stuck value [rad or m] or spike [N]
};

inline constexpr const char* fault_kind_name(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kEncoderDropout: return "encoder_dropout";
    case FaultKind::kEncoderStuck: return "encoder_stuck";
    case FaultKind::kForceSpike: return "force_spike";
    case FaultKind::kForceNaN: return "force_nan";
    case FaultKind::kPositionNaN: return "position_nan";
    case FaultKind::kMissedTick: return "missed_tick";
    case FaultKind::kEstop: return "estop";
  }
  return "unknown";
}

inline std::optional<FaultKind> parse_fault_kind(std::string_view name) noexcept {
  for (int i = 0; i <= static_cast<int>(FaultKind::kEstop); ++i) {
    const auto k = static_cast<FaultKind>(i);
    if (name == fault_kind_name(k)) return k;
  }
  return std::nullopt;
}

inline std::string fault_kind_names() {
  std::string s;
  for (int i = 0; i <= static_cast<int>(FaultKind::kEstop); ++i) {
    if (!s.empty()) s += ", ";
    s += fault_kind_name(static_cast<FaultKind>(i));
  }
  return s;
}

}  // namespace backdrive::hal::sim
