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
// Everything is noexcept, fixed-size and allocation-free.

#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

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

template <class S>
Eigen::Matrix<S, 3, 3> hat(const Eigen::Matrix<S, 3, 1>& v) noexcept {
  Eigen::Matrix<S, 3, 3> k;
  k << S(0), -v.z(), v.y(), v.z(), S(0), -v.x(), -v.y(), v.x(), S(0);
  return k;
}

/// J_r(r) = I − a [r]× + b [r]×² (the right Jacobian of SO(3)); a series near θ = 0.
template <class S>
Eigen::Matrix<S, 3, 3> right_jacobian(const Eigen::Matrix<S, 3, 1>& r) noexcept {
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
  const Eigen::Matrix<S, 3, 3> k = hat<S>(r);
  return Eigen::Matrix<S, 3, 3>::Identity() - a * k + b * (k * k);
}

/// d/ds J_r(r + s·u) at s = 0 (J̇_r for ṙ = u), by forward-mode AutoDiff.
inline Matrix3 right_jacobian_rate(const Vector3& r, const Vector3& u) noexcept {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  Eigen::Matrix<AD, 3, 1> ra;
  for (int i = 0; i < 3; ++i) ra[i] = AD(r[i], Eigen::Matrix<double, 1, 1>::Constant(u[i]));
  const Eigen::Matrix<AD, 3, 3> j = right_jacobian<AD>(ra);
  Matrix3 d;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) d(i, k) = j(i, k).derivatives()[0];
  }
  return d;
}

/// R = exp([r]×).
inline Matrix3 rotation(const Vector3& r) noexcept {
  const double th = r.norm();
  if (!(th > 1e-12)) return Matrix3::Identity() + hat<double>(r);
  return Eigen::AngleAxisd(th, r / th).toRotationMatrix();
}

/// The rotation vector of R (|r| ≤ π).
inline Vector3 rotation_vector(const Matrix3& r) noexcept {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

}  // namespace rigid_handle

inline Vector6 forward_kinematics(const RigidHandle&, const Vector6& q) noexcept { return q; }

// GCC 12 at -O3, once this is inlined into a large caller (the plant, the
// experiments), reports JacobiSVD<3x3>'s singular values as maybe-uninitialized;
// JacobiSVD's constructor writes all three before singularValues() reads them.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
inline IkResult<6> inverse_kinematics(const RigidHandle& m, const Vector6& x) noexcept {
  IkResult<6> ik;
  ik.q = x;
  if (!x.allFinite()) {
    ik.q.setZero();
    return ik;
  }
  const Eigen::JacobiSVD<Matrix3> svd(rigid_handle::right_jacobian<double>(x.tail<3>()));
  ik.ok = svd.singularValues()[2] >= m.singular_sigma_min;
  return ik;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

inline Matrix<6> jacobian(const RigidHandle&, const Vector6& q) noexcept {
  Matrix<6> j = Matrix<6>::Identity();
  j.bottomRightCorner<3, 3>() = rigid_handle::right_jacobian<double>(Vector3(-q.tail<3>()));  // J_l(r) = J_r(−r)
  return j;
}

inline Matrix<6> jacobian_dot(const RigidHandle&, const Vector6& q, const Vector6& qd) noexcept {
  Matrix<6> j = Matrix<6>::Zero();
  // d/dt J_r(−r) = the derivative of J_r at −r along −ṙ
  j.bottomRightCorner<3, 3>() = rigid_handle::right_jacobian_rate(Vector3(-q.tail<3>()), Vector3(-qd.tail<3>()));
  return j;
}

inline Matrix<6> mass_matrix(const RigidHandle& m, const Vector6& q) noexcept {
  const Matrix3 jr = rigid_handle::right_jacobian<double>(Vector3(q.tail<3>()));
  Matrix<6> b = Matrix<6>::Zero();
  b.topLeftCorner<3, 3>() = m.mass * Matrix3::Identity();
  b.bottomRightCorner<3, 3>() = jr.transpose() * m.inertia.asDiagonal() * jr;
  return b;
}

inline Matrix<6> coriolis_matrix(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Vector3 r = q.tail<3>(), rd = qd.tail<3>();
  const Matrix3 jr = rigid_handle::right_jacobian<double>(r);
  const Matrix3 jr_dot = rigid_handle::right_jacobian_rate(r, rd);
  const Vector3 h_body = m.inertia.asDiagonal() * (jr * rd);  // I_b ω_b
  Matrix<6> c = Matrix<6>::Zero();
  c.bottomRightCorner<3, 3>() =
      jr.transpose() * (m.inertia.asDiagonal() * jr_dot - rigid_handle::hat<double>(h_body) * jr);
  return c;
}

inline Vector6 coriolis(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Vector3 r = q.tail<3>(), rd = qd.tail<3>();
  const Matrix3 jr = rigid_handle::right_jacobian<double>(r);
  const Vector3 w_body = jr * rd;
  const Vector3 h_body = m.inertia.asDiagonal() * w_body;
  Vector6 c = Vector6::Zero();
  c.tail<3>() = jr.transpose() *
                (m.inertia.asDiagonal() * (rigid_handle::right_jacobian_rate(r, rd) * rd) + w_body.cross(h_body));
  return c;
}

inline Vector6 gravity(const RigidHandle& m, const Vector6&) noexcept {
  Vector6 g = Vector6::Zero();
  g.head<3>() = -m.mass * m.gravity_world;
  return g;
}

inline double potential_energy(const RigidHandle& m, const Vector6& q) noexcept {
  return -m.mass * m.gravity_world.dot(q.head<3>());
}

inline Vector6 friction(const RigidHandle& m, const Vector6& q, const Vector6& qd) noexcept {
  const Matrix3 jr = rigid_handle::right_jacobian<double>(Vector3(q.tail<3>()));
  Vector6 f;
  f.head<3>() = m.linear_viscous * qd.head<3>();
  f.tail<3>() = m.angular_viscous * (jr.transpose() * (jr * qd.tail<3>()));
  return f;
}

inline SingularityInfo singularity(const RigidHandle& m, const Vector6& q) noexcept {
  SingularityInfo s;
  const Eigen::JacobiSVD<Matrix3> svd(rigid_handle::right_jacobian<double>(Vector3(q.tail<3>())));
  s.measure = svd.singularValues()[2];
  s.singular = !(s.measure >= m.singular_sigma_min);
  return s;
}

}  // namespace backdrive::robots
