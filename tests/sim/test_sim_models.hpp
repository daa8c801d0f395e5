#pragma once
// Small robot models that satisfy the RobotModel concept, for the sim tests:
// a 1-DOF vertical slider (mass, gravity, friction) and a 2-DOF planar RR arm
// with point masses (configuration-dependent inertia, Coriolis, optional gravity).

#include "backdrive/robots/model.hpp"

#include <cmath>

namespace simtest {

using backdrive::ActuatorLimits;
using backdrive::IkResult;
using backdrive::Matrix;
using backdrive::SingularityInfo;
using backdrive::Vector;

/// A mass m on a vertical prismatic joint: x = q (up), B = m, g = m·g0.
struct Slider {
  static constexpr int kDof = 1;
  static constexpr int kTaskDim = 1;
  double mass = 2.0;
  double g0 = 9.81;
  double viscous = 0.5;
  double coulomb = 1.0;
  double v_smooth = 1e-3;
  ActuatorLimits<1> limits = [] {
    ActuatorLimits<1> l;
    l.tau_continuous << 50.0;
    l.tau_peak << 100.0;
    return l;
  }();
};
inline Vector<1> forward_kinematics(const Slider&, const Vector<1>& q) noexcept { return q; }
inline IkResult<1> inverse_kinematics(const Slider&, const Vector<1>& x) noexcept { return {x, true}; }
inline Matrix<1, 1> jacobian(const Slider&, const Vector<1>&) noexcept { return Matrix<1, 1>::Identity(); }
inline Matrix<1, 1> jacobian_dot(const Slider&, const Vector<1>&, const Vector<1>&) noexcept {
  return Matrix<1, 1>::Zero();
}
inline Matrix<1> mass_matrix(const Slider& m, const Vector<1>&) noexcept { return Matrix<1>::Constant(m.mass); }
inline Matrix<1> coriolis_matrix(const Slider&, const Vector<1>&, const Vector<1>&) noexcept {
  return Matrix<1>::Zero();
}
inline Vector<1> coriolis(const Slider&, const Vector<1>&, const Vector<1>&) noexcept { return Vector<1>::Zero(); }
inline Vector<1> gravity(const Slider& m, const Vector<1>&) noexcept { return Vector<1>::Constant(m.mass * m.g0); }
inline Vector<1> friction(const Slider& m, const Vector<1>&, const Vector<1>& qd) noexcept {
  return Vector<1>::Constant(m.viscous * qd(0) + m.coulomb * std::tanh(qd(0) / m.v_smooth));
}
inline double potential_energy(const Slider& m, const Vector<1>& q) noexcept { return m.mass * m.g0 * q(0); }
inline SingularityInfo singularity(const Slider&, const Vector<1>&) noexcept { return {false, 1.0}; }

/// Planar RR arm, point masses m1, m2 at the ends of links l1, l2; gravity g0
/// along −y (g0 = 0: horizontal plane). Handle = end of link 2.
struct TwoLink {
  static constexpr int kDof = 2;
  static constexpr int kTaskDim = 2;
  double l1 = 0.4, l2 = 0.4, m1 = 1.5, m2 = 1.0;
  double g0 = 0.0;
  double viscous = 0.1;
  ActuatorLimits<2> limits = [] {
    ActuatorLimits<2> l;
    l.tau_continuous << 10.0, 10.0;
    l.tau_peak << 20.0, 20.0;
    return l;
  }();
};
inline Vector<2> forward_kinematics(const TwoLink& m, const Vector<2>& q) noexcept {
  return {m.l1 * std::cos(q(0)) + m.l2 * std::cos(q(0) + q(1)), m.l1 * std::sin(q(0)) + m.l2 * std::sin(q(0) + q(1))};
}
inline Matrix<2, 2> jacobian(const TwoLink& m, const Vector<2>& q) noexcept {
  const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
  Matrix<2, 2> j;
  j << -m.l1 * s1 - m.l2 * s12, -m.l2 * s12, m.l1 * c1 + m.l2 * c12, m.l2 * c12;
  return j;
}
inline Matrix<2, 2> jacobian_dot(const TwoLink& m, const Vector<2>& q, const Vector<2>& qd) noexcept {
  const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
  const double w1 = qd(0), w12 = qd(0) + qd(1);
  Matrix<2, 2> j;
  j << -m.l1 * c1 * w1 - m.l2 * c12 * w12, -m.l2 * c12 * w12, -m.l1 * s1 * w1 - m.l2 * s12 * w12, -m.l2 * s12 * w12;
  return j;
}
inline IkResult<2> inverse_kinematics(const TwoLink& m, const Vector<2>& x) noexcept {
  IkResult<2> r;
  const double c2 = (x.squaredNorm() - m.l1 * m.l1 - m.l2 * m.l2) / (2.0 * m.l1 * m.l2);
  if (c2 <= -1.0 || c2 >= 1.0) return r;
  const double q2 = std::acos(c2);  // elbow on the positive side
  const double q1 = std::atan2(x(1), x(0)) - std::atan2(m.l2 * std::sin(q2), m.l1 + m.l2 * std::cos(q2));
  r.q << q1, q2;
  r.ok = true;
  return r;
}
inline Matrix<2> mass_matrix(const TwoLink& m, const Vector<2>& q) noexcept {
  const double c2 = std::cos(q(1));
  const double b11 = (m.m1 + m.m2) * m.l1 * m.l1 + m.m2 * m.l2 * m.l2 + 2.0 * m.m2 * m.l1 * m.l2 * c2;
  const double b12 = m.m2 * m.l2 * m.l2 + m.m2 * m.l1 * m.l2 * c2;
  const double b22 = m.m2 * m.l2 * m.l2;
  Matrix<2> b;
  b << b11, b12, b12, b22;
  return b;
}
inline Matrix<2> coriolis_matrix(const TwoLink& m, const Vector<2>& q, const Vector<2>& qd) noexcept {
  const double h = m.m2 * m.l1 * m.l2 * std::sin(q(1));
  Matrix<2> c;
  c << -h * qd(1), -h * (qd(0) + qd(1)), h * qd(0), 0.0;
  return c;
}
inline Vector<2> coriolis(const TwoLink& m, const Vector<2>& q, const Vector<2>& qd) noexcept {
  return coriolis_matrix(m, q, qd) * qd;
}
inline Vector<2> gravity(const TwoLink& m, const Vector<2>& q) noexcept {
  const double c1 = std::cos(q(0)), c12 = std::cos(q(0) + q(1));
  return {(m.m1 + m.m2) * m.g0 * m.l1 * c1 + m.m2 * m.g0 * m.l2 * c12, m.m2 * m.g0 * m.l2 * c12};
}
inline Vector<2> friction(const TwoLink& m, const Vector<2>&, const Vector<2>& qd) noexcept { return m.viscous * qd; }
inline double potential_energy(const TwoLink& m, const Vector<2>& q) noexcept {
  return (m.m1 + m.m2) * m.g0 * m.l1 * std::sin(q(0)) + m.m2 * m.g0 * m.l2 * std::sin(q(0) + q(1));
}
inline SingularityInfo singularity(const TwoLink& m, const Vector<2>& q) noexcept {
  const double d = std::abs(m.l1 * m.l2 * std::sin(q(1)));
  return {d < 1e-3, d};
}

static_assert(backdrive::RobotModel<Slider>);
static_assert(backdrive::RobotModel<TwoLink>);

}  // namespace simtest

namespace simtest {

/// TwoLink with the optional combined dynamics_terms() fast path of the plant.
struct TwoLinkFast : TwoLink {};
struct TwoLinkTerms {
  Matrix<2> mass_matrix;
  Vector<2> coriolis;
  Vector<2> gravity;
  Matrix<2, 2> jacobian;
  Vector<2> position;
};
inline TwoLinkTerms dynamics_terms(const TwoLinkFast& m, const Vector<2>& q, const Vector<2>& qd) noexcept {
  const TwoLink& b = m;
  return {mass_matrix(b, q), coriolis(b, q, qd), gravity(b, q), jacobian(b, q), forward_kinematics(b, q)};
}
static_assert(backdrive::RobotModel<TwoLinkFast>);

}  // namespace simtest
