#pragma once
// MIT-MANUS carrying the vertical module: the 3-DOF composite (x, y, z).
//
// The vertical module (000 Fig. 2) is mounted at the five-bar's handle, so the
// planar linkage carries its whole mass in the plane while the screw moves the
// handle along z. With the module's mass lumped at the five-bar handle (the
// loader adds it to `planar`) the kinetic energy separates,
//   T = ½ q̇_pᵀ B_planar(q_p) q̇_p + ½ B_screw q̇_z²,
// and every matrix is block diagonal: q = (q₁, q₂, q_motor), x = (x, y, z).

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
inline Vector2 qp(const Vector3& q) noexcept { return q.head<2>(); }
inline Vector1 qz(const Vector3& q) noexcept { return q.tail<1>(); }
inline Matrix3 blocks(const Matrix2& a, const Matrix1& b) noexcept {
  Matrix3 m = Matrix3::Zero();
  m.topLeftCorner<2, 2>() = a;
  m(2, 2) = b(0, 0);
  return m;
}
inline Vector3 stack(const Vector2& a, const Vector1& b) noexcept { return {a[0], a[1], b[0]}; }
}  // namespace composite_detail

/// Stack two actuator-limit sets (planar first).
inline ActuatorLimits<3> stack_limits(const ActuatorLimits<2>& a,
                                      const ActuatorLimits<1>& b) noexcept {
  using composite_detail::stack;
  ActuatorLimits<3> l;
  l.tau_continuous = stack(a.tau_continuous, b.tau_continuous);
  l.tau_peak = stack(a.tau_peak, b.tau_peak);
  l.q_min = stack(a.q_min, b.q_min);
  l.q_max = stack(a.q_max, b.q_max);
  l.qd_max = stack(a.qd_max, b.qd_max);
  return l;
}

inline Vector3 forward_kinematics(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return stack(forward_kinematics(m.planar, qp(q)), forward_kinematics(m.vertical, qz(q)));
}
inline IkResult<3> inverse_kinematics(const ManusVertical& m, const Vector3& x) noexcept {
  const auto p = inverse_kinematics(m.planar, Vector2(x.head<2>()));
  const auto z = inverse_kinematics(m.vertical, Vector1(x.tail<1>()));
  IkResult<3> r;
  r.q = composite_detail::stack(p.q, z.q);
  r.ok = p.ok && z.ok;
  return r;
}
inline Matrix3 jacobian(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return blocks(jacobian(m.planar, qp(q)), jacobian(m.vertical, qz(q)));
}
inline Matrix3 jacobian_dot(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  using namespace composite_detail;
  return blocks(jacobian_dot(m.planar, qp(q), qp(qd)), jacobian_dot(m.vertical, qz(q), qz(qd)));
}
inline Matrix3 mass_matrix(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return blocks(mass_matrix(m.planar, qp(q)), mass_matrix(m.vertical, qz(q)));
}
inline Matrix3 coriolis_matrix(const ManusVertical& m, const Vector3& q,
                               const Vector3& qd) noexcept {
  using namespace composite_detail;
  return blocks(coriolis_matrix(m.planar, qp(q), qp(qd)),
                coriolis_matrix(m.vertical, qz(q), qz(qd)));
}
inline Vector3 coriolis(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  return coriolis_matrix(m, q, qd) * qd;
}
inline Vector3 gravity(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return stack(gravity(m.planar, qp(q)), gravity(m.vertical, qz(q)));
}
inline double potential_energy(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return potential_energy(m.planar, qp(q)) + potential_energy(m.vertical, qz(q));
}
inline Vector3 friction(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  using namespace composite_detail;
  return stack(friction(m.planar, qp(q), qp(qd)), friction(m.vertical, qz(q), qz(qd)));
}
inline SingularityInfo singularity(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  const auto p = singularity(m.planar, qp(q));
  const auto z = singularity(m.vertical, qz(q));
  return {p.singular || z.singular, std::min(p.measure, z.measure)};
}

}  // namespace backdrive::robots
