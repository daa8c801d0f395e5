// The back-wall minimum-jerk channel (000 eq. 8-10; controllers/channel.hpp):
// each region of the slot frame in isolation on the shipped robot models
// (000's MIT-MANUS, the vertical module for the 1-axis form, MANUS with the
// vertical module for the 3-axis form): no axial force at all between the wall
// and the target whatever the axial velocity, k_bw and the relative damping
// behind the wall, k beyond the target, −k e − b v⊥ across the axis with the
// task's k overriding the configured one (NaN: the configured), a spring to
// the reference without a move, τ = Jᵀ F (+ g), no NaN from finite states,
// no allocation in update(), and the `controller: channel:` map.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"

#include "backdrive/analysis/clock.hpp"
#include "backdrive/controllers/channel.hpp"
#include "backdrive/controllers/factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/tasks.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

using namespace backdrive;
using namespace backdrive::controllers;

namespace {

std::filesystem::path robot(const char* name) {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / name;
}

const robots::FiveBar& manus() {
  static const robots::FiveBar m = robots::load_model<robots::FiveBar>(robot("manus_000.yaml"));
  return m;
}
const robots::ScrewModule& screw() {
  static const robots::ScrewModule m = robots::load_model<robots::ScrewModule>(robot("vertical.yaml"));
  return m;
}
const robots::ManusVertical& manus3() {
  static const robots::ManusVertical m = robots::load_model<robots::ManusVertical>(robot("manus_vertical.yaml"));
  return m;
}

/// The input of a handle at p moving at v (joints from the inverse kinematics), reference (x0, xd0), move from → to.
template <class M>
ControlInput<M::kDof, M::kTaskDim> state(const M& model, const Vector<M::kTaskDim>& p, const Vector<M::kTaskDim>& v,
                                         const Vector<M::kTaskDim>& x0, const Vector<M::kTaskDim>& xd0,
                                         const Vector<M::kTaskDim>& from, const Vector<M::kTaskDim>& to) {
  ControlInput<M::kDof, M::kTaskDim> in;
  const auto ik = inverse_kinematics(model, p);
  EXPECT_TRUE(ik.ok);
  in.joint.position = ik.q;
  in.joint.velocity = jacobian(model, ik.q).inverse() * v;
  in.task.position = forward_kinematics(model, ik.q);
  in.task.velocity = v;
  in.x_ref = x0;
  in.xd_ref = xd0;
  in.move.active = true;
  in.move.from = from;
  in.move.to = to;
  in.move.move_time_s = 2.0;
  return in;
}

using Manus = BackWallChannel<robots::FiveBar>;

Manus::Params manus_params() {
  Manus::Params p;  // the defaults: k 200, k_bw 1000, b 20
  return p;
}

// A diagonal move (P1 → the target 135° round from P2) so the slot frame is not the world's.
const Vector2 kFrom(0.0, 0.5792);
const Vector2 kU = Vector2(-1.0, -1.0).normalized();
const Vector2 kPerp(-kU.y(), kU.x());
constexpr double kL = 0.14;
const Vector2 kTo = kFrom + kL * kU;

}  // namespace

TEST(Channel, NoAxialForceBetweenWallAndTargetForAnyAxialVelocity) {
  Manus law(manus(), manus_params());
  const double wall = 0.03;
  for (double x : {wall, 0.031, 0.06, 0.1, kL}) {
    for (double vax : {-0.8, -0.1, 0.0, 0.05, 0.3, 1.2}) {
      SCOPED_TRACE("x " + std::to_string(x) + " v " + std::to_string(vax));
      auto in = state(manus(), Vector2(kFrom + x * kU), Vector2(vax * kU), Vector2(kFrom + wall * kU),
                      Vector2(0.07 * kU), kFrom, kTo);
      // the handle exactly on the axis: the inverse kinematics round trip leaves ~1e-16 m
      in.task.position = kFrom + x * kU;
      const auto f = law.forces(in);
      EXPECT_EQ(f.region, ChannelRegion::kBetween);
      EXPECT_EQ(f.axial, Vector2::Zero());  // exactly: not even damping
      EXPECT_EQ(f.axial_stiffness, 0.0);
      EXPECT_NEAR(f.perpendicular.norm(), 0.0, 1e-12);
      const auto out = law.update(in);
      EXPECT_EQ(out.support_force, Vector2::Zero());
      // what reaches the handle along the axis: J⁻ᵀ τ · u (manus_000 has no gravity: the table bears it)
      EXPECT_NEAR(endpoint_force(manus(), in.joint.position, out.tau_joint).dot(kU), 0.0, 1e-9);
      // stiffness: k across, 0 along, in the world diagonal
      const Vector2 expect = Vector2::Constant(200.0) - 200.0 * kU.cwiseProduct(kU);
      EXPECT_NEAR((out.stiffness - expect).norm(), 0.0, 1e-9);
    }
  }
}

