#pragma once
// The screw-driven vertical module of MIT-MANUS (000 eq. (4)).
//
// One rotary motor turns a Rollnut screw; the nut (and the handle with it)
// translates `lead` metres per motor turn. The joint coordinate is the motor
// angle q [rad], the actuator effort the motor torque τ [N·m]; the task
// coordinate is the handle height z [m]:
//
//   z = z_offset + r·q,   r = lead / 2π                 (J = r, J̇ = 0)
//
// 000 eq. (4), M z̈ + F_f(z, ż) + m g = F_a + F_e, reads in joint space
//   B q̈ + f(q, q̇) + g(q) = τ + r·F_e   with
//   B    = I_rotor + m_moving·r²     (apparent inertia at the nut M = B / r²)
//   f    = r·F_f(z, ż)               (F_f: Coulomb + viscous at the nut, z-dependent)
//   g(q) = r·m_moving·g₀             (gravity pulls along −z)
// C = 0: the model is configuration-independent.

#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/model.hpp"

#include <algorithm>
#include <numbers>

namespace backdrive::robots {

struct ScrewModule {
  static constexpr int kDof = 1;
  static constexpr int kTaskDim = 1;

  double lead = 0.019;             // m of nut travel per motor turn (000: 19 mm)
  double z_offset = 0.0;           // m, handle height at q = 0
  double moving_mass = 0.0;        // kg, what gravity pulls on (nut, carriage, handle)
  double rotor_inertia = 0.0;      // kg·m², motor rotor + screw about the motor axis
  double gravity_accel = 9.80665;  // m/s², along −z

  JointFriction nut_friction{};               // at the nut: N, N·s/m, profile over z [m]
  ActuatorLimits<1> limits{};                 // motor: N·m, rad, rad/s (q range = travel / r)
  Vector1 torque_constant = Vector1::Zero();  // N·m/A (0: not given)
  Vector1 workspace_min = Vector1::Zero();    // m, bottom of travel
  Vector1 workspace_max = Vector1::Constant(0.36);  // m, top of travel (000: 36 cm)

  /// Transmission ratio r = dz/dq [m/rad].
  double ratio() const noexcept { return lead / (2.0 * std::numbers::pi); }
  /// Inertia felt at the nut, M of 000 eq. (4) [kg].
  double apparent_mass() const noexcept {
    return moving_mass + rotor_inertia / (ratio() * ratio());
  }
};

inline Vector1 forward_kinematics(const ScrewModule& m, const Vector1& q) noexcept {
  return Vector1(m.z_offset + m.ratio() * q[0]);
}

/// q for the height x; not ok (q clamped to the travel) outside the travel.
inline IkResult<1> inverse_kinematics(const ScrewModule& m, const Vector1& x) noexcept {
  IkResult<1> r;
  const double z = std::clamp(x[0], m.workspace_min[0], m.workspace_max[0]);
  r.q[0] = (z - m.z_offset) / m.ratio();
  r.ok = z == x[0];
  return r;
}

inline Matrix1 jacobian(const ScrewModule& m, const Vector1&) noexcept {
  return Matrix1(m.ratio());
}
inline Matrix1 jacobian_dot(const ScrewModule&, const Vector1&, const Vector1&) noexcept {
  return Matrix1::Zero();
}
inline Matrix1 mass_matrix(const ScrewModule& m, const Vector1&) noexcept {
  return Matrix1(m.rotor_inertia + m.moving_mass * m.ratio() * m.ratio());
}
inline Matrix1 coriolis_matrix(const ScrewModule&, const Vector1&, const Vector1&) noexcept {
  return Matrix1::Zero();
}
inline Vector1 coriolis(const ScrewModule&, const Vector1&, const Vector1&) noexcept {
  return Vector1::Zero();
}
inline Vector1 gravity(const ScrewModule& m, const Vector1&) noexcept {
  return Vector1(m.ratio() * m.moving_mass * m.gravity_accel);
}
inline double potential_energy(const ScrewModule& m, const Vector1& q) noexcept {
  return m.moving_mass * m.gravity_accel * forward_kinematics(m, q)[0];
}
/// r·F_f(z, ż): the nut friction of 000 eq. (4) reflected to the motor.
inline Vector1 friction(const ScrewModule& m, const Vector1& q, const Vector1& qd) noexcept {
  const double r = m.ratio();
  return Vector1(r * m.nut_friction.force(forward_kinematics(m, q)[0], r * qd[0]));
}
inline SingularityInfo singularity(const ScrewModule& m, const Vector1&) noexcept {
  return {false, m.ratio()};
}

}  // namespace backdrive::robots
