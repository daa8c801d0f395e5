// The minimal-intervention controller's full-pose form (002 eq. 6-12, 15-17)
// on the 6-D rigid handle (robots/rigid_handle.hpp): seeded property tests
// over thousands of random hand poses, twists, targets and reference
// progress (the wrench finite, within the law's bounds and the safety
// stage's torque limits, nothing along ψ_z or about φ_z while ahead), the
// orientation channel turning a lagging hand about φ_z with its reference
// orientation and stiffness reported, the modes without the reach law, the
// config map (refused for a position task), and no allocation.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/trajectory/min_jerk.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>

using namespace backdrive;
using namespace backdrive::controllers;

namespace {

using robots::RigidHandle;
using Mic = MinimalIntervention<RigidHandle>;
namespace rh = robots::rigid_handle;

const RigidHandle& handle() {
  static const RigidHandle m = robots::load_model<RigidHandle>(std::filesystem::path(BACKDRIVE_SOURCE_DIR) /
                                                               "robots" / "rigid_handle.yaml");
  return m;
}

/// One tick's input with the handle at `pose` moving with `twist` ([v; ω], world).
ControlInput<6, 6> at(const Vector6& pose, const Vector6& twist, double t) {
  ControlInput<6, 6> in;
  in.time_s = t;
  in.period = Seconds(0.001);
  in.joint.position = pose;
  in.joint.velocity = jacobian(handle(), pose).inverse() * twist;
  in.task.position = forward_kinematics(handle(), pose);
  in.task.velocity = twist;
  in.x_ref = pose;
  return in;
}

/// The wrench [F; τ] the law's joint torques apply (gravity compensation off: τ = Jᵀ h).
Vector6 wrench(const ControlInput<6, 6>& in, const ControlOutput<6, 6>& out) {
  return jacobian(handle(), in.joint.position).transpose().inverse() * out.tau_joint;
}

Mic::Params params() {
  Mic::Params p;
  p.gravity_compensation = false;
  p.orientation_stiffness = {2.0, 50.0, 0.5, 0.02, 10.0};
  p.orientation_damping = {0.3, 0.1, 0.02, 0.0};  // along ≠ across: a swap shows
  p.max_torque_Nm = 3.0;
  return p;
}

/// The handle with joint limits below what the law may ask (20 N, 1 N·m): mic's torque scaling binds.
const RigidHandle& weak_handle() {
  static const RigidHandle m = [] {
    RigidHandle w = handle();
    for (int i = 0; i < 6; ++i) w.limits.tau_peak[i] = w.limits.tau_continuous[i] = i < 3 ? 20.0 : 1.0;
    return w;
  }();
  return m;
}

/// The turn R_t R_hᵀ from the hand to the target (002 eq. 6) by Eigen, independently of mic's own.
Eigen::AngleAxisd turn(const Vector6& hand, const Vector6& target) {
  return Eigen::AngleAxisd(Matrix3(rh::rotation(Vector3(target.tail<3>())) *
                                   rh::rotation(Vector3(hand.tail<3>())).transpose()));
}

Vector6 random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6 q;
  q.head<3>() = 0.3 * Vector3(u(rng), u(rng), u(rng));
  Vector3 axis(u(rng), u(rng), u(rng));
  axis = axis.norm() > 1e-6 ? Vector3(axis.normalized()) : Vector3::UnitX();
  q.tail<3>() = std::numbers::pi * std::fabs(u(rng)) * axis;  // |r| ≤ π: every orientation
  return q;
}