TEST(Channel, BehindTheWallPushesWithKbwAndRelativeDamping) {
  Manus law(manus(), manus_params());
  const double x = 0.02, wall = 0.05, xd_wall = 0.1, vax = 0.03;
  auto in = state(manus(), Vector2(kFrom + x * kU), Vector2(vax * kU), Vector2(kFrom + wall * kU),
                  Vector2(xd_wall * kU), kFrom, kTo);
  in.task.position = kFrom + x * kU;
  const auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBehindWall);
  const double expect = 1000.0 * (wall - x) + 20.0 * (xd_wall - vax);  // 30 + 1.4 N
  EXPECT_NEAR(f.axial.dot(kU), expect, 1e-9);
  EXPECT_NEAR((f.axial - expect * kU).norm(), 0.0, 1e-9);
  const auto out = law.update(in);
  EXPECT_NEAR((out.support_force - expect * kU).norm(), 0.0, 1e-9);
  EXPECT_NEAR(endpoint_force(manus(), in.joint.position, out.tau_joint).dot(kU), expect, 1e-6);
  EXPECT_DOUBLE_EQ(f.axial_stiffness, 1000.0);
  const Vector2 diag = Vector2::Constant(200.0) + (1000.0 - 200.0) * kU.cwiseProduct(kU);
  EXPECT_NEAR((out.stiffness - diag).norm(), 0.0, 1e-9);
  // k_bw is constant: the task's aim stiffness does not change the wall
  in.move.aim_stiffness = 50.0;
  EXPECT_NEAR(law.forces(in).axial.dot(kU), expect, 1e-9);
}

TEST(Channel, BeyondTheTargetKHoldsAndDampsOnlyThere) {
  Manus law(manus(), manus_params());
  const double over = 0.01, vax = 0.05;
  auto in = state(manus(), Vector2(kTo + over * kU), Vector2(vax * kU), kTo, Vector2::Zero(), kFrom, kTo);
  in.task.position = kTo + over * kU;
  const auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBeyond);
  EXPECT_NEAR(f.axial.dot(kU), -200.0 * over - 20.0 * vax, 1e-9);
  EXPECT_EQ(law.update(in).support_force, Vector2::Zero());  // a hold, not the wall's assistance
  // the progressive k sets the stop (000 eq. 10 uses k beyond the target, not k_bw)
  in.move.aim_stiffness = 400.0;
  EXPECT_NEAR(law.forces(in).axial.dot(kU), -400.0 * over - 20.0 * vax, 1e-9);
}

TEST(Channel, PerpendicularRestoresWithKAndTheTasksOverride) {
  Manus law(manus(), manus_params());
  const double e = 0.01, vp = 0.02;
  auto in = state(manus(), Vector2(kFrom + 0.07 * kU + e * kPerp), Vector2(0.1 * kU + vp * kPerp),
                  Vector2(kFrom + 0.03 * kU), Vector2(0.05 * kU), kFrom, kTo);
  in.task.position = kFrom + 0.07 * kU + e * kPerp;
  auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBetween);
  EXPECT_EQ(f.axial, Vector2::Zero());
  EXPECT_NEAR((f.perpendicular - (-200.0 * e - 20.0 * vp) * kPerp).norm(), 0.0, 1e-9);
  in.move.aim_stiffness = 500.0;  // the progressive algorithm's k
  f = law.forces(in);
  EXPECT_DOUBLE_EQ(f.aim_stiffness, 500.0);
  EXPECT_NEAR((f.perpendicular - (-500.0 * e - 20.0 * vp) * kPerp).norm(), 0.0, 1e-9);
  EXPECT_NEAR(law.update(in).stiffness.sum(), 500.0, 1e-9);  // trace of k(I − uuᵀ) on two axes
  in.move.aim_stiffness = std::numeric_limits<double>::quiet_NaN();  // NaN: the law's own
  EXPECT_DOUBLE_EQ(law.forces(in).aim_stiffness, 200.0);
  in.move.aim_stiffness = -3.0;  // not a stiffness: the law's own
  EXPECT_DOUBLE_EQ(law.forces(in).aim_stiffness, 200.0);
  in.move.aim_stiffness = std::numeric_limits<double>::infinity();
  EXPECT_DOUBLE_EQ(law.forces(in).aim_stiffness, 200.0);
  in.move.aim_stiffness = 1e9;  // clamped to the Params range
  EXPECT_DOUBLE_EQ(law.forces(in).aim_stiffness, Manus::kMaxStiffness);
  in.move.aim_stiffness = 0.0;  // a valid k: no aim guidance
  f = law.forces(in);
  EXPECT_NEAR((f.perpendicular - (-20.0 * vp) * kPerp).norm(), 0.0, 1e-9);
}

