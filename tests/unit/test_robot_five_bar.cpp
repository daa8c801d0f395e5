// The five-bar model (000 eq. (2)): MIT-MANUS as shipped in robots/manus.yaml
// (coaxial parallelogram), the same machine through the general loop closure,
// and a general non-coaxial five-bar with masses on every link on a tilted table.

#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"
#include "robot_checks.hpp"

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <numbers>
#include <vector>

namespace backdrive::robots {
namespace {

using test::robots_dir;
using test::test_robots_dir;

FiveBar manus() { return load_five_bar(robots_dir() / "manus.yaml"); }
FiveBar general() { return load_five_bar(test_robots_dir() / "five_bar_general.yaml"); }

/// MIT-MANUS written as a general five-bar: the loop closed by circle
/// intersection instead of the parallelogram identity.
FiveBar manus_as_general() {
  FiveBar m = manus();
  m.loop = FiveBarLoop::kGeneral;
  // In the parallelogram C = P1 + P2: C lies on the opposite side of P1→P2 from the origin.
  const Vector2 q = inverse_kinematics(manus(), Vector2(0.0, 0.6)).q;
  const auto p = five_bar_detail::pose(manus(), q);
  m.assembly = planar::cross(p.elbow[1] - p.elbow[0], p.closure - p.elbow[0]) > 0 ? 1 : -1;
  m.ik_branch[1] = planar::cross(p.closure - m.base[1], p.elbow[1] - m.base[1]) > 0 ? 1 : -1;
  return m;
}

/// A grid over the model's workspace box.
std::vector<Vector2> workspace_grid(const FiveBar& m, int n) {
  std::vector<Vector2> pts;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double sx = static_cast<double>(i) / (n - 1), sy = static_cast<double>(j) / (n - 1);
      pts.emplace_back(m.workspace_min[0] + sx * (m.workspace_max[0] - m.workspace_min[0]),
                       m.workspace_min[1] + sy * (m.workspace_max[1] - m.workspace_min[1]));
    }
  }
  return pts;
}

struct Case {
  const char* name;
  FiveBar (*make)();
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }
const Case kCases[] = {
    {"manus", manus}, {"manus_as_general", manus_as_general}, {"general", general}};

class FiveBarModels : public ::testing::TestWithParam<Case> {};

TEST_P(FiveBarModels, SatisfiesTheRobotModelConcept) {
  static_assert(RobotModel<FiveBar>);
  static_assert(
      noexcept(forward_kinematics(std::declval<const FiveBar&>(), std::declval<const Vector2&>())));
  static_assert(
      noexcept(mass_matrix(std::declval<const FiveBar&>(), std::declval<const Vector2&>())));
  static_assert(
      noexcept(inverse_kinematics(std::declval<const FiveBar&>(), std::declval<const Vector2&>())));
  SUCCEED();
}

TEST_P(FiveBarModels, InverseThenForwardKinematicsIsTheIdentityOverTheWorkspace) {
  const FiveBar m = GetParam().make();
  for (const Vector2& x : workspace_grid(m, 15)) {
    const auto ik = inverse_kinematics(m, x);
    ASSERT_TRUE(ik.ok) << x.transpose();
    EXPECT_LT((forward_kinematics(m, ik.q) - x).norm(), 1e-12) << x.transpose();
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(ik.q[i], m.limits.q_min[i]);
      EXPECT_LE(ik.q[i], m.limits.q_max[i]);
    }
  }
}

TEST_P(FiveBarModels, ForwardThenInverseKinematicsRecoversTheJointAngles) {
  const FiveBar m = GetParam().make();
  for (const Vector2& x : workspace_grid(m, 7)) {
    const Vector2 q = inverse_kinematics(m, x).q + Vector2(0.01, -0.015);
    const auto back = inverse_kinematics(m, forward_kinematics(m, q));
    ASSERT_TRUE(back.ok);
    EXPECT_LT((back.q - q).norm(), 1e-10);
  }
}

TEST_P(FiveBarModels, JacobianMatchesFiniteDifferences) {
  const FiveBar m = GetParam().make();
  for (const Vector2& x : workspace_grid(m, 6)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    EXPECT_LT((jacobian(m, q) - test::jacobian_fd(m, q)).norm(), 1e-8) << x.transpose();
  }
}

