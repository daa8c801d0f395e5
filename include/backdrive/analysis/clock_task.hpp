#pragma once
// The rehabilitation clock task of 004 (Fig. 5, section IV): P1 is the centre,
// P2..P9 are eight targets on a circle around it, 45° apart. Tables I-IV of 004
// report the ellipsoid metrics at these nine points.
//
// Geometry convention (world frame, z up, angles counterclockwise from +x):
// P2 lies in direction `p2_direction` from the centre; P3..P9 follow in `order`
// (clockwise = decreasing angle seen from above).

#include "backdrive/types.hpp"

#include <array>
#include <numbers>
#include <string>

namespace backdrive::analysis {

enum class ClockOrder { kClockwise, kCounterclockwise };

struct ClockTask {
  Vector2 centre = Vector2::Zero();  ///< P1 [m]
  double radius = 0.14;              ///< distance of P2..P9 from P1 [m]
  double p2_direction = -std::numbers::pi / 2.0;  ///< direction from P1 to P2 [rad]
  ClockOrder order = ClockOrder::kClockwise;
};

inline constexpr int kClockPoints = 9;

/// Positions of P1..P9 (index 0 is P1).
inline std::array<Vector2, kClockPoints> clock_points(const ClockTask& task) noexcept {
  std::array<Vector2, kClockPoints> p{};
  p[0] = task.centre;
  const double step = (task.order == ClockOrder::kClockwise ? -1.0 : 1.0) * std::numbers::pi / 4.0;
  for (int k = 0; k < 8; ++k) {
    const double a = task.p2_direction + step * k;
    p[static_cast<std::size_t>(k + 1)] = task.centre + task.radius * Vector2(std::cos(a), std::sin(a));
  }
  return p;
}

/// "P1".."P9".
inline std::string clock_point_name(int index) {
  std::string name(1, 'P');
  name.append(std::to_string(index + 1));
  return name;
}

}  // namespace backdrive::analysis
