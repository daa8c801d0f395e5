// MIT-MANUS with the vertical module (include/backdrive/robots/manus_vertical.hpp)
// and its combined terms, ModelTerms<ManusVertical> (model_terms.hpp).
// Compiled once into libbackdrive rather than inline in every translation unit
// that includes the header (compile time: docs/architecture.md, "Compiled once").

#include "backdrive/robots/manus_vertical.hpp"
#include "backdrive/robots/model_terms.hpp"

#include <algorithm>

namespace backdrive::robots {
namespace composite_detail {

Vector2 qp(const Vector3& q) noexcept { return q.head<2>(); }

Vector1 qz(const Vector3& q) noexcept { return q.tail<1>(); }

Matrix3 blocks(const Matrix2& a, const Matrix1& b) noexcept {
  Matrix3 m = Matrix3::Zero();
  m.topLeftCorner<2, 2>() = a;
  m(2, 2) = b(0, 0);
  return m;
}

}  // namespace composite_detail

ActuatorLimits<3> stack_limits(const ActuatorLimits<2>& a,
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

Vector3 forward_kinematics(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return stack(forward_kinematics(m.planar, qp(q)), forward_kinematics(m.vertical, qz(q)));
}

IkResult<3> inverse_kinematics(const ManusVertical& m, const Vector3& x) noexcept {
  const auto p = inverse_kinematics(m.planar, Vector2(x.head<2>()));
  const auto z = inverse_kinematics(m.vertical, Vector1(x.tail<1>()));
  IkResult<3> r;
  r.q = composite_detail::stack(p.q, z.q);
  r.ok = p.ok && z.ok;
  return r;
}

Matrix3 jacobian(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return blocks(jacobian(m.planar, qp(q)), jacobian(m.vertical, qz(q)));
}

Matrix3 jacobian_dot(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  using namespace composite_detail;
  return blocks(jacobian_dot(m.planar, qp(q), qp(qd)), jacobian_dot(m.vertical, qz(q), qz(qd)));
}

Matrix3 mass_matrix(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return blocks(mass_matrix(m.planar, qp(q)), mass_matrix(m.vertical, qz(q)));
}

Matrix3 coriolis_matrix(const ManusVertical& m, const Vector3& q,
                        const Vector3& qd) noexcept {
  using namespace composite_detail;
  return blocks(coriolis_matrix(m.planar, qp(q), qp(qd)),
                coriolis_matrix(m.vertical, qz(q), qz(qd)));
}

Vector3 coriolis(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  return coriolis_matrix(m, q, qd) * qd;
}

Vector3 gravity(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return stack(gravity(m.planar, qp(q)), gravity(m.vertical, qz(q)));
}

double potential_energy(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  return potential_energy(m.planar, qp(q)) + potential_energy(m.vertical, qz(q));
}

Vector3 friction(const ManusVertical& m, const Vector3& q, const Vector3& qd) noexcept {
  using namespace composite_detail;
  return stack(friction(m.planar, qp(q), qp(qd)), friction(m.vertical, qz(q), qz(qd)));
}

SingularityInfo singularity(const ManusVertical& m, const Vector3& q) noexcept {
  using namespace composite_detail;
  const auto p = singularity(m.planar, qp(q));
  const auto z = singularity(m.vertical, qz(q));
  return {p.singular || z.singular, std::min(p.measure, z.measure)};
}

// --- ModelTerms<ManusVertical> (model_terms.hpp)

DynamicsTerms<3, 3> ModelTerms<ManusVertical>::compute(const ManusVertical& m, const Vector3& q,
                                                       const Vector3& qd) noexcept {
  const Vector2 qp = q.head<2>(), qdp = qd.head<2>();
  const Vector1 qz = q.tail<1>(), qdz = qd.tail<1>();
  const DynamicsTerms<2, 2> p = ModelTerms<FiveBar>::compute(m.planar, qp, qdp);
  DynamicsTerms<3, 3> t;
  t.mass_matrix.setZero();
  t.mass_matrix.topLeftCorner<2, 2>() = p.mass_matrix;
  t.mass_matrix(2, 2) = mass_matrix(m.vertical, qz)(0, 0);
  t.coriolis << p.coriolis, coriolis(m.vertical, qz, qdz)(0);
  t.gravity << p.gravity, gravity(m.vertical, qz)(0);
  t.jacobian.setZero();
  t.jacobian.topLeftCorner<2, 2>() = p.jacobian;
  t.jacobian(2, 2) = jacobian(m.vertical, qz)(0, 0);
  t.position << p.position, forward_kinematics(m.vertical, qz)(0);
  return t;
}

HandleKinematics<3, 3> ModelTerms<ManusVertical>::kinematics(const ManusVertical& m, const Vector3& q) noexcept {
  const Vector1 qz = q.tail<1>();
  const HandleKinematics<2, 2> p = ModelTerms<FiveBar>::kinematics(m.planar, q.head<2>());
  HandleKinematics<3, 3> k;
  k.position << p.position, forward_kinematics(m.vertical, qz)(0);
  k.jacobian.topLeftCorner<2, 2>() = p.jacobian;
  k.jacobian(2, 2) = jacobian(m.vertical, qz)(0, 0);
  return k;
}

}  // namespace backdrive::robots
