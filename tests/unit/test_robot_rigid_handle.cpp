// The 6-D rigid handle (include/backdrive/robots/rigid_handle.hpp): its
// kinematics against the rotation they describe, its dynamics against the
// Lagrangian and against Euler's equations, the plant's energy and angular
// momentum, and its robot file.

#include "robot_checks.hpp"

#include "backdrive/hal/sim/plant.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/config/error.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <random>

namespace {

using namespace backdrive;
using robots::RigidHandle;
namespace rh = robots::rigid_handle;

RigidHandle body() {
  RigidHandle m;
  m.mass = 2.0;
  m.inertia = Vector3(0.02, 0.03, 0.01);
  m.gravity_world = Vector3(0.0, 0.0, -9.81);
  return m;
}

/// Random poses with |r| up to 2.5 rad (well inside the chart) and random velocities.
struct Sampler {
  std::mt19937_64 rng{7};
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  Vector6 pose() {
    Vector6 q;
    for (int i = 0; i < 6; ++i) q[i] = u(rng);
    Vector3 r = q.tail<3>();
    if (r.norm() > 1e-9) r *= 2.5 * std::fabs(u(rng)) / r.norm();
    q.tail<3>() = r;
    return q;
  }
  Vector6 velocity() {
    Vector6 v;
    for (int i = 0; i < 6; ++i) v[i] = 2.0 * u(rng);
    return v;
  }
};

TEST(RigidHandle, JacobianMapsTheRotationVectorRateToTheWorldAngularVelocity) {
  const RigidHandle m = body();
  Sampler s;
  for (int k = 0; k < 200; ++k) {
    const Vector6 q = s.pose(), qd = s.velocity();
    const double h = 1e-6;
    const Matrix3 r_plus = rh::rotation(Vector3(q.tail<3>() + h * qd.tail<3>()));
    const Matrix3 r_minus = rh::rotation(Vector3(q.tail<3>() - h * qd.tail<3>()));
    const Matrix3 r = rh::rotation(Vector3(q.tail<3>()));
    const Matrix3 w_hat = ((r_plus - r_minus) / (2 * h)) * r.transpose();  // Ṙ Rᵀ = [ω]×
    const Vector3 w_fd(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
    const Vector6 twist = jacobian(m, q) * qd;
    EXPECT_LT((twist.head<3>() - qd.head<3>()).norm(), 1e-12);
    EXPECT_LT((twist.tail<3>() - w_fd).norm(), 1e-6 * (1.0 + w_fd.norm())) << "k=" << k;
    EXPECT_LT((jacobian_dot(m, q, qd) - test::jacobian_dot_fd(m, q, qd)).norm(), 1e-5);
  }
  // the series branch (θ² < 1e-4) is the closed form I − (1 − cos θ)/θ² [r]× + (θ − sin θ)/θ³ [r]×²
  const Vector3 axis = Vector3(1, 2, -2).normalized();
  for (double th : {0.9e-2, 0.5e-2, 2e-3}) {
    const Vector3 r = th * axis;
    const Matrix3 k = rh::hat(r);
    const Matrix3 closed =
        Matrix3::Identity() - (1.0 - std::cos(th)) / (th * th) * k + (th - std::sin(th)) / (th * th * th) * k * k;
    EXPECT_LT((rh::right_jacobian(r) - closed).norm(), 1e-11) << th;  // the closed form's own rounding
  }
  EXPECT_LT((rh::rotation_vector(rh::rotation(Vector3(1.2 * axis))) - 1.2 * axis).norm(), 1e-12);
}

TEST(RigidHandle, DynamicsAreTheLagrangiansAndEulersEquations) {
  const RigidHandle m = body();
  Sampler s;
  for (int k = 0; k < 200; ++k) {
    const Vector6 q = s.pose(), qd = s.velocity();
    const Matrix<6> b = mass_matrix(m, q);
    EXPECT_LT((b - b.transpose()).norm(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix<6>>(b).eigenvalues().minCoeff(), 0.0);
    // C q̇ from the Lagrangian of T = ½ q̇ᵀ B q̇, and the matrix form agrees with the vector
    const Vector6 c = coriolis(m, q, qd);
    EXPECT_LT((c - test::coriolis_lagrange_fd(m, q, qd)).norm(), 1e-6 * (1.0 + c.norm())) << "k=" << k;
    EXPECT_LT((coriolis_matrix(m, q, qd) * qd - c).norm(), 1e-10 * (1.0 + c.norm()));
    // passivity: Ḃ − 2C is skew-symmetric
    const Matrix<6> n = test::mass_matrix_dot_fd(m, q, qd) - 2.0 * coriolis_matrix(m, q, qd);
    EXPECT_LT((n + n.transpose()).norm(), 1e-6 * (1.0 + n.norm()));
    EXPECT_LT((gravity(m, q) - test::gravity_fd(m, q)).norm(), 1e-6);
    // the kinetic energy is ½ m v² + ½ ω_bᵀ I_b ω_b
    const Vector3 w_body = rh::rotation(Vector3(q.tail<3>())).transpose() * (jacobian(m, q) * qd).tail<3>();
    const double t = 0.5 * m.mass * qd.head<3>().squaredNorm() + 0.5 * w_body.dot(m.inertia.asDiagonal() * w_body);
    EXPECT_NEAR(0.5 * qd.dot(b * qd), t, 1e-10 * (1.0 + t));
  }
}

TEST(RigidHandle, TheFreeBodyOnThePlantKeepsItsEnergyAndAngularMomentum) {
  // A tumbling body (an unstable spin about the middle axis, so the rotation vector travels far):
  // torque-free, frictionless, no gravity. Its energy and its world angular momentum R I_b ω_b stay.
  RigidHandle m = body();
  m.gravity_world.setZero();
  hal::sim::PlantParams<6> pp;
  pp.current_loop_time_constant_s = 0.0;
  pp.friction_scale = 0.0;
  hal::sim::Plant<RigidHandle> plant(m, pp);
  JointState<6> s0;
  const Vector3 w_body0(0.05, 3.0, 0.05);  // about the middle axis, perturbed
  s0.velocity.head<3>() = Vector3(0.1, 0.0, 0.0);
  s0.velocity.tail<3>() = w_body0;  // J_r(0) = I
  plant.reset(s0);
  auto momentum = [&](const JointState<6>& st) {
    const Matrix3 r = rh::rotation(Vector3(st.position.tail<3>()));
    const Vector3 w_world = (jacobian(m, st.position) * st.velocity).tail<3>();
    const Vector3 w_body = r.transpose() * w_world;
    return Vector3(r * (m.inertia.asDiagonal() * w_body));
  };
  const Vector3 l0 = momentum(plant.state());
  const double e0 = plant.total_energy();
  double max_angle = 0.0;
  for (int k = 0; k < 2000; ++k) {  // 2 s at 1 kHz
    plant.step(Vector6::Zero(), Vector6::Zero(), 0.001);
    max_angle = std::max(max_angle, plant.state().position.tail<3>().norm());
    if (plant.state().position.tail<3>().norm() > 2.5) break;  // stay well inside the chart
  }
  EXPECT_GT(max_angle, 1.0);  // it did turn far
  EXPECT_NEAR(plant.total_energy(), e0, 1e-7 * e0);
  EXPECT_LT((momentum(plant.state()) - l0).norm(), 1e-6 * l0.norm());
}

TEST(RigidHandle, RobotFileLoadsAndIsRefusedWhereAToolWouldDriveIt) {
  const auto file = test::robots_dir() / "rigid_handle.yaml";
  const RigidHandle m = robots::load_model<RigidHandle>(file);
  EXPECT_DOUBLE_EQ(m.mass, 2.0);
  EXPECT_DOUBLE_EQ(m.inertia[2], 0.01);
  EXPECT_DOUBLE_EQ(m.limits.tau_peak[0], 60.0);
  EXPECT_DOUBLE_EQ(m.limits.tau_peak[5], 4.0);
  EXPECT_EQ(robots::read_robot_info(file).type, "rigid_handle");
  try {
    (void)robots::load_robot(file);
    FAIL() << "load_robot took the test body";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mic-pose"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)robots::load_model<robots::FiveBar>(file), ConfigError);
  // the chart's singularity at |r| = 2π
  Vector6 q = Vector6::Zero();
  EXPECT_FALSE(singularity(m, q).singular);
  q[3] = 2.0 * 3.141592653589793 - 0.01;
  EXPECT_TRUE(singularity(m, q).singular);
  EXPECT_FALSE(inverse_kinematics(m, q).ok);
}

}  // namespace
