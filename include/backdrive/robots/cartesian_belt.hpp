#pragma once
// CBM-Motus: a Cartesian belt-driven planar robot (004 eq. (1)-(6)).
//
// Two identical modules, each a motor with pulleys of radius R and belts,
// drive the two bars of a double prismatic joint. The joint coordinates are the
// belt displacements d = (d₁, d₂) [m], the actuator efforts the belt forces
// τ = τ_motor / R [N]:
//
//   x = origin + d                                         004 eq. (1)
//   J = I, J̇ = 0                                           004 eq. (2)
//   B = diag(m_l,i + I_m,i / R²), c = 0                    004 eq. (4)-(6)
//   B q̈ + F_v q̇ = τ                                        004 eq. (5)
//
// I_m,i is the rotary inertia on module i's drive shafts (004: I_m1 = I_m + 6 I_p,
// the motor plus six pulleys). Friction is viscous (f_v = 1.53 N·s/m) plus an
// optional smooth Coulomb term. The functions are defined in
// src/robots/cartesian_belt.cpp (libbackdrive).

#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/model.hpp"

#include <array>

namespace backdrive::robots {

struct CartesianBelt {
  static constexpr int kDof = 2;
  static constexpr int kTaskDim = 2;

  Vector2 origin = Vector2::Zero();            // handle position at d = 0, m
  Vector2 translating_mass = Vector2::Zero();  // m_l,i: bars, belts, handle, kg
  Vector2 shaft_inertia = Vector2::Zero();     // I_m,i: motor + pulleys, kg·m²
  double pulley_radius = 0.025;                // R, m (004: 25 mm)
  Vector2 gravity_world = Vector2::Zero();     // in-plane gravity (0: horizontal table)

  std::array<JointFriction, 2> joint_friction{};      // N, N·s/m
  ActuatorLimits<2> limits{};                         // belt forces N, positions m, m/s
  Vector2 motor_rated_torque = Vector2::Zero();       // N·m (004: 2)
  Vector2 motor_peak_torque = Vector2::Zero();        // N·m (004: 5)
  Vector2 torque_constant = Vector2::Zero();          // N·m/A (0: not given)
  Vector2 workspace_min = Vector2::Constant(-0.275);  // m (004: 550 mm square)
  Vector2 workspace_max = Vector2::Constant(0.275);

  /// B_ii of 004 eq. (6), kg.
  Vector2 effective_mass() const noexcept {
    return translating_mass + shaft_inertia / (pulley_radius * pulley_radius);
  }
};

Vector2 forward_kinematics(const CartesianBelt& m, const Vector2& q) noexcept;
/// d for the handle position x; not ok (d clamped) outside the workspace square.
IkResult<2> inverse_kinematics(const CartesianBelt& m, const Vector2& x) noexcept;
Matrix2 jacobian(const CartesianBelt&, const Vector2&) noexcept;
Matrix2 jacobian_dot(const CartesianBelt&, const Vector2&, const Vector2&) noexcept;
Matrix2 mass_matrix(const CartesianBelt& m, const Vector2&) noexcept;
Matrix2 coriolis_matrix(const CartesianBelt&, const Vector2&, const Vector2&) noexcept;
Vector2 coriolis(const CartesianBelt&, const Vector2&, const Vector2&) noexcept;
Vector2 gravity(const CartesianBelt& m, const Vector2&) noexcept;
double potential_energy(const CartesianBelt& m, const Vector2& q) noexcept;
Vector2 friction(const CartesianBelt& m, const Vector2& q, const Vector2& qd) noexcept;
SingularityInfo singularity(const CartesianBelt&, const Vector2&) noexcept;

}  // namespace backdrive::robots
