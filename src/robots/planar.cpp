// Planar geometry shared by the planar models (include/backdrive/robots/planar.hpp).
// Compiled once into libbackdrive rather than inline in every translation unit
// that includes the header (compile time: docs/architecture.md, "Compiled once").

#include "backdrive/robots/planar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace backdrive::robots {
namespace planar {

double wrap_near(double angle, double centre) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double d = std::remainder(angle - centre, kTwoPi);  // in [−π, π]
  if (d <= -std::numbers::pi) d += kTwoPi;
  return centre + d;
}

CircleIntersection intersect_circles(const Vector2& a, double ra, const Vector2& b,
                                     double rb, int side) noexcept {
  CircleIntersection out;
  const Vector2 ab = b - a;
  const double d = ab.norm();
  if (!(d > 1e-12)) {  // coincident centres: no unique intersection
    out.point = a + Vector2(ra, 0.0);
    out.ok = false;
    return out;
  }
  const Vector2 u = ab / d;
  const double along = (ra * ra - rb * rb + d * d) / (2.0 * d);
  const double h2 = ra * ra - along * along;
  out.ok = h2 >= 0.0;
  const double h = out.ok ? std::sqrt(h2) : 0.0;
  const double along_clamped = out.ok ? along : std::clamp(along, -ra, ra);
  out.point = a + along_clamped * u + (side >= 0 ? 1.0 : -1.0) * h * perp(u);
  return out;
}

}  // namespace planar
}  // namespace backdrive::robots
