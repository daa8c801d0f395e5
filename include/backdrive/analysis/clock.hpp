#pragma once
// The clock task (004 Fig. 5, section IV; 000 section III): one definition for
// the task stage that runs it (runtime::ClockTask), the ellipsoid tables
// (backdrive-ellipses, 004 Tables I-IV), the identification (backdrive-sysid)
// and the MANUS experiments. One yaml section holds it, `task: clock:`
// (docs/robots/robot_files.md).
//
// Points are numbered one way everywhere: P1 is the centre, P2 .. P(N+1) the N
// targets on a circle of `radius` around it; P2 lies in direction
// `p2_direction` from the centre (world frame, angle from +x counterclockwise,
// z up), P3 .. follow in `order` (clockwise = decreasing angle seen from
// above), 360°/N apart. Index i (0-based) is point P(i+1).
//
// On a handle with three task axes (MIT-MANUS with the vertical module) the
// circle lies in the horizontal plane at the centre's height; on a one-axis
// handle (the vertical module) a target is the centre plus the projection of
// its offset on the P2 direction, r·cos(angle − p2_direction).

#include "backdrive/types.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <string>

namespace backdrive::analysis {

enum class ClockOrder { kClockwise, kCounterclockwise };

inline constexpr int kMaxClockTargets = 64;

struct ClockSpec {
  // Geometry.
  Vector3 centre = Vector3::Zero();   // P1 [m, world]: x, y (, z); the first centre_size entries are given
  int centre_size = 0;                // 0: not given (the task takes the handle's start position)
  double radius = 0.14;               // m
  int targets = 8;
  double p2_direction = -std::numbers::pi / 2.0;  // rad, from P1 to P2
  ClockOrder order = ClockOrder::kClockwise;
  // Timing of the exercise (the task stage).
  double move_time_s = 1.5;   // minimum-jerk movement time t_m
  double dwell_time_s = 1.0;  // rest at each target and at the centre, after a move ends
  // The game (000 section III): how a move starts and ends.
  double hit_radius_m = 0.01;             // the hand within this of the target: reached
  // The reference (the channel's back wall) waits at the move's start until the
  // hand's speed along the target axis exceeds this fraction of the minimum-jerk
  // peak speed 1.875·l_m/t_m (IMT: 0.4), or initiation_timeout_s passes.
  // 0: no wait (the reference starts when the move is presented).
  double initiation_speed_fraction = 0.0;
  double initiation_timeout_s = 2.0;      // s; then the wall starts anyway (a "timeout" event)
  // After the reference arrives, wait up to this long for the hand to reach the
  // target before the rest begins (a "timeout" event when it does not).
  // 0: the move ends when the reference arrives.
  double reach_timeout_s = 0.0;
};

/// Direction [rad] from P1 to target point `index` (1 .. targets).
inline double clock_angle(const ClockSpec& c, int index) noexcept {
  const double step = (c.order == ClockOrder::kClockwise ? -1.0 : 1.0) * 2.0 * std::numbers::pi /
                      static_cast<double>(c.targets > 0 ? c.targets : 1);
  return c.p2_direction + step * static_cast<double>(index - 1);
}

/// Point `index` (0: P1, the centre; 1..targets: P2..) for a handle with N task
/// axes, around `centre` (the spec's, or the handle's start).
template <int N>
Vector<N> clock_point(const ClockSpec& c, const Vector<N>& centre, int index) noexcept {
  Vector<N> p = centre;
  if (index <= 0) return p;
  const double a = clock_angle(c, index);
  if constexpr (N == 1) {
    p[0] += c.radius * std::cos(a - c.p2_direction);
  } else {
    p[0] += c.radius * std::cos(a);
    p[1] += c.radius * std::sin(a);
  }
  return p;
}

/// The spec's own centre for an N-axis handle (entries not given are zero).
template <int N>
Vector<N> clock_centre(const ClockSpec& c) noexcept {
  Vector<N> p = Vector<N>::Zero();
  for (int i = 0; i < N && i < 3; ++i) p[i] = c.centre[i];
  return p;
}

inline constexpr int kClockPoints = 9;

/// P1..P9 of the 8-target planar clock of 004's tables (index 0 is P1).
inline std::array<Vector2, kClockPoints> clock_points(const ClockSpec& c) noexcept {
  std::array<Vector2, kClockPoints> p{};
  const Vector2 centre = clock_centre<2>(c);
  for (int i = 0; i < kClockPoints; ++i) p[static_cast<std::size_t>(i)] = clock_point<2>(c, centre, i);
  return p;
}

/// "P1".."P9" for index 0..8.
inline std::string clock_point_name(int index) {
  std::string name(1, 'P');
  name.append(std::to_string(index + 1));
  return name;
}

}  // namespace backdrive::analysis