TEST(MicPose, PropertyRandomPosesTwistsTargetsAndReferenceProgress) {
  std::mt19937 rng(6066);
  std::uniform_real_distribution<double> u(-1.0, 1.0), when(0.06, 2.5);
  Mic::Params p = params();
  p.damping_ratio = 0.0;  // the axial damping behind is K_dz itself (no critical floor): checked exactly below
  int ahead_p = 0, ahead_o = 0, behind_p = 0, behind_o = 0, scaled = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vector6 start = random_pose(rng);
    Vector6 target = random_pose(rng);
    if (i % 97 == 0) target.tail<3>() = start.tail<3>();  // no turn: ϑ = 0 (eq. 8's 0/0)
    if (i % 89 == 0) target.head<3>() = start.head<3>();  // no travel
    if (i % 83 == 0) target.head<3>().setZero();           // eq. (4) with the hand near the origin
    Mic law(handle(), p), weak(weak_handle(), p);
    auto first = at(start, Vector6::Zero(), 0.0);
    first.move.active = true;
    first.move.from = start;
    first.move.to = target;
    first.move.move_time_s = 1.5;
    law.reset(first);
    (void)law.update(first);  // the move starts: both references from the start's distances
    weak.reset(first);
    (void)weak.update(first);
    // later (past the start's blend), the hand somewhere else, moving
    Vector6 twist;
    for (int j = 0; j < 6; ++j) twist[j] = (j < 3 ? 1.0 : 5.0) * u(rng);
    Vector6 hand = random_pose(rng);
    if (i % 7 == 0) hand = target;  // at the target pose
    const double t = when(rng);
    if (i % 3 == 1) {
      // inside both reference spheres (ahead): eq. (13)'s d_r and ϑ_r at t, from the start's distances
      const double left = 1.0 - min_jerk_profile(t / 1.5).s;
      const double d0 = (target.head<3>() - start.head<3>()).norm();
      const double a0 = Eigen::AngleAxisd(Matrix3(rh::rotation(Vector3(target.tail<3>())) *
                                                  rh::rotation(Vector3(start.tail<3>())).transpose()))
                            .angle();
      const Vector3 dir = Vector3(u(rng), u(rng), u(rng)).normalized();
      const Vector3 spin = Vector3(u(rng), u(rng), u(rng)).normalized();
      hand.head<3>() = target.head<3>() + 0.9 * std::fabs(u(rng)) * left * d0 * dir;
      hand.tail<3>() = rh::rotation_vector(Matrix3(Eigen::AngleAxisd(0.9 * std::fabs(u(rng)) * left * a0, spin) *
                                                   rh::rotation(Vector3(target.tail<3>()))));
    }
    auto in = at(hand, twist, t);
    in.move = first.move;
    const auto out = law.update(in);
    ASSERT_TRUE(out.tau_joint.allFinite()) << i;
    ASSERT_EQ(out.fault_bits, 0U) << i;
    ASSERT_TRUE(out.x_ref.allFinite() && out.stiffness.allFinite() && out.support_force.allFinite()) << i;
    const Vector6 h = wrench(in, out);
    ASSERT_LE(h.head<3>().norm(), p.max_force_N * (1.0 + 1e-9)) << i;
    ASSERT_LE(h.tail<3>().norm(), p.max_torque_Nm * (1.0 + 1e-9)) << i;
    // the weak handle: the same law scaled (direction kept) until no joint exceeds its peak
    const auto out_weak = weak.update(in);
    ASSERT_TRUE(out_weak.tau_joint.allFinite()) << i;
    for (int j = 0; j < 6; ++j) {
      ASSERT_LE(std::fabs(out_weak.tau_joint[j]), weak_handle().limits.torque_bound(j) * (1 + 1e-9)) << i;
    }
    const double ratio = out_weak.tau_joint.norm() / std::max(1e-300, out.tau_joint.norm());
    if (ratio < 1.0 - 1e-9) {
      ++scaled;
      ASSERT_NEAR((out_weak.tau_joint - ratio * out.tau_joint).norm(), 0.0, 1e-9 * (1.0 + out.tau_joint.norm())) << i;
    }
    const bool unlimited = h.head<3>().norm() < p.max_force_N * (1 - 1e-9) && h.tail<3>().norm() < p.max_torque_Nm * (1 - 1e-9);
    // 002 eq. (15) along ψ_z and about φ_z: nothing while ahead (K_da = 0); behind,
    // K e + K_dz(e)(ẋ_r − ẋ), K_dz blended in over the fade, with the axes computed here
    const double d_h = (target.head<3>() - hand.head<3>()).norm();
    const mic::Reference ref_p = law.reference().reference();
    const double d_r = ref_p.distance;
    const Eigen::AngleAxisd e = turn(hand, target);
    const mic::Reference ref_o = law.orientation_reference().reference();
    const double a_r = ref_o.distance;
    if (d_h > 1e-6) {
      const Vector3 psi_z = (target.head<3>() - hand.head<3>()) / d_h;
      if (d_h <= d_r) {
        ++ahead_p;
        ASSERT_NEAR(h.head<3>().dot(psi_z), 0.0, 1e-9 * (1.0 + h.norm())) << "force along ψ_z while ahead, " << i;
      } else if (unlimited) {
        ++behind_p;
        const double lag = d_h - d_r, w = std::min(1.0, lag / p.damping.fade);
        const double expect = law.stiffness() * lag + w * p.damping.along * (ref_p.approach_speed - twist.head<3>().dot(psi_z));
        ASSERT_NEAR(h.head<3>().dot(psi_z), expect, 1e-9 * (1.0 + std::fabs(expect))) << i;
      }
    }
    if (e.angle() > 1e-6 && e.angle() < std::numbers::pi - 1e-6) {
      const Vector3 phi_z = e.axis();
      const double about = h.tail<3>().dot(phi_z);
      if (e.angle() <= a_r) {
        ++ahead_o;
        ASSERT_NEAR(about, 0.0, 1e-9 * (1.0 + h.norm())) << "torque about φ_z while ahead, " << i;
      } else if (unlimited) {
        ++behind_o;
        const double lag = e.angle() - a_r, w = std::min(1.0, lag / p.orientation_damping.fade);
        const double expect = law.orientation_stiffness() * lag +
                              w * p.orientation_damping.along * (ref_o.approach_speed - twist.tail<3>().dot(phi_z));
        ASSERT_NEAR(about, expect, 1e-8 * (1.0 + std::fabs(expect))) << i;
        // across φ_z: the medium, −K_d⊥ ω_⊥
        const Vector3 w_across = twist.tail<3>() - twist.tail<3>().dot(phi_z) * phi_z;
        ASSERT_NEAR((h.tail<3>() - about * phi_z + p.orientation_damping.across * w_across).norm(), 0.0,
                    1e-8 * (1.0 + h.norm()))
            << i;
      }
    }
  }
  EXPECT_GT(ahead_p, 300);
  EXPECT_GT(ahead_o, 300);
  EXPECT_GT(behind_p, 300);
  EXPECT_GT(behind_o, 300);
  EXPECT_GT(scaled, 300);
}