TEST_P(FiveBarModels, JacobianDotMatchesFiniteDifferences) {
  const FiveBar m = GetParam().make();
  const Vector2 qd(0.7, -1.3);
  for (const Vector2& x : workspace_grid(m, 5)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    EXPECT_LT((jacobian_dot(m, q, qd) - test::jacobian_dot_fd(m, q, qd)).norm(), 1e-7)
        << x.transpose();
    // ẍ = J q̈ + J̇ q̇: at q̈ = 0 the handle's acceleration is J̇ q̇.
    const double h = 1e-4;
    const Vector2 acc = (forward_kinematics(m, Vector2(q + h * qd)) - 2 * forward_kinematics(m, q) +
                         forward_kinematics(m, Vector2(q - h * qd))) /
                        (h * h);
    EXPECT_LT((jacobian_dot(m, q, qd) * qd - acc).norm(), 1e-5);
  }
}

TEST_P(FiveBarModels, MassMatrixIsSymmetricPositiveDefinite) {
  const FiveBar m = GetParam().make();
  for (const Vector2& x : workspace_grid(m, 6)) {
    const Matrix2 b = mass_matrix(m, inverse_kinematics(m, x).q);
    EXPECT_LT((b - b.transpose()).norm(), 1e-15);
    const Eigen::SelfAdjointEigenSolver<Matrix2> eig(b);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-6);
  }
}

TEST_P(FiveBarModels, MassMatrixDotMinusTwoCIsSkewSymmetric) {
  const FiveBar m = GetParam().make();
  const Vector2 qd(-0.9, 1.7);
  for (const Vector2& x : workspace_grid(m, 5)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    const Matrix2 n = test::mass_matrix_dot_fd(m, q, qd) - 2 * coriolis_matrix(m, q, qd);
    EXPECT_LT((n + n.transpose()).norm(), 1e-7) << x.transpose();
    EXPECT_GT(n.norm(), 0.0);  // not trivially zero: the linkage has velocity coupling
  }
}

TEST_P(FiveBarModels, CoriolisVectorMatchesTheLagrangian) {
  const FiveBar m = GetParam().make();
  const Vector2 qd(1.1, 0.6);
  for (const Vector2& x : workspace_grid(m, 5)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    const Vector2 c = coriolis(m, q, qd);
    EXPECT_LT((c - coriolis_matrix(m, q, qd) * qd).norm(), 1e-15);
    EXPECT_LT((c - test::coriolis_lagrange_fd(m, q, qd)).norm(), 1e-7 * (1.0 + c.norm()))
        << x.transpose();
  }
}

TEST_P(FiveBarModels, GravityIsTheGradientOfThePotential) {
  const FiveBar m = GetParam().make();
  for (const Vector2& x : workspace_grid(m, 5)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    EXPECT_LT((gravity(m, q) - test::gravity_fd(m, q)).norm(), 1e-8);
  }
}

TEST_P(FiveBarModels, FrictionlessUnforcedMotionKeepsItsEnergy) {
  FiveBar m = GetParam().make();
  // Without actuators a tilted five-bar falls to a singular pose; this test
  // stays on the level (GravityIsTheGradientOfThePotential covers gravity).
  m.gravity_world.setZero();
  const Vector2 q0 = inverse_kinematics(m, Vector2(0.5 * (m.workspace_min + m.workspace_max))).q;
  const Vector2 qd0(0.03, -0.02);
  const auto run = test::integrate_energy(m, q0, qd0, 10.0, 1e-3);
  EXPECT_TRUE(run.stayed_regular);
  const double scale = std::max(std::abs(run.e0), run.max_kinetic);
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(run.max_abs_drift / scale, 1e-6) << "E0 = " << run.e0;
}

INSTANTIATE_TEST_SUITE_P(Models, FiveBarModels, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::string(p.param.name);
                         });

// --- MIT-MANUS specifics ---------------------------------------------------

TEST(Manus, GeometryComesFromTheUrdf) {
  const FiveBar m = manus();
  EXPECT_EQ(m.loop, FiveBarLoop::kParallelogram);
  EXPECT_DOUBLE_EQ(m.proximal_length[0], 0.4064);
  EXPECT_DOUBLE_EQ(m.distal_length[1], 0.4064);
  EXPECT_NEAR(m.handle.norm(), 0.51435, 1e-15);
  EXPECT_NEAR((m.base[0] - m.base[1]).norm(), 0.0, 1e-15);
}

