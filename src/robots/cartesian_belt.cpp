// CBM-Motus, the Cartesian belt robot (include/backdrive/robots/cartesian_belt.hpp).
// Compiled once into libbackdrive rather than inline in every translation unit
// that includes the header (compile time: docs/architecture.md, "Compiled once").

#include "backdrive/robots/cartesian_belt.hpp"

namespace backdrive::robots {

Vector2 forward_kinematics(const CartesianBelt& m, const Vector2& q) noexcept {
  return m.origin + q;
}

IkResult<2> inverse_kinematics(const CartesianBelt& m, const Vector2& x) noexcept {
  IkResult<2> r;
  const Vector2 xc = x.cwiseMax(m.workspace_min).cwiseMin(m.workspace_max);
  r.q = xc - m.origin;
  r.ok = xc == x;
  return r;
}

Matrix2 jacobian(const CartesianBelt&, const Vector2&) noexcept {
  return Matrix2::Identity();
}

Matrix2 jacobian_dot(const CartesianBelt&, const Vector2&, const Vector2&) noexcept {
  return Matrix2::Zero();
}

Matrix2 mass_matrix(const CartesianBelt& m, const Vector2&) noexcept {
  return m.effective_mass().asDiagonal();
}

Matrix2 coriolis_matrix(const CartesianBelt&, const Vector2&, const Vector2&) noexcept {
  return Matrix2::Zero();
}

Vector2 coriolis(const CartesianBelt&, const Vector2&, const Vector2&) noexcept {
  return Vector2::Zero();
}

Vector2 gravity(const CartesianBelt& m, const Vector2&) noexcept {
  return -m.translating_mass.cwiseProduct(m.gravity_world);
}

double potential_energy(const CartesianBelt& m, const Vector2& q) noexcept {
  return -m.translating_mass.cwiseProduct(m.gravity_world).dot(forward_kinematics(m, q));
}

Vector2 friction(const CartesianBelt& m, const Vector2& q, const Vector2& qd) noexcept {
  return {m.joint_friction[0].force(q[0], qd[0]), m.joint_friction[1].force(q[1], qd[1])};
}

SingularityInfo singularity(const CartesianBelt&, const Vector2&) noexcept {
  return {false, 1.0};
}

}  // namespace backdrive::robots
