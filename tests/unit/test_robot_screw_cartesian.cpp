// The vertical screw module (000 eq. (4)), CBM-Motus (004 eq. (1)-(6)) and
// MIT-MANUS carrying the vertical module, as shipped in robots/.

#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"
#include "robot_checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace backdrive::robots {
namespace {

using test::robots_dir;

// --- vertical module ---------------------------------------------------------

ScrewModule vertical() { return load_screw_module(robots_dir() / "vertical.yaml"); }

TEST(ScrewModule, LeadTravelAndApparentInertiaAreThePapers) {
  const ScrewModule m = vertical();
  static_assert(RobotModel<ScrewModule>);
  EXPECT_DOUBLE_EQ(m.lead, 0.019);
  EXPECT_NEAR(m.ratio(), 0.019 / (2 * std::numbers::pi), 1e-18);
  // One motor turn moves the nut 19 mm.
  EXPECT_NEAR(forward_kinematics(m, Vector1(2 * std::numbers::pi))[0] -
                  forward_kinematics(m, Vector1(0.0))[0],
              0.019, 1e-15);
  EXPECT_NEAR(m.apparent_mass(), 5.5, 1e-3);                          // "inertia around 5.5 kg"
  EXPECT_NEAR(m.workspace_max[0] - m.workspace_min[0], 0.36, 1e-15);  // 36 cm of vertical motion
  EXPECT_NEAR((m.limits.q_max[0] - m.limits.q_min[0]) * m.ratio(), 0.36, 1e-12);
  EXPECT_NEAR(mass_matrix(m, Vector1(3.0))(0, 0), m.apparent_mass() * m.ratio() * m.ratio(), 1e-18);
  EXPECT_EQ(m.limits.tau_continuous[0], 0.5);
  EXPECT_EQ(m.limits.tau_peak[0], 1.5);
}

TEST(ScrewModule, GravityIsMgThroughTheScrewAndTheGradientOfThePotential) {
  const ScrewModule m = vertical();
  const Vector1 q(40.0);
  EXPECT_NEAR(gravity(m, q)[0], m.moving_mass * 9.80665 * m.ratio(), 1e-15);
  EXPECT_NEAR(gravity(m, q)[0], test::gravity_fd(m, q)[0], 1e-9);
  EXPECT_GT(gravity(m, q)[0], 0.0);  // the motor must push up to hold the load
}

TEST(ScrewModule, FrictionIsTheNutsTenNewtonsReflectedToTheMotor) {
  const ScrewModule m = vertical();
  const double r = m.ratio();
  const Vector1 q(50.0);
  // Well above the smoothing velocity: the full Coulomb level, 10 N at the nut.
  EXPECT_NEAR(friction(m, q, Vector1(0.1 / r))[0], 10.0 * r, 1e-9 * r);
  EXPECT_NEAR(friction(m, q, Vector1(-0.1 / r))[0], -10.0 * r, 1e-9 * r);
  EXPECT_EQ(friction(m, q, Vector1::Zero())[0], 0.0);
}

TEST(ScrewModule, FrictionFollowsAPositionProfileOverZ) {
  ScrewModule m = vertical();
  m.nut_friction.profile_size = 3;
  m.nut_friction.profile_position = {0.0, 0.18, 0.36};
  m.nut_friction.profile_coulomb = {11.0, 9.0, 12.0};
  const double r = m.ratio();
  auto level = [&](double z) {
    const double q = (z - m.z_offset) / r;
    return friction(m, Vector1(q), Vector1(1.0 / r))[0] / r;  // ż = 1 m/s ≫ v_s
  };
  EXPECT_NEAR(level(0.0), 11.0, 1e-9);
  EXPECT_NEAR(level(0.09), 10.0, 1e-9);
  EXPECT_NEAR(level(0.27), 10.5, 1e-9);
  EXPECT_NEAR(level(0.5), 12.0, 1e-9);   // held beyond the last point
  EXPECT_NEAR(level(-0.1), 11.0, 1e-9);  // and before the first
}

TEST(ScrewModule, InverseKinematicsInvertsWithinTheTravelOnly) {
  const ScrewModule m = vertical();
  for (double z = 0.0; z <= 0.36; z += 0.03) {
    const auto ik = inverse_kinematics(m, Vector1(z));
    ASSERT_TRUE(ik.ok);
    EXPECT_NEAR(forward_kinematics(m, ik.q)[0], z, 1e-15);
  }
  const auto above = inverse_kinematics(m, Vector1(0.5));
  EXPECT_FALSE(above.ok);
  EXPECT_NEAR(above.q[0], m.limits.q_max[0], 1e-9);
}

TEST(ScrewModule, FrictionlessUnforcedMotionKeepsItsEnergy) {
  const ScrewModule m = vertical();
  // Thrown upwards at 1 m/s from mid travel: it rises and falls under gravity.
  const auto run =
      test::integrate_energy(m, Vector1(0.18 / m.ratio()), Vector1(1.0 / m.ratio()), 10.0, 1e-3);
  EXPECT_LT(run.max_abs_drift / std::max(std::abs(run.e0), run.max_kinetic), 1e-6);
}

// --- CBM-Motus ---------------------------------------------------------------

CartesianBelt motus() { return load_cartesian_belt(robots_dir() / "motus.yaml"); }

TEST(CartesianBelt, IsCartesianWithAConstantIsotropicInertia) {
  const CartesianBelt m = motus();
  static_assert(RobotModel<CartesianBelt>);
  for (const Vector2& q : {Vector2(0, 0), Vector2(0.2, -0.1), Vector2(-0.27, 0.27)}) {
    EXPECT_EQ(forward_kinematics(m, q), q);          // 004 eq. (1)
    EXPECT_EQ(jacobian(m, q), Matrix2::Identity());  // 004 eq. (2)
    EXPECT_EQ(jacobian_dot(m, q, Vector2(1, 1)), Matrix2::Zero());
    EXPECT_LT((mass_matrix(m, q) - 2.59 * Matrix2::Identity()).norm(),
              1e-12);  // 004 eq. (6), Table II
    EXPECT_EQ(coriolis(m, q, Vector2(1, -2)), Vector2::Zero());
    EXPECT_EQ(gravity(m, q), Vector2::Zero());
  }
}

TEST(CartesianBelt, ShaftInertiaIsMotorPlusSixPulleys) {
  const CartesianBelt m = motus();
  EXPECT_NEAR(m.shaft_inertia[0], 2.0e-4 + 6 * 2.8125e-5,
              1e-18);  // 004 eq. (4): I_m1 = I_m + 6 I_p
  EXPECT_DOUBLE_EQ(m.pulley_radius, 0.025);
  EXPECT_NEAR(m.translating_mass[0], 2.0, 1e-15);
}

TEST(CartesianBelt, MotorsOf2And5NmGive80And200NAtTheBelt) {
  const CartesianBelt m = motus();
  EXPECT_EQ(m.limits.tau_continuous, Vector2(80.0, 80.0));
  EXPECT_NEAR(m.limits.tau_peak[0], 200.0, 1e-12);
  EXPECT_EQ(m.motor_rated_torque, Vector2(2.0, 2.0));
  EXPECT_NEAR(m.motor_peak_torque[1], 5.0, 1e-15);
  EXPECT_EQ(m.workspace_max - m.workspace_min, Vector2(0.55, 0.55));  // 550 mm square
}

TEST(CartesianBelt, ViscousFrictionIs153) {
  const CartesianBelt m = motus();
  EXPECT_NEAR(friction(m, Vector2::Zero(), Vector2(0.5, -1.0))[0], 1.53 * 0.5, 1e-15);
  EXPECT_NEAR(friction(m, Vector2::Zero(), Vector2(0.5, -1.0))[1], -1.53, 1e-15);
}

TEST(CartesianBelt, InverseKinematicsClampsToTheSquare) {
  const CartesianBelt m = motus();
  EXPECT_TRUE(inverse_kinematics(m, Vector2(0.1, -0.2)).ok);
  EXPECT_EQ(inverse_kinematics(m, Vector2(0.1, -0.2)).q, Vector2(0.1, -0.2));
  const auto out = inverse_kinematics(m, Vector2(0.4, 0.0));
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.q, Vector2(0.275, 0.0));
}