TEST(Manus, EachMotorDrivesOneLinksAbsoluteAngle) {
  const FiveBar m = manus();
  const double l1 = 0.4064, l2 = 0.51435;
  for (const Vector2& q : {Vector2(2.6, 0.8), Vector2(2.0, 1.2), Vector2(3.1, 0.4)}) {
    const Vector2 expect = l1 * planar::unit(q[0]) + l2 * planar::unit(q[1]);
    EXPECT_LT((forward_kinematics(m, q) - expect).norm(), 1e-15);
    Matrix2 j;
    j << -l1 * std::sin(q[0]), -l2 * std::sin(q[1]), l1 * std::cos(q[0]), l2 * std::cos(q[1]);
    EXPECT_LT((jacobian(m, q) - j).norm(), 1e-15);
  }
}

TEST(Manus, MassMatrixIsLinkInertiasPlusTheEndpointMass) {
  // With massless forearm and rod: B = diag(I1, I2) + m_e JᵀJ.
  const FiveBar m = manus();
  const double i1 = m.proximal[0].inertia_origin(), i2 = m.proximal[1].inertia_origin();
  const double me = m.distal[0].mass;
  EXPECT_GT(me, 1.0);
  for (const Vector2& q : {Vector2(2.6, 0.8), Vector2(2.0, 1.2)}) {
    const Matrix2 j = jacobian(m, q);
    const Matrix2 expect = Matrix2(Vector2(i1, i2).asDiagonal()) + me * j.transpose() * j;
    EXPECT_LT((mass_matrix(m, q) - expect).norm(), 1e-14);
  }
}

TEST(Manus, ParallelogramAndGeneralLoopAgree) {
  const FiveBar p = manus();
  const FiveBar g = manus_as_general();
  const Vector2 qd(0.4, -0.8);
  for (const Vector2& x : workspace_grid(p, 6)) {
    const Vector2 q = inverse_kinematics(p, x).q;
    EXPECT_LT((inverse_kinematics(g, x).q - q).norm(), 1e-10);
    EXPECT_LT((forward_kinematics(g, q) - forward_kinematics(p, q)).norm(), 1e-13);
    EXPECT_LT((jacobian(g, q) - jacobian(p, q)).norm(), 1e-12);
    EXPECT_LT((mass_matrix(g, q) - mass_matrix(p, q)).norm(), 1e-12);
    EXPECT_LT((coriolis_matrix(g, q, qd) - coriolis_matrix(p, q, qd)).norm(), 1e-12);
  }
}

// The parallelogram's closed forms (five_bar_detail::parallelogram_terms) equal
// the general link sums for any parallelogram: centres of mass off the link
// axes, in-plane gravity, a base away from the origin, joint offsets, rotors.
TEST(Manus, ClosedFormsEqualTheLinkSumsForAnyParallelogram) {
  FiveBar m = manus();
  m.proximal[0].com = Vector2(0.13, 0.021);
  m.proximal[1].com = Vector2(-0.04, -0.013);
  m.distal[0].com = Vector2(0.21, -0.017);
  m.distal[1].com = Vector2(0.19, 0.031);
  m.distal[1].mass += 0.4;
  m.proximal[1].inertia_com += 0.01;
  m.gravity_world = Vector2(1.2, -3.4);
  m.base = {Vector2(0.01, -0.02), Vector2(0.01, -0.02)};
  m.proximal_offset = Vector2(0.05, -0.1);
  m.rotor_inertia = Vector2(0.003, 0.005);
  const FiveBar g = [&] {
    FiveBar a = m;
    a.loop = FiveBarLoop::kGeneral;
    a.assembly = manus_as_general().assembly;
    return a;
  }();
  const Vector2 qd(0.7, -1.3);
  int n = 0;
  for (const Vector2& x : workspace_grid(manus(), 7)) {
    const auto ik = inverse_kinematics(m, x + m.base[0]);
    if (!ik.ok) continue;
    const Vector2 q = ik.q;
    ++n;
    EXPECT_LT((mass_matrix(m, q) - five_bar_detail::mass_matrix_by_links(m, q)).norm(), 1e-12);
    EXPECT_LT((coriolis_matrix(m, q, qd) - five_bar_detail::coriolis_matrix_by_links(m, q, qd)).norm(), 1e-12);
    EXPECT_LT((coriolis(m, q, qd) - five_bar_detail::coriolis_matrix_by_links(m, q, qd) * qd).norm(), 1e-12);
    EXPECT_LT((gravity(m, q) - five_bar_detail::gravity_by_links(m, q)).norm(), 1e-12);
    EXPECT_GT(gravity(m, q).norm(), 0.1);
    EXPECT_LT((forward_kinematics(m, q) - forward_kinematics(g, q)).norm(), 1e-12);
    EXPECT_LT((jacobian(m, q) - jacobian(g, q)).norm(), 1e-12);
    EXPECT_LT((jacobian_dot(m, q, qd) - jacobian_dot(g, q, qd)).norm(), 1e-11);
    EXPECT_LT((mass_matrix(m, q) - mass_matrix(g, q)).norm(), 1e-11);
    EXPECT_LT((gravity(m, q) - gravity(g, q)).norm(), 1e-11);
  }
  EXPECT_GT(n, 20);
}

