#pragma once
// A free rigid body held at its centre of mass: the 6-D handle on which the
// full-pose form of the minimal-intervention controller (002 eq. 6-12, 15-16)
// is exercised (issue 8: none of the three robots has orientation axes). It is
// a RobotModel, so the one Plant, the simulated device, the estimator and the
// tick drive it as they drive the robots.
//
// Coordinates: q = [p; r], p the centre of mass in the world [m], r the
// rotation vector of the body's orientation, R = exp([r]×) (a holonomic chart,
// valid for |r| < 2π; the rotation to any orientation has |r| ≤ π). The plant
// integrates q̇ = [ṗ; ṙ].
// Task space: x = q (the pose as position and rotation vector) and the task
// VELOCITY is the twist [v; ω] with ω the world-frame angular velocity:
//   J(q) = diag(I₃, J_l(r)),  ω = J_l(r) ṙ = R ω_b,  ω_b = J_r(r) ṙ
// with J_r the right Jacobian of SO(3), J_r(r) = I − a [r]× + b [r]×²,
// a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³, θ = |r|, and J_l(r) = J_r(−r) = J_rᵀ.
// J is therefore not ∂x/∂q in its rotational block: the task velocity is the
// twist and the task "force" the wrench [F; τ] (world), which Jᵀ maps to the
// generalised forces on q by virtual work. (A law that treats x as a vector,
// K(x_ref − x), gets a rotational spring that is right for small errors; mic
// takes the orientation error through R_t R_hᵀ, 002 eq. 6.)
//
// Dynamics, from Newton's and Euler's equations by virtual work
// (I_b = diag(inertia), the body-frame principal inertia about the centre of mass):
//   B(q)   = diag(m I₃, J_rᵀ I_b J_r)
//   C q̇   = [0; J_rᵀ (I_b J̇_r ṙ + ω_b × I_b ω_b)],  C = [0; J_rᵀ (I_b J̇_r − [I_b ω_b]× J_r)]
//   g(q)   = [−m g_world; 0]      (V = −m g_worldᵀ p)
//   f(q,q̇) = [b_v v; b_ω J_rᵀ J_r ṙ]   (viscous in the body's own velocities: dissipative)
// J̇_r is the derivative of J_r along ṙ, taken exactly by Eigen's forward-mode
// AutoDiff (fixed-size, allocation-free). Ḃ − 2C is skew-symmetric, so the
// plant conserves energy as the robots' do (tests/unit/test_robot_rigid_handle.cpp).
//
// Everything is noexcept, fixed-size and allocation-free. Defined in
// src/robots/rigid_handle.cpp (libbackdrive), with Eigen's SVD, Geometry and
// AutoDiff modules, which this header therefore does not include.

#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <cmath>

namespace backdrive::robots {

struct RigidHandle {
  static constexpr int kDof = 6;
  static constexpr int kTaskDim = 6;

  double mass = 1.0;                                   // m [kg]
  Vector3 inertia = Vector3::Constant(0.01);           // principal moments about the centre of mass, body [kg·m²]
  Vector3 gravity_world = Vector3(0.0, 0.0, -9.81);    // g [m/s²]
  double linear_viscous = 0.0;                         // b_v [N·s/m]
  double angular_viscous = 0.0;                        // b_ω [N·m·s/rad]
  double singular_sigma_min = 0.1;                     // σ_min(J_r) below this: the chart's singularity (|r| → 2π)
  ActuatorLimits<6> limits{};                          // forces [N] on p, generalised torques [N·m] on r
};

namespace rigid_handle {

/// [v]×, the cross-product matrix of v.
Matrix3 hat(const Vector3& v) noexcept;

/// J_r(r) = I − a [r]× + b [r]×² (the right Jacobian of SO(3)); a series near θ = 0.
Matrix3 right_jacobian(const Vector3& r) noexcept;

/// d/ds J_r(r + s·u) at s = 0 (J̇_r for ṙ = u), by forward-mode AutoDiff.
Matrix3 right_jacobian_rate(const Vector3& r, const Vector3& u) noexcept;

/// R = exp([r]×).
Matrix3 rotation(const Vector3& r) noexcept;

/// The rotation vector of R (|r| ≤ π).
Vector3 rotation_vector(const Matrix3& r) noexcept;

}  // namespace rigid_handle

Vector6 forward_kinematics(const RigidHandle&, const Vector6& q) noexcept;
IkResult<6> inverse_kinematics(const RigidHandle& m, const Vector6& x) noexcept;
Matrix<6> jacobian(const RigidHandle&, const Vector6& q) noexcept;
Matrix<6> jacobian_dot(const RigidHandle&, const Vector6& q, const Vector6& qd) noexcept;
Matrix<6> mass_matrix(const RigidHandle& m, const Vector6& q) noexcept;
Matrix<6> coriolis_matrix(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept;
Vector6 coriolis(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept;
Vector6 gravity(const RigidHandle& m, const Vector6&) noexcept;
double potential_energy(const RigidHandle& m, const Vector6& q) noexcept;
Vector6 friction(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept;
SingularityInfo singularity(const RigidHandle& m, const Vector6& q) noexcept;

}  // namespace backdrive::robots
