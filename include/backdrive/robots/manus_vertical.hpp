#pragma once
// MIT-MANUS carrying the vertical module: the 3-DOF composite (x, y, z).
//
// The vertical module (000 Fig. 2) is mounted at the five-bar's handle, so the
// planar linkage carries its whole mass in the plane while the screw moves the
// handle along z. With the module's mass lumped at the five-bar handle (the
// loader adds it to `planar`) the kinetic energy separates,
//   T = ½ q̇_pᵀ B_planar(q_p) q̇_p + ½ B_screw q̇_z²,
// and every matrix is block diagonal: q = (q₁, q₂, q_motor), x = (x, y, z).
// The functions are defined in src/robots/manus_vertical.cpp (libbackdrive).

#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/screw_module.hpp"

namespace backdrive::robots {

struct ManusVertical {
  static constexpr int kDof = 3;
  static constexpr int kTaskDim = 3;

  FiveBar planar{};  // includes the carried module mass at its handle
  ScrewModule vertical{};
  ActuatorLimits<3> limits{};  // planar's and vertical's, stacked
  Vector3 torque_constant = Vector3::Zero();
  Vector3 workspace_min = Vector3::Zero();
  Vector3 workspace_max = Vector3::Zero();
};

namespace composite_detail {
Vector2 qp(const Vector3& q) noexcept;
Vector1 qz(const Vector3& q) noexcept;
Matrix3 blocks(const Matrix2& a, const Matrix1& b) noexcept;
inline Vector3 stack(const Vector2& a, const Vector1& b) noexcept { return {a[0], a[1], b[0]}; }
}  // namespace composite_detail

/// Stack two actuator-limit sets (planar first).
ActuatorLimits<3> stack_limits(const ActuatorLimits<2>& a,
                               const ActuatorLimits<1>& b) noexcept;

Vector3 forward_kinematics(const ManusVertical& m, const Vector3& q) noexcept;
IkResult<3> inverse_kinematics(const ManusVertical& m, const Vector3& x) noexcept;
Matrix3 jacobian(const ManusVertical& m, const Vector3& q) noexcept;
Matrix3 jacobian_dot(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept;
Matrix3 mass_matrix(const ManusVertical& m, const Vector3& q) noexcept;
Matrix3 coriolis_matrix(const ManusVertical& m, const Vector3& q,
                        const Vector3& qd) noexcept;
Vector3 coriolis(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept;
Vector3 gravity(const ManusVertical& m, const Vector3& q) noexcept;
double potential_energy(const ManusVertical& m, const Vector3& q) noexcept;
Vector3 friction(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept;
SingularityInfo singularity(const ManusVertical& m, const Vector3& q) noexcept;

}  // namespace backdrive::robots