TEST(Channel, WithoutAMoveItIsASpringToTheReference) {
  Manus law(manus(), manus_params());
  const Vector2 p = kFrom + Vector2(0.01, -0.02), v(0.03, 0.01), x0 = kFrom, xd0(0.0, 0.02);
  auto in = state(manus(), p, v, x0, xd0, kFrom, kTo);
  in.task.position = p;
  const Vector2 spring = 200.0 * (x0 - p) + 20.0 * (xd0 - v);
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant);
    in.move.active = variant != 0;
    in.move.to = variant == 1 ? Vector2(kFrom + Vector2(1e-10, 0.0)) : kTo;  // from == to within 1e-9: no move
    if (variant == 2) in.move.from = Vector2(std::numeric_limits<double>::quiet_NaN(), 0.0);  // a broken move
    const auto f = law.forces(in);
    EXPECT_EQ(f.region, ChannelRegion::kNoMove);
    EXPECT_NEAR((f.total - spring).norm(), 0.0, 1e-12);
    const auto out = law.update(in);
    EXPECT_EQ(out.fault_bits, kFaultNone);
    EXPECT_EQ(out.stiffness, Vector2::Constant(200.0));
    EXPECT_NEAR((out.tau_joint - jacobian(manus(), in.joint.position).transpose() * spring).norm(), 0.0, 1e-12);
    in.move.from = kFrom;
  }
}

TEST(Channel, OneAxisFormOnTheVerticalModule) {
  using L = BackWallChannel<robots::ScrewModule>;
  L law(screw(), L::Params{});
  const Vector1 from(0.18), to(0.28);  // up 10 cm
  // behind the wall
  auto in = state(screw(), Vector1(0.19), Vector1(0.02), Vector1(0.2), Vector1(0.05), from, to);
  auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBehindWall);
  EXPECT_NEAR(f.total[0], 1000.0 * 0.01 + 20.0 * 0.03, 1e-9);
  EXPECT_EQ(f.perpendicular[0], 0.0);  // one axis: no perpendicular part
  auto out = law.update(in);
  EXPECT_NEAR(out.tau_joint[0],
              (jacobian(screw(), in.joint.position).transpose() * f.total + gravity(screw(), in.joint.position))[0],
              1e-12);
  EXPECT_DOUBLE_EQ(out.stiffness[0], 1000.0);
  // between: none, whatever the velocity
  for (double v : {-0.5, 0.0, 0.5}) {
    in = state(screw(), Vector1(0.25), Vector1(v), Vector1(0.2), Vector1(0.05), from, to);
    f = law.forces(in);
    EXPECT_EQ(f.region, ChannelRegion::kBetween);
    EXPECT_EQ(f.total[0], 0.0);
    EXPECT_DOUBLE_EQ(law.update(in).tau_joint[0], gravity(screw(), in.joint.position)[0]);  // g(q) only
  }
  // beyond
  in = state(screw(), Vector1(0.29), Vector1(0.1), to, Vector1(0.0), from, to);
  EXPECT_NEAR(law.forces(in).total[0], -200.0 * 0.01 - 20.0 * 0.1, 1e-9);
  // a move downwards: the axis flips
  in = state(screw(), Vector1(0.17), Vector1(0.0), Vector1(0.15), Vector1(-0.05), from, Vector1(0.08));
  f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBehindWall);
  EXPECT_NEAR(f.total[0], -(1000.0 * 0.02 + 20.0 * 0.05), 1e-9);
}

