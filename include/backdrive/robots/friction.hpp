#pragma once
// Joint friction: Coulomb + viscous, smooth through zero velocity, with an
// optional position-dependent Coulomb level (000 eq. (4): F_f(z, ż) depends on
// position and velocity). Fixed capacity, so evaluating it allocates nothing.
//
//   f(q, q̇) = F_c(q) · tanh(q̇ / v_s) + b · q̇
//
// F_c(q) is `coulomb` when no profile is given, else the piecewise-linear
// interpolation of (profile_position[k], profile_coulomb[k]), held constant
// beyond the first and last points. tanh makes f smooth (C∞) through q̇ = 0
// and q̇·f(q, q̇) ≥ 0 for F_c, b ≥ 0: the friction only ever dissipates.

#include <array>
#include <cmath>

namespace backdrive::robots {

/// tanh(x) for the smooth friction laws (the model's Coulomb term here, the
/// simulated plants' extra Coulomb and Stribeck terms). Exactly ±1 beyond
/// |x| = 19.1, where tanh rounds to ±1 in double anyway; below, one exp:
/// tanh|x| = (1 − e^(−2|x|)) / (1 + e^(−2|x|)), within 3e-16 of std::tanh
/// (absolute; tests/unit/test_friction_model.cpp) at less than half its cost (glibc's
/// tanh goes through expm1). Odd, |result| <= 1, NaN in gives NaN out, so
/// the friction it shapes keeps q̇·f >= 0. The plant calls it four times per
/// RK4 stage (docs/performance.md).
inline double friction_tanh(double x) noexcept {
  const double a = std::fabs(x);
  if (a > 19.1) return std::copysign(1.0, x);
  const double e = std::exp(-2.0 * a);
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

struct JointFriction {
  static constexpr int kMaxProfilePoints = 16;

  double coulomb = 0.0;              // N·m or N (used when profile_size == 0)
  double viscous = 0.0;              // N·m·s/rad or N·s/m
  double smoothing_velocity = 1e-3;  // v_s in rad/s or m/s, > 0
  int profile_size = 0;              // 0 or 2..kMaxProfilePoints
  std::array<double, kMaxProfilePoints> profile_position{};  // strictly increasing
  std::array<double, kMaxProfilePoints> profile_coulomb{};   // ≥ 0

  /// Coulomb level at position q.
  double coulomb_at(double q) const noexcept {
    if (profile_size < 2) return coulomb;
    if (q <= profile_position[0]) return profile_coulomb[0];
    const int last = profile_size - 1;
    if (q >= profile_position[static_cast<std::size_t>(last)]) {
      return profile_coulomb[static_cast<std::size_t>(last)];
    }
    for (int k = 1; k <= last; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (q <= profile_position[i]) {
        const double q0 = profile_position[i - 1];
        const double s = (q - q0) / (profile_position[i] - q0);
        return profile_coulomb[i - 1] + s * (profile_coulomb[i] - profile_coulomb[i - 1]);
      }
    }
    return profile_coulomb[static_cast<std::size_t>(last)];
  }

  /// Friction force/torque opposing the motion at (q, q̇).
  double force(double q, double qd) const noexcept {
    const double c = coulomb_at(q);
    return (c != 0.0 ? c * friction_tanh(qd / smoothing_velocity) : 0.0) + viscous * qd;  // no tanh for none
  }
};

}  // namespace backdrive::robots