TEST(MicPose, ALaggingOrientationIsTurnedAboutPhiZTowardTheTarget) {
  Mic law(handle(), params());
  // The hand turned 90° about x; the target is the hand turned a further 1 rad (57°) about a
  // world axis that is none of the hand's own (in its frame it is R_hᵀ·axis): eq. (6)'s order,
  // the world frame of φ_z and of ω, and the side the reference turns on all show.
  const Vector3 axis = Vector3(0.3, 0.8, 0.5).normalized();
  const Matrix3 r_hand = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3::UnitX()).toRotationMatrix();
  Vector6 hand = Vector6::Zero();
  hand.tail<3>() = rh::rotation_vector(r_hand);
  Vector6 target = Vector6::Zero();
  target.head<3>() = Vector3(0.1, 0.0, 0.0);
  target.tail<3>() = rh::rotation_vector(Matrix3(Eigen::AngleAxisd(1.0, axis) * r_hand));
  auto in = at(hand, Vector6::Zero(), 0.0);
  in.move.active = true;
  in.move.from = hand;
  in.move.to = target;
  in.move.move_time_s = 1.0;
  law.reset(in);
  (void)law.update(in);
  EXPECT_NEAR(law.orientation_reference().start_distance(), 1.0, 1e-9);
  // half-way in time the hand has not turned (nor moved): it lags both references
  ControlOutput<6, 6> out;
  for (double t = 0.001; t <= 0.5 + 1e-9; t += 0.001) {
    in.time_s = t;
    out = law.update(in);
  }
  const Vector6 h = wrench(in, out);
  const Vector3 tau = h.tail<3>();
  EXPECT_GT(tau.dot(axis), 0.05) << "turned toward the target, about φ_z";
  EXPECT_LT((tau - tau.dot(axis) * axis).norm(), 1e-9) << "nothing across φ_z at rest";
  EXPECT_GT(h.head<3>().x(), 1.0) << "and pushed toward it";
  EXPECT_GT(law.orientation_stiffness(), params().orientation_stiffness.initial) << "002 eq. (17) for ϑ";
  // the reference orientation lies on the way: ϑ_r from the target, ϑ_h − ϑ_r from the hand, about φ_z
  const double a_r = law.orientation_reference().reference().distance;
  EXPECT_NEAR(a_r, 0.5, 1e-3);
  const Matrix3 r_ref = rh::rotation(Vector3(out.x_ref.tail<3>()));
  EXPECT_LT((r_ref - Eigen::AngleAxisd(1.0 - a_r, axis) * r_hand).norm(), 1e-9)
      << "the hand turned by 1 − ϑ_r about the world axis";
  EXPECT_NEAR(out.stiffness.tail<3>().sum(), law.orientation_stiffness(), 1e-9);  // K_ϑ φ_z φ_zᵀ's diagonal
  EXPECT_NEAR((out.support_force.tail<3>() - tau).norm(), 0.0, 1e-9);
  // a hand already turned past the reference is left alone about φ_z
  auto turned = in;
  turned.joint.position.tail<3>() = rh::rotation_vector(Matrix3(Eigen::AngleAxisd(0.8, axis) * r_hand));
  turned.task.position = turned.joint.position;
  const Vector6 h2 = wrench(turned, law.update(turned));
  EXPECT_NEAR(h2.tail<3>().dot(axis), 0.0, 1e-9);
}