TEST(Channel, ThreeAxisFormPerpendicularIsTheComplement) {
  using L = BackWallChannel<robots::ManusVertical>;
  L law(manus3(), L::Params{});
  const Vector3 from(0.0, 0.5792, 0.18);
  const Vector3 u = Vector3(1.0, -1.0, 0.0).normalized();
  const Vector3 to = from + 0.14 * u;
  const Vector3 n1 = Vector3(1.0, 1.0, 0.0).normalized();  // horizontal, across
  const Vector3 n2 = Vector3::UnitZ();                    // vertical, across
  const Vector3 p = from + 0.08 * u + 0.01 * n1 - 0.02 * n2;
  const Vector3 v = 0.2 * u + 0.03 * n1 + 0.01 * n2;
  auto in = state(manus3(), p, v, Vector3(from + 0.05 * u), Vector3(0.1 * u), from, to);
  in.task.position = p;
  const auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBetween);
  EXPECT_EQ(f.axial, Vector3::Zero());
  const Vector3 expect = -200.0 * (0.01 * n1 - 0.02 * n2) - 20.0 * (0.03 * n1 + 0.01 * n2);
  EXPECT_NEAR((f.perpendicular - expect).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.perpendicular.dot(u), 0.0, 1e-12);
  const auto out = law.update(in);
  const Vector3 tau_expect =
      jacobian(manus3(), in.joint.position).transpose() * f.total + gravity(manus3(), in.joint.position);
  EXPECT_NEAR((out.tau_joint - tau_expect).norm(), 0.0, 1e-12);
  EXPECT_GT(gravity(manus3(), in.joint.position).norm(), 0.0);  // the gravity term is really there
  // world diagonal of k(I − uuᵀ): z is wholly across, x and y half
  EXPECT_NEAR(out.stiffness[2], 200.0, 1e-9);
  EXPECT_NEAR(out.stiffness[0], 100.0, 1e-9);
  EXPECT_NEAR(out.stiffness[1], 100.0, 1e-9);
  // without gravity compensation: Jᵀ F alone
  L::Params np;
  np.gravity_compensation = false;
  L bare(manus3(), np);
  EXPECT_NEAR((bare.update(in).tau_joint - jacobian(manus3(), in.joint.position).transpose() * f.total).norm(), 0.0,
              1e-12);
}

TEST(Channel, NoNaNFromRandomFiniteStates) {
  Manus law(manus(), manus_params());
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const robots::FiveBar& m = manus();
  int faults = 0;
  for (int n = 0; n < 5000; ++n) {
    ControlInput<2, 2> in;
    in.joint.position << 0.5 * 3.14159 * (1.0 + uni(rng)), 0.5 * 3.14159 * (1.0 + uni(rng));
    in.joint.velocity << 5.0 * uni(rng), 5.0 * uni(rng);
    in.task.position = forward_kinematics(m, in.joint.position);
    in.task.velocity = jacobian(m, in.joint.position) * in.joint.velocity;
    in.x_ref = kFrom + 0.3 * Vector2(uni(rng), uni(rng));
    in.xd_ref = Vector2(uni(rng), uni(rng));
    in.move.active = n % 7 != 0;
    in.move.from = kFrom + 0.2 * Vector2(uni(rng), uni(rng));
    // some moves vanishingly short, some tiny, most ordinary
    const double len = n % 11 == 0 ? 1e-12 : (n % 13 == 0 ? 1e-8 : 0.2 * std::abs(uni(rng)));
    in.move.to = in.move.from + len * Vector2(uni(rng), uni(rng));
    in.move.aim_stiffness = n % 3 == 0 ? std::numeric_limits<double>::quiet_NaN() : 1000.0 * uni(rng);
    const auto out = law.update(in);
    ASSERT_TRUE(out.tau_joint.allFinite()) << n;
    ASSERT_TRUE(out.stiffness.allFinite()) << n;
    ASSERT_TRUE(out.support_force.allFinite()) << n;
    ASSERT_TRUE((out.stiffness.array() >= 0.0).all()) << n;
    faults += out.fault_bits != kFaultNone;
  }
  EXPECT_EQ(faults, 0);
}