TEST(Manus, ElbowStraightIsReportedSingularAndStaysFinite) {
  const FiveBar m = manus();
  for (const Vector2& q : {Vector2(2.0, 2.0), Vector2(2.0, 2.0 - std::numbers::pi)}) {
    const auto s = singularity(m, q);
    EXPECT_TRUE(s.singular);
    EXPECT_NEAR(s.measure, 0.0, 1e-12);
    EXPECT_TRUE(jacobian(m, q).allFinite());
    EXPECT_TRUE(mass_matrix(m, q).allFinite());
    EXPECT_TRUE(coriolis_matrix(m, q, Vector2(1, 1)).allFinite());
  }
  EXPECT_FALSE(singularity(m, Vector2(2.6, 0.8)).singular);
}

TEST(Manus, OutOfReachTargetIsNotOkButFinite) {
  const FiveBar m = manus();
  for (const Vector2& x : {Vector2(0.0, 1.2), Vector2(0.0, 0.05), Vector2(0.0, 0.0)}) {
    const auto ik = inverse_kinematics(m, x);
    EXPECT_FALSE(ik.ok) << x.transpose();
    EXPECT_TRUE(ik.q.allFinite()) << x.transpose();
  }
  // Stretched towards the target: the nearest reachable point in that direction.
  const auto ik = inverse_kinematics(m, Vector2(0.0, 1.2));
  EXPECT_NEAR(forward_kinematics(m, ik.q)[1], 0.4064 + 0.51435, 1e-9);
}

// --- the general five-bar --------------------------------------------------

TEST(GeneralFiveBar, OffsetsAndLengthsComeFromTheUrdf) {
  const FiveBar m = general();
  EXPECT_EQ(m.loop, FiveBarLoop::kGeneral);
  EXPECT_NEAR((m.base[1] - m.base[0]).norm(), 0.15, 1e-15);
  EXPECT_DOUBLE_EQ(m.proximal_length[1], 0.25);
  EXPECT_DOUBLE_EQ(m.distal_length[0], 0.35);
  EXPECT_DOUBLE_EQ(m.proximal_offset[1], 0.3);
  EXPECT_LT((m.handle - Vector2(0.35, 0.0)).norm(), 1e-15);
  // The handle link's 0.3 kg is lumped into distal link 1.
  EXPECT_NEAR(m.distal[0].mass, 0.7, 1e-15);
  EXPECT_NEAR(m.distal[0].com.x(), (0.4 * 0.17 + 0.3 * 0.35) / 0.7, 1e-15);
}

TEST(GeneralFiveBar, LoopClosesAtTheHandle) {
  const FiveBar m = general();
  for (const Vector2& x : workspace_grid(m, 5)) {
    const Vector2 q = inverse_kinematics(m, x).q;
    const auto p = five_bar_detail::pose(m, q);
    EXPECT_NEAR((p.closure - p.elbow[0]).norm(), 0.35, 1e-12);
    EXPECT_NEAR((p.closure - p.elbow[1]).norm(), 0.35, 1e-12);
    EXPECT_LT((p.closure - x).norm(), 1e-12);
  }
}

