// The 6-D rigid handle (include/backdrive/robots/rigid_handle.hpp).
// Compiled once into libbackdrive rather than inline in every translation unit
// that includes the header (compile time: docs/architecture.md, "Compiled once").
// The scalar-generic [v]× and J_r stay templates here, for the AutoDiff scalar
// of right_jacobian_rate; the header declares their double forms.

#include "backdrive/robots/rigid_handle.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>

namespace backdrive::robots {
namespace rigid_handle {
namespace {

template <class S>
Eigen::Matrix<S, 3, 3> hat_s(const Eigen::Matrix<S, 3, 1>& v) noexcept {
  Eigen::Matrix<S, 3, 3> k;
  k << S(0), -v.z(), v.y(), v.z(), S(0), -v.x(), -v.y(), v.x(), S(0);
  return k;
}

/// J_r(r) = I − a [r]× + b [r]×² (the right Jacobian of SO(3)); a series near θ = 0.
template <class S>
Eigen::Matrix<S, 3, 3> right_jacobian_s(const Eigen::Matrix<S, 3, 1>& r) noexcept {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S t2 = r.dot(r);
  S a, b;
  if (t2 < S(1e-4)) {
    a = S(0.5) - t2 / S(24.0) + t2 * t2 / S(720.0);
    b = S(1.0 / 6.0) - t2 / S(120.0) + t2 * t2 / S(5040.0);
  } else {
    const S th = sqrt(t2);
    a = (S(1.0) - cos(th)) / t2;
    b = (th - sin(th)) / (t2 * th);
  }
  const Eigen::Matrix<S, 3, 3> k = hat_s<S>(r);
  return Eigen::Matrix<S, 3, 3>::Identity() - a * k + b * (k * k);
}

}  // namespace

Matrix3 hat(const Vector3& v) noexcept { return hat_s<double>(v); }

Matrix3 right_jacobian(const Vector3& r) noexcept { return right_jacobian_s<double>(r); }

Matrix3 right_jacobian_rate(const Vector3& r, const Vector3& u) noexcept {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  Eigen::Matrix<AD, 3, 1> ra;
  for (int i = 0; i < 3; ++i) ra[i] = AD(r[i], Eigen::Matrix<double, 1, 1>::Constant(u[i]));
  const Eigen::Matrix<AD, 3, 3> j = right_jacobian_s<AD>(ra);
  Matrix3 d;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) d(i, k) = j(i, k).derivatives()[0];
  }
  return d;
}

Matrix3 rotation(const Vector3& r) noexcept {
  const double th = r.norm();
  if (!(th > 1e-12)) return Matrix3::Identity() + hat_s<double>(r);
  return Eigen::AngleAxisd(th, r / th).toRotationMatrix();
}

Vector3 rotation_vector(const Matrix3& r) noexcept {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

}  // namespace rigid_handle

Vector6 forward_kinematics(const RigidHandle&, const Vector6& q) noexcept { return q; }

// GCC 12 at -O3, once this was inlined into a large caller (the plant, the
// experiments; it was a header function then), reported JacobiSVD<3x3>'s
// singular values as maybe-uninitialized; JacobiSVD's constructor writes all
// three before singularValues() reads them. The pragma stays with the code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
IkResult<6> inverse_kinematics(const RigidHandle& m, const Vector6& x) noexcept {
  IkResult<6> ik;
  ik.q = x;
  if (!x.allFinite()) {
    ik.q.setZero();
    return ik;
  }
  const Eigen::JacobiSVD<Matrix3> svd(rigid_handle::right_jacobian(x.tail<3>()));
  ik.ok = svd.singularValues()[2] >= m.singular_sigma_min;
  return ik;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

Matrix<6> jacobian(const RigidHandle&, const Vector6& q) noexcept {
  Matrix<6> j = Matrix<6>::Identity();
  j.bottomRightCorner<3, 3>() = rigid_handle::right_jacobian(Vector3(-q.tail<3>()));  // J_l(r) = J_r(−r)
  return j;
}

Matrix<6> jacobian_dot(const RigidHandle&, const Vector6& q, const Vector6& qd) noexcept {
  Matrix<6> j = Matrix<6>::Zero();
  // d/dt J_r(−r) = the derivative of J_r at −r along −ṙ
  j.bottomRightCorner<3, 3>() = rigid_handle::right_jacobian_rate(Vector3(-q.tail<3>()), Vector3(-qd.tail<3>()));
  return j;
}

Matrix<6> mass_matrix(const RigidHandle& m, const Vector6& q) noexcept {
  const Matrix3 jr = rigid_handle::right_jacobian(Vector3(q.tail<3>()));
  Matrix<6> b = Matrix<6>::Zero();
  b.topLeftCorner<3, 3>() = m.mass * Matrix3::Identity();
  b.bottomRightCorner<3, 3>() = jr.transpose() * m.inertia.asDiagonal() * jr;
  return b;
}

Matrix<6> coriolis_matrix(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Vector3 r = q.tail<3>(), rd = qd.tail<3>();
  const Matrix3 jr = rigid_handle::right_jacobian(r);
  const Matrix3 jr_dot = rigid_handle::right_jacobian_rate(r, rd);
  const Vector3 h_body = m.inertia.asDiagonal() * (jr * rd);  // I_b ω_b
  Matrix<6> c = Matrix<6>::Zero();
  c.bottomRightCorner<3, 3>() =
      jr.transpose() * (m.inertia.asDiagonal() * jr_dot - rigid_handle::hat(h_body) * jr);
  return c;
}

Vector6 coriolis(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Vector3 r = q.tail<3>(), rd = qd.tail<3>();
  const Matrix3 jr = rigid_handle::right_jacobian(r);
  const Vector3 w_body = jr * rd;
  const Vector3 h_body = m.inertia.asDiagonal() * w_body;
  Vector6 c = Vector6::Zero();
  c.tail<3>() = jr.transpose() *
                (m.inertia.asDiagonal() * (rigid_handle::right_jacobian_rate(r, rd) * rd) + w_body.cross(h_body));
  return c;
}

Vector6 gravity(const RigidHandle& m, const Vector6&) noexcept {
  Vector6 g = Vector6::Zero();
  g.head<3>() = -m.mass * m.gravity_world;
  return g;
}

double potential_energy(const RigidHandle& m, const Vector6& q) noexcept {
  return -m.mass * m.gravity_world.dot(q.head<3>());
}

Vector6 friction(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Matrix3 jr = rigid_handle::right_jacobian(Vector3(q.tail<3>()));
  Vector6 f;
  f.head<3>() = m.linear_viscous * qd.head<3>();
  f.tail<3>() = m.angular_viscous * (jr.transpose() * (jr * qd.tail<3>()));
  return f;
}

SingularityInfo singularity(const RigidHandle& m, const Vector6& q) noexcept {
  SingularityInfo s;
  const Eigen::JacobiSVD<Matrix3> svd(rigid_handle::right_jacobian(Vector3(q.tail<3>())));
  s.measure = svd.singularValues()[2];
  s.singular = !(s.measure >= m.singular_sigma_min);
  return s;
}

}  // namespace backdrive::robots