TEST(MicPose, FreeConstrainedAndTrackingModesDampTheOrientationOnly) {
  for (int mode = 0; mode < 3; ++mode) {
    Mic law(handle(), params());
    Vector6 twist = Vector6::Zero();
    twist.tail<3>() = Vector3(1.0, -2.0, 0.5);  // ω, world: at this pose ṙ = J_l⁻¹ ω differs from it
    Vector6 pose = Vector6::Zero();
    pose.tail<3>() = Vector3(1.2, 0.3, -0.4);
    auto in = at(pose, twist, 0.0);
    in.move.active = mode > 0;
    in.move.constrained = mode == 1;
    in.move.moving_target = mode == 2;
    in.move.from = pose;
    in.move.to = pose;
    in.move.to.tail<3>() = Vector3(0.5, 0.0, 0.0);
    law.reset(in);
    ControlOutput<6, 6> out;
    for (double t = 0.0; t <= 0.2; t += 0.001) {
      in.time_s = t;
      out = law.update(in);
    }
    const Vector6 h = wrench(in, out);
    EXPECT_NEAR((h.tail<3>() + params().orientation_damping.across * twist.tail<3>()).norm(), 0.0, 1e-9)
        << "mode " << mode << ": the viscous medium −K_d⊥ ω";
  }
}

TEST(MicPose, ConfigMapTheRobotFileAndAPositionTaskRefusesTheOrientationKeys) {
  const auto file = std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "rigid_handle.yaml";
  const auto cfg = load_controller_config(file);
  const auto p = Mic::Params::from_config(cfg);
  EXPECT_GT(p.orientation_stiffness.initial, 0.0);
  EXPECT_GT(p.max_torque_Nm, 0.0);
  EXPECT_TRUE(p.weight.enabled);
  ASSERT_NE(make_controller("mic", cfg, handle(), 1), nullptr);
  ASSERT_NE(make_safety("mic", cfg, handle()), nullptr);
  ControllerConfig c;
  c.file = "robot.yaml";
  c.set("mic", "orientation_stiffness_gain", "20");
  c.set("mic", "max_torque_Nm", "2");
  const auto q = Mic::Params::from_config(c);
  EXPECT_DOUBLE_EQ(q.orientation_stiffness.gain, 20.0);
  EXPECT_DOUBLE_EQ(q.max_torque_Nm, 2.0);
  try {
    (void)MinimalIntervention<robots::FiveBar>::Params::from_config(c);
    ADD_FAILURE() << "a planar robot took the orientation keys";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "robot.yaml");
    EXPECT_NE(std::string(e.what()).find("6-D"), std::string::npos) << e.what();
  }
  ControllerConfig bad;
  bad.set("mic", "orientation_stiffness_initial", "50");  // above its max (10)
  EXPECT_THROW((void)Mic::Params::from_config(bad), ConfigError);
}

TEST(MicPose, UpdateAllocatesNothingAndNeverReturnsNaN) {
  Mic law(handle(), Mic::Params{});
  std::mt19937 rng(7);
  auto in = at(Vector6::Zero(), Vector6::Zero(), 0.0);
  law.reset(in);
  const long before = ctl_test::g_allocations;
  for (int n = 0; n < 5000; ++n) {
    in = at(random_pose(rng), Vector6::Constant(0.1 * std::sin(n * 0.01)), n * 0.001);
    in.move.active = n % 700 < 500;
    in.move.constrained = n % 2100 >= 1400;
    in.move.to = n % 1400 < 700 ? Vector6::Constant(0.2) : Vector6::Zero();
    if (n % 1000 == 999) in.task.position[4] = std::numeric_limits<double>::quiet_NaN();
    const auto out = law.update(in);
    ASSERT_TRUE(out.tau_joint.allFinite()) << n;
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
}

}  // namespace
