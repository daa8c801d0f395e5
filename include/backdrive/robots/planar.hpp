#pragma once
// Planar geometry shared by the planar models: unit vectors, the 90° rotation,
// circle intersection with an explicit branch, rigid-body inertia in the plane.
// The one-liners stay inline; wrap_near and intersect_circles are defined in
// src/robots/planar.cpp (libbackdrive).

#include "backdrive/types.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace backdrive::robots {

/// A rigid body moving in the plane: mass, centre of mass in the body's own
/// frame, and its moment of inertia about the z axis through the centre of mass.
struct PlanarBody {
  double mass = 0.0;              // kg
  Vector2 com = Vector2::Zero();  // m, body frame
  double inertia_com = 0.0;       // kg·m², about z through the com

  /// Moment of inertia about the body frame's origin (parallel-axis theorem).
  double inertia_origin() const noexcept { return inertia_com + mass * com.squaredNorm(); }
};

namespace planar {

inline Vector2 unit(double angle) noexcept { return {std::cos(angle), std::sin(angle)}; }

/// v rotated by +90°: S·v with S = [0 −1; 1 0]. d/dθ unit(θ) = perp(unit(θ)).
inline Vector2 perp(const Vector2& v) noexcept { return {-v.y(), v.x()}; }

inline double angle_of(const Vector2& v) noexcept { return std::atan2(v.y(), v.x()); }

inline double cross(const Vector2& a, const Vector2& b) noexcept {
  return a.x() * b.y() - a.y() * b.x();
}

inline Vector2 rotate(double angle, const Vector2& v) noexcept {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

/// Wrap an angle into (centre − π, centre + π].
double wrap_near(double angle, double centre) noexcept;

struct CircleIntersection {
  Vector2 point = Vector2::Zero();
  bool ok = false;  // false: the circles do not meet (point is then the nearest compromise)
};

/// The point X with |X − a| = ra and |X − b| = rb on the side `side` (+1: left of
/// the directed line a→b, −1: right). When the circles do not meet the height is
/// clamped to zero (X on the line a–b): finite, flagged not ok.
CircleIntersection intersect_circles(const Vector2& a, double ra, const Vector2& b,
                                     double rb, int side) noexcept;

}  // namespace planar
}  // namespace backdrive::robots