TEST(CartesianBelt, FrictionlessUnforcedMotionKeepsItsEnergy) {
  CartesianBelt m = motus();
  m.gravity_world = Vector2(0.0, -3.0);  // a tilted table, so that the potential matters
  EXPECT_LT((gravity(m, Vector2(0.1, 0.1)) - test::gravity_fd(m, Vector2(0.1, 0.1))).norm(), 1e-9);
  const auto run = test::integrate_energy(m, Vector2(0.0, 0.0), Vector2(0.05, 0.4), 10.0, 1e-3);
  EXPECT_LT(run.max_abs_drift / std::max(std::abs(run.e0), run.max_kinetic), 1e-6);
}

// --- MIT-MANUS with the vertical module --------------------------------------

ManusVertical manus_vertical() { return load_manus_vertical(robots_dir() / "manus_vertical.yaml"); }

TEST(ManusVertical, IsTheBlockDiagonalCompositeCarryingTheModule) {
  static_assert(RobotModel<ManusVertical>);
  const ManusVertical m = manus_vertical();
  const FiveBar planar_alone = load_five_bar(robots_dir() / "manus.yaml");
  const ScrewModule screw = vertical();
  const Vector3 q(2.6, 0.8, 30.0);
  const Vector3 qd(0.3, -0.2, 5.0);
  const Vector2 qp = q.head<2>();
  const Matrix2 jp = jacobian(planar_alone, qp);
  // The carried 7.7 kg adds m JᵀJ to the planar inertia.
  const Matrix3 b = mass_matrix(m, q);
  EXPECT_LT(
      (b.topLeftCorner<2, 2>() - mass_matrix(planar_alone, qp) - 7.7 * jp.transpose() * jp).norm(),
      1e-12);
  EXPECT_DOUBLE_EQ(b(2, 2), mass_matrix(screw, Vector1(q[2]))(0, 0));
  EXPECT_EQ(b(0, 2), 0.0);
  EXPECT_EQ(b(2, 1), 0.0);
  const Vector3 x = forward_kinematics(m, q);
  EXPECT_LT((x.head<2>() - forward_kinematics(planar_alone, qp)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(x[2], forward_kinematics(screw, Vector1(q[2]))[0]);
  EXPECT_LT((jacobian(m, q) - test::jacobian_fd(m, q)).norm(), 1e-8);
  EXPECT_LT((jacobian_dot(m, q, qd) - test::jacobian_dot_fd(m, q, qd)).norm(), 1e-7);
  const Matrix3 n = test::mass_matrix_dot_fd(m, q, qd) - 2 * coriolis_matrix(m, q, qd);
  EXPECT_LT((n + n.transpose()).norm(), 1e-7);
  EXPECT_LT((coriolis(m, q, qd) - test::coriolis_lagrange_fd(m, q, qd)).norm(), 1e-7);
  EXPECT_LT((gravity(m, q) - test::gravity_fd(m, q)).norm(), 1e-9);
  EXPECT_EQ(m.limits.tau_continuous, Vector3(14.0, 14.0, 0.5));
}

TEST(ManusVertical, InverseKinematicsComposes) {
  const ManusVertical m = manus_vertical();
  for (const Vector3& x :
       {Vector3(0.0, 0.6, 0.1), Vector3(0.2, 0.45, 0.3), Vector3(-0.2, 0.75, 0.0)}) {
    const auto ik = inverse_kinematics(m, x);
    ASSERT_TRUE(ik.ok);
    EXPECT_LT((forward_kinematics(m, ik.q) - x).norm(), 1e-12);
  }
  EXPECT_FALSE(inverse_kinematics(m, Vector3(0.0, 0.6, 0.4)).ok);  // above the travel
  EXPECT_FALSE(inverse_kinematics(m, Vector3(0.0, 1.2, 0.1)).ok);  // out of planar reach
}

TEST(ManusVertical, FrictionlessUnforcedMotionKeepsItsEnergy) {
  const ManusVertical m = manus_vertical();
  const Vector3 q0 = inverse_kinematics(m, Vector3(0.0, 0.6, 0.18)).q;
  const Vector3 qd0(0.02, -0.03, 0.5 / m.vertical.ratio());
  const auto run = test::integrate_energy(m, q0, qd0, 10.0, 1e-3);
  EXPECT_LT(run.max_abs_drift / std::max(std::abs(run.e0), run.max_kinetic), 1e-6);
}

}  // namespace
}  // namespace backdrive::robots