TEST(Channel, NonFiniteStateGivesZeroTorqueAndTheNaNFault) {
  Manus law(manus(), manus_params());
  auto in = state(manus(), Vector2(kFrom + 0.02 * kU), Vector2::Zero(), Vector2(kFrom + 0.05 * kU), Vector2::Zero(),
                  kFrom, kTo);
  in.task.velocity[0] = std::numeric_limits<double>::quiet_NaN();
  const auto out = law.update(in);
  EXPECT_EQ(out.tau_joint, Vector2::Zero());
  EXPECT_NE(out.fault_bits & kFaultNaN, 0U);
  EXPECT_TRUE(out.support_force.allFinite());
}

TEST(Channel, FollowsTheClockTasksWall) {
  // The clock task hands the law its move and its wall: waiting at the start, the wall is at x = 0.
  analysis::ClockSpec spec;
  spec.centre << kFrom.x(), kFrom.y(), 0.0;
  spec.centre_size = 2;
  spec.initiation_speed_fraction = 0.4;
  spec.initiation_timeout_s = 1.0;
  spec.move_time_s = 2.0;
  runtime::ClockTask<2, 2> task(spec);
  auto in = state(manus(), kFrom, Vector2::Zero(), kFrom, Vector2::Zero(), kFrom, kFrom);
  in.move = {};
  task.reset(in);
  TaskReference<2> ref;
  task.update(in, ref);
  in.x_ref = ref.x;
  in.xd_ref = ref.xd;
  in.move = ref.move;
  EXPECT_TRUE(in.move.active);
  Manus law(manus(), manus_params());
  in.task.position = kFrom + 0.005 * (in.move.to - in.move.from).normalized();
  const auto f = law.forces(in);
  EXPECT_EQ(f.region, ChannelRegion::kBetween);  // ahead of the waiting wall
  EXPECT_NEAR(f.x_wall, 0.0, 1e-12);
  EXPECT_NEAR(f.length, spec.radius, 1e-12);
}

TEST(Channel, UpdateAllocatesNothing) {
  Manus law(manus(), manus_params());
  auto in = state(manus(), Vector2(kFrom + 0.02 * kU), Vector2::Zero(), Vector2(kFrom + 0.05 * kU), Vector2::Zero(),
                  kFrom, kTo);
  law.reset(in);
  const long before = ctl_test::g_allocations;
  double sink = 0.0;
  for (int n = 0; n < 10000; ++n) {
    in.task.position = kFrom + (0.16 * std::sin(n * 0.01)) * kU + 0.01 * std::cos(n * 0.03) * kPerp;
    in.move.aim_stiffness = n % 2 == 0 ? 150.0 : std::numeric_limits<double>::quiet_NaN();
    in.move.active = n % 5 != 0;
    sink += law.update(in).tau_joint[1];
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(Channel, ConfigMapAndTheTable) {
  bool listed = false;
  for (const auto& name : law_names()) listed |= name == "channel";
  EXPECT_TRUE(listed);
  ControllerConfig cfg;
  cfg.file = "robot.yaml";
  cfg.set("channel", "aim_stiffness", "150");
  cfg.set("channel", "back_wall_stiffness", "1500");
  cfg.set("channel", "damping", "25");
  cfg.set("channel", "gravity_compensation", "false");
  const auto p = Manus::Params::from_config(cfg);
  EXPECT_DOUBLE_EQ(p.aim_stiffness, 150.0);
  EXPECT_DOUBLE_EQ(p.back_wall_stiffness, 1500.0);
  EXPECT_DOUBLE_EQ(p.damping, 25.0);
  EXPECT_FALSE(p.gravity_compensation);
  EXPECT_FALSE(law_adds_gravity<robots::FiveBar>("channel", cfg));
  auto law = make_controller("channel", cfg, manus(), 1);  // in its passivity layer
  ASSERT_NE(law, nullptr);
  auto safety = make_safety("channel", cfg, manus());
  ASSERT_NE(safety, nullptr);
  for (const char* field : {"aim_stiffness", "back_wall_stiffness", "damping"}) {
    // a fresh config each time: only the one bad field in it
    ControllerConfig bad;
    bad.file = "robot.yaml";
    bad.set("channel", field, "-1");
    try {
      (void)Manus::Params::from_config(bad);
      ADD_FAILURE() << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "robot.yaml");
      EXPECT_EQ(e.element(), std::string("controller.channel.") + field);
    }
  }
  ControllerConfig unknown;
  unknown.set("channel", "stiffness", "100");
  EXPECT_THROW((void)Manus::Params::from_config(unknown), ConfigError);
}
