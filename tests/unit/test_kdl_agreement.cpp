// backdrive's robot models against orocos-kdl's general solvers on the
// equivalent open chains (tools/bench/kdl_chains.hpp, the benchmark's side by
// side): forward kinematics, Jacobian, mass matrix, Coriolis vector and gravity
// agree to 1e-9 over 1000 seeded configurations per robot (issue 12).
#include "bench_common.hpp"
#include "kdl_chains.hpp"

#include <gtest/gtest.h>

namespace {

using namespace backdrive;
using namespace backdrive::bench;

template <RobotModel M>
void expect_agreement(const M& m, const char* name) {
  const auto s = make_samples(m, 1000, 7);
  ASSERT_EQ(s.q.size(), 1000U) << name;
  auto k = make_kdl(m);
  const Disagreement d = disagreement(m, k, s.q, s.qd);
  EXPECT_LE(d.position, 1e-9) << name << ": forward kinematics";
  EXPECT_LE(d.jacobian, 1e-9) << name << ": Jacobian";
  EXPECT_LE(d.mass_matrix, 1e-9) << name << ": mass matrix\n" << mass_matrix(m, s.q[0]) << "\nKDL\n" << k.mass_matrix(s.q[0]) << "\ng " << gravity(m, s.q[0]).transpose() << " KDL " << k.gravity(s.q[0]).transpose();
  EXPECT_LE(d.coriolis, 1e-9) << name << ": Coriolis vector";
  EXPECT_LE(d.gravity, 1e-9) << name << ": gravity";
}

TEST(KdlAgreement, MitManusParallelogramAsTwoOpenChains) {
  expect_agreement(robots::load_five_bar(robot_yaml("manus.yaml")), "manus");
}
TEST(KdlAgreement, VerticalModuleAsAPrismaticChain) {
  expect_agreement(robots::load_screw_module(robot_yaml("vertical.yaml")), "vertical");
}
TEST(KdlAgreement, CbmMotusAsTwoPrismaticBars) {
  expect_agreement(robots::load_cartesian_belt(robot_yaml("motus.yaml")), "motus");
}
TEST(KdlAgreement, MitManusWithTheVerticalModule) {
  expect_agreement(robots::load_manus_vertical(robot_yaml("manus_vertical.yaml")), "manus_vertical");
}

// The comparison can fail: a model with a different forearm mass disagrees.
TEST(KdlAgreement, AChangedInertiaIsDetected) {
  auto m = robots::load_five_bar(robot_yaml("manus.yaml"));
  auto k = make_kdl(m);
  m.distal[0].mass *= 1.01;
  const auto s = make_samples(m, 50, 3);
  EXPECT_GT(disagreement(m, k, s.q, s.qd).mass_matrix, 1e-6);
}

}  // namespace