TEST(GeneralFiveBar, AlignedDistalLinksAreASingularityOfTheSecondKind) {
  const FiveBar m = general();
  // The proximal tips meet (P1 = P2) above the base: the distal links then lie
  // on top of each other, sin(φ2 − φ1) = 0 and K is singular. (This fixture's
  // loop cannot be stretched straight: d + a1 + a2 = 0.65 m < b1 + b2.)
  const Vector2 u = (m.base[1] - m.base[0]).normalized();
  const double half = 0.5 * (m.base[1] - m.base[0]).norm();
  const Vector2 tip =
      0.5 * (m.base[0] + m.base[1]) + std::sqrt(0.25 * 0.25 - half * half) * planar::perp(u);
  const Vector2 q_star(planar::angle_of(tip - m.base[0]) - m.proximal_offset[0],
                       planar::angle_of(tip - m.base[1]) - m.proximal_offset[1]);
  ASSERT_LT((five_bar_detail::pose(m, q_star).elbow[0] - five_bar_detail::pose(m, q_star).elbow[1])
                .norm(),
            1e-12);
  for (const Vector2& dq :
       {Vector2(0.0, 0.0), Vector2(1e-9, 0.0), Vector2(1e-4, 0.0), Vector2(0.02, -0.01)}) {
    const Vector2 q = q_star + dq;
    EXPECT_TRUE(singularity(m, q).singular) << dq.transpose();
    EXPECT_TRUE(forward_kinematics(m, q).allFinite());
    EXPECT_TRUE(jacobian(m, q).allFinite());
    EXPECT_TRUE(jacobian_dot(m, q, Vector2(1, -1)).allFinite());
    EXPECT_TRUE(mass_matrix(m, q).allFinite());
    EXPECT_TRUE(coriolis(m, q, Vector2(1, -1)).allFinite());
    EXPECT_TRUE(gravity(m, q).allFinite());
  }
  // At P1 = P2 exactly the circles have no unique intersection: not closed, measure 0.
  EXPECT_EQ(singularity(m, q_star).measure, 0.0);
}

TEST(GeneralFiveBar, FrictionIsSmoothOddDissipativeAndPositionDependent) {
  const FiveBar m = general();
  const Vector2 q(1.5, 0.0);
  for (const double v : {-2.0, -0.01, -1e-6, 0.0, 1e-6, 0.01, 2.0}) {
    const Vector2 qd(v, v);
    const Vector2 f = friction(m, q, qd);
    EXPECT_GE(qd.dot(f), 0.0);
    EXPECT_LT((f + friction(m, q, Vector2(-qd))).norm(), 1e-15);
  }
  EXPECT_EQ(friction(m, q, Vector2::Zero()), Vector2::Zero());
  // Smooth through zero: the slope at 0 is finite, F_c / v_s + b.
  const double h = 1e-7;
  const double slope =
      (friction(m, q, Vector2(h, 0))[0] - friction(m, q, Vector2(-h, 0))[0]) / (2 * h);
  EXPECT_NEAR(slope, 0.1 / 0.02 + 0.01, 1e-6);
  // Joint 1's Coulomb level follows its profile (0.05 at q=0, 0.1 at 1.5 rad); joint 2 is flat.
  EXPECT_NEAR(friction(m, Vector2(0.0, 0.0), Vector2(10.0, 0.0))[0], 0.05 + 0.1, 1e-9);
  EXPECT_NEAR(friction(m, Vector2(0.75, 0.0), Vector2(10.0, 0.0))[0], 0.075 + 0.1, 1e-9);
  EXPECT_NEAR(friction(m, Vector2(0.0, -1.0), Vector2(0.0, 10.0))[1], 0.08 + 0.2, 1e-9);
  EXPECT_NEAR(friction(m, Vector2(0.0, 1.0), Vector2(0.0, 10.0))[1], 0.08 + 0.2, 1e-9);
}

TEST(GeneralFiveBar, LimitsAndDrivesComeFromUrdfAndYaml) {
  const FiveBar m = general();
  EXPECT_EQ(m.limits.q_min, Vector2(0.0, -2.0));
  EXPECT_EQ(m.limits.q_max, Vector2(3.5, 2.0));
  EXPECT_EQ(m.limits.tau_continuous, Vector2(10.0, 10.0));
  EXPECT_EQ(m.limits.tau_peak, Vector2(10.0, 10.0));  // no peak_torque given: the continuous rating
  EXPECT_EQ(m.rotor_inertia, Vector2(0.002, 0.0025));
  EXPECT_EQ(m.torque_constant, Vector2(0.1, 0.1));
  EXPECT_EQ(m.gravity_world, Vector2(0.0, -1.7));
}

}  // namespace
}  // namespace backdrive::robots
