// The minimal-intervention controller (002 eq. 2-24; controllers/minimal_intervention.hpp):
// the reference distance in both forms (13)/(14), the adaptive stiffness (17)
// against its closed-form rates, the support of (15) in each region, the
// degenerate cases 002 leaves open (the hand at the target, eq. 4 at the
// origin, eq. 8 at ϑ = 0 and ϑ = π), seeded property tests over thousands of
// random states, and the law on 000's MIT-MANUS (a switch never steps the
// force, no allocation, the `controller: mic:` map); the arm-weight support
// of eq. (18)-(23) on its own and in the law on MIT-MANUS with the vertical module.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/robots/load.hpp"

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

const robots::FiveBar& manus() {
  static const robots::FiveBar m = robots::load_model<robots::FiveBar>(
      std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "manus_000.yaml");
  return m;
}

// ---- the reference distance, 002 eq. (13) and (14)

TEST(MicReference, FeedForwardIsTheQuinticAndItsApproachSpeed) {
  mic::DistanceReference r(mic::ReferenceForm::kFeedForward);
  const double d0 = 0.14, t0 = 2.0, tf = 4.0;
  r.start(d0, t0, tf);
  EXPECT_DOUBLE_EQ(r.advance(t0).distance, d0);
  EXPECT_DOUBLE_EQ(r.advance(t0).approach_speed, 0.0);
  EXPECT_NEAR(r.advance(3.0).distance, 0.5 * d0, 1e-15);
  EXPECT_NEAR(r.advance(3.0).approach_speed, 1.875 * d0 / (tf - t0), 1e-12);  // the peak, 15/8 d0/T
  EXPECT_DOUBLE_EQ(r.advance(tf).distance, 0.0);
  EXPECT_DOUBLE_EQ(r.advance(tf + 1.0).approach_speed, 0.0);
  // the approach speed is −ḋ_r (the eq. 12 convention), never negative
  for (double t = t0 + 0.01; t < tf - 0.01; t += 0.05) {
    const double h = 1e-6;
    mic::DistanceReference a = r;
    const double numeric = -(a.advance(t + h).distance - r.advance(t - h).distance) / (2.0 * h);
    EXPECT_NEAR(r.advance(t).approach_speed, numeric, 1e-7) << t;
    EXPECT_GE(r.advance(t).approach_speed, 0.0);
  }
}

TEST(MicReference, FeedbackFormFollowsTheClosedFormUnperturbed) {
  const double dt = 0.001, d0 = 0.2, t0 = 0.5, tf = 2.0;
  mic::DistanceReference ff(mic::ReferenceForm::kFeedForward, dt), fb(mic::ReferenceForm::kFeedback, dt);
  ff.start(d0, t0, tf);
  fb.start(d0, t0, tf);
  double worst = 0.0, worst_speed = 0.0;
  for (int k = 0; k <= 2000; ++k) {
    const double t = t0 + k * dt;
    const auto a = ff.advance(t);
    const auto b = fb.advance(t);
    worst = std::max(worst, std::fabs(a.distance - b.distance));
    worst_speed = std::max(worst_speed, std::fabs(a.approach_speed - b.approach_speed));
  }
  EXPECT_LT(worst, 1e-6 * d0);
  EXPECT_LT(worst_speed, 1e-4 * d0);
  EXPECT_NEAR(fb.reference().distance, 0.0, 1e-12);
  EXPECT_EQ(fb.reference().approach_speed, 0.0);
}

TEST(MicReference, BadStartsGiveAZeroReferenceNotANaN) {
  mic::DistanceReference r;
  r.start(std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0);
  EXPECT_EQ(r.advance(0.5).distance, 0.0);
  r.start(0.1, 1.0, 1.0);  // no time: a 1 ms move
  EXPECT_TRUE(std::isfinite(r.advance(1.0005).distance));
  EXPECT_EQ(r.advance(2.0).distance, 0.0);
}

// ---- the adaptive stiffness, 002 eq. (17)

TEST(MicStiffness, RisesByK0TimesTheLagAndDecaysByEta) {
  mic::AdaptiveStiffnessParams p{100.0, 25000.0, 0.5, 0.005, 1000.0};
  const double dt = 0.001;
  // behind by more than ε: K ← (1 − η_p) K + K_0 |e|, η_p = 0.5·dt, K_0 = 25000·dt
  EXPECT_DOUBLE_EQ(mic::adapt_stiffness(100.0, 0.01, dt, p), (1.0 - 0.5 * dt) * 100.0 + 25000.0 * dt * 0.01);
  // within ε (and ahead): decay only
  EXPECT_DOUBLE_EQ(mic::adapt_stiffness(100.0, 0.004, dt, p), (1.0 - 0.5 * dt) * 100.0);
  EXPECT_DOUBLE_EQ(mic::adapt_stiffness(100.0, -0.05, dt, p), (1.0 - 0.5 * dt) * 100.0);
  // the fixed point of a constant lag e: K* = gain·|e|/decay (here 500 N/m for 1 cm), below the bound
  double k = 100.0;
  for (int i = 0; i < 40000; ++i) k = mic::adapt_stiffness(k, 0.01, dt, p);
  EXPECT_NEAR(k, 25000.0 * 0.01 / 0.5, 0.5);
  // and the bound holds
  for (int i = 0; i < 40000; ++i) k = mic::adapt_stiffness(k, 0.1, dt, p);
  EXPECT_DOUBLE_EQ(k, 1000.0);
  // non-finite inputs: no NaN
  EXPECT_TRUE(std::isfinite(mic::adapt_stiffness(std::numeric_limits<double>::quiet_NaN(), 0.01, dt, p)));
  EXPECT_DOUBLE_EQ(mic::adapt_stiffness(200.0, std::numeric_limits<double>::infinity(), dt, p), 200.0);
}

// ---- the support, 002 eq. (15)-(16)

constexpr mic::AxisDamping kDamping{10.0, 8.0, 0.002};

TEST(MicSupport, AheadOfTheReferenceNothingAlongTheAxisOnlyTheMediumAcross) {
  const Vector2 target(0.0, 0.7), hand(0.0, 0.6), v(0.05, 0.3);
  const mic::Reference ref{0.12, 0.2};  // the hand is 0.10 m away: ahead by 2 cm
  const auto s = mic::position_support<2>(hand, v, target, ref, 500.0, kDamping, Vector2::UnitY());
  ASSERT_TRUE(s.finite);
  EXPECT_FALSE(s.behind);
  EXPECT_NEAR(s.lag, -0.02, 1e-15);
  EXPECT_EQ(s.axial_force, 0.0);
  EXPECT_NEAR(s.force.dot(s.axis), 0.0, 1e-15);
  EXPECT_NEAR((s.force - Vector2(-8.0 * 0.05, 0.0)).norm(), 0.0, 1e-15);  // −K_d⊥ v⊥
}

TEST(MicSupport, DampingAheadIsEq15AsPrintedAndBlendsWithoutAStep) {
  mic::AxisDamping printed = kDamping;
  printed.ahead = 6.0;
  const Vector2 target(0.0, 0.7), hand(0.0, 0.6), v(0.0, 0.3);
  // ahead by 2 cm, faster than the reference: K_da (ẋ_r − ẋ) brakes it
  const auto s = mic::position_support<2>(hand, v, target, mic::Reference{0.12, 0.2}, 500.0, printed, Vector2::UnitY());
  EXPECT_NEAR(s.axial_force, 6.0 * (0.2 - 0.3), 1e-12);
  // either side of e = 0 the force is continuous: K_dz(e) starts at K_da
  const auto a = mic::position_support<2>(hand, v, target, mic::Reference{0.1 + 1e-12, 0.2}, 500.0, printed,
                                          Vector2::UnitY());
  const auto b = mic::position_support<2>(hand, v, target, mic::Reference{0.1 - 1e-12, 0.2}, 500.0, printed,
                                          Vector2::UnitY());
  EXPECT_FALSE(a.behind);
  EXPECT_TRUE(b.behind);
  EXPECT_NEAR(a.axial_force, b.axial_force, 1e-8);
  EXPECT_NEAR(a.axial_force, 6.0 * (0.2 - 0.3), 1e-8);
}

TEST(MicSupport, BehindTheReferenceTheSpringAndTheDamperPushTowardTheTarget) {
  const Vector2 target(0.1, 0.6), hand(0.0, 0.6), v(0.02, 0.01);
  const mic::Reference ref{0.07, 0.15};  // 0.10 m away: behind by 3 cm (beyond the fade)
  const auto s = mic::position_support<2>(hand, v, target, ref, 400.0, kDamping, Vector2::UnitY());
  EXPECT_TRUE(s.behind);
  EXPECT_NEAR((s.axis - Vector2::UnitX()).norm(), 0.0, 1e-15);
  const double expect = 400.0 * 0.03 + 10.0 * (0.15 - 0.02);  // K_x e + K_dz (ẋ_r − ẋ)
  EXPECT_NEAR(s.axial_force, expect, 1e-12);
  EXPECT_NEAR(s.force.x(), expect, 1e-12);
  EXPECT_NEAR(s.force.y(), -8.0 * 0.01, 1e-15);
  // inside the fade band the damper is scaled (continuity at e = 0)
  const auto f = mic::position_support<2>(hand, v, target, mic::Reference{0.099, 0.15}, 400.0, kDamping,
                                          Vector2::UnitY());
  EXPECT_NEAR(f.axial_force, 400.0 * 0.001 + 0.5 * 10.0 * 0.13, 1e-12);
}

TEST(MicSupport, AtTheTargetTheLastAxisIsKeptAndNothingIsNaN) {
  const Vector3 target(0.1, 0.2, 0.3);
  const auto s = mic::position_support<3>(target, Vector3(0.1, -0.2, 0.05), target, mic::Reference{0.0, 0.0}, 300.0,
                                          kDamping, Vector3(0.0, 2.0, 0.0));
  ASSERT_TRUE(s.finite);
  EXPECT_TRUE(s.force.allFinite());
  EXPECT_NEAR((s.axis - Vector3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_EQ(s.axial_force, 0.0);                                            // d_h = d_r = 0: not behind
  EXPECT_NEAR((s.frame.transpose() * s.frame - Matrix3::Identity()).norm(), 0.0, 1e-12);
  // a garbage fallback: still a unit axis
  const auto g = mic::position_support<3>(target, Vector3::Zero(), target, mic::Reference{0.0, 0.0}, 300.0, kDamping,
                                          Vector3::Constant(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_NEAR(g.axis.norm(), 1.0, 1e-15);
}

TEST(MicSupport, Eq4AtTheOriginAndAlongTheAxisStillGivesAnOrthonormalFrame) {
  // p_h = 0 and p_h ∥ ψ_z make p_h × ψ_z vanish (002 eq. 4 is 0/0)
  for (const Vector3& hand : {Vector3(0.0, 0.0, 0.0), Vector3(0.0, 0.0, 0.2)}) {
    const Vector3 target(0.0, 0.0, 0.5), v(0.1, 0.2, 0.3);
    const auto s = mic::position_support<3>(hand, v, target, mic::Reference{0.4, 0.1}, 300.0, kDamping,
                                            Vector3::UnitX());
    ASSERT_TRUE(s.force.allFinite());
    EXPECT_NEAR((s.frame.transpose() * s.frame - Matrix3::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR((s.frame.col(2) - Vector3::UnitZ()).norm(), 0.0, 1e-15);
    // equal damping on both cross axes: the cross force is −K_d⊥ v⊥ whichever cross axes were chosen
    EXPECT_NEAR((s.force.head<2>() - (-8.0) * v.head<2>()).norm(), 0.0, 1e-12);
  }
  // and a generic hand position gives eq. (4)'s ψ_x = p_h × ψ_z / |…|
  const Vector3 hand(0.3, 0.1, 0.0), target(0.3, 0.5, 0.2);
  const auto s = mic::position_support<3>(hand, Vector3::Zero(), target, mic::Reference{0.1, 0.0}, 0.0, kDamping,
                                          Vector3::UnitX());
  const Vector3 psi_z = (target - hand).normalized();
  EXPECT_NEAR((s.frame.col(0) - hand.cross(psi_z).normalized()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.frame.col(1) - psi_z.cross(s.frame.col(0))).norm(), 0.0, 1e-12);
}

TEST(MicSupport, OrientationAngleAndAxisAgreeWithTheRotationIncludingNearPi) {
  const Vector3 p(0.1, 0.2, 0.3), pt(0.4, 0.2, 0.3);
  const Matrix3 hand = Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()).toRotationMatrix();
  for (const double angle : {0.7, 2.0, std::numbers::pi - 1e-9, std::numbers::pi}) {
    const Vector3 axis = Vector3(-1.0, 0.5, 2.0).normalized();
    const Matrix3 target = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * hand;  // R_e = the turn
    const auto s = mic::orientation_support(hand, Vector3::Zero(), target, p, pt, mic::Reference{0.0, 0.0}, 10.0,
                                            kDamping, Vector3::UnitX());
    ASSERT_TRUE(s.finite) << angle;
    ASSERT_TRUE(s.torque.allFinite()) << angle;
    EXPECT_NEAR(s.angle, angle, 1e-7) << angle;
    // at π the axis is defined up to sign; elsewhere exactly
    const double along = s.axis.dot(axis);
    EXPECT_NEAR(std::fabs(along), 1.0, 1e-7) << angle;
    if (angle < std::numbers::pi) {
      EXPECT_GT(along, 0.0);
      EXPECT_NEAR(s.axial_torque, 10.0 * angle + 10.0 * 0.0, 1e-9);  // K e, at rest, beyond the fade
    }
    EXPECT_NEAR((s.frame.transpose() * s.frame - Matrix3::Identity()).norm(), 0.0, 1e-12);
  }
  // exactly π: the turn about −φ_z is the same turn; the axis the previous tick used (the fallback) is kept
  {
    const Vector3 axis = Vector3(0.3, -0.4, 0.5).normalized();
    const Matrix3 target = Eigen::AngleAxisd(std::numbers::pi, axis).toRotationMatrix() * hand;
    for (const Vector3& previous : {axis, Vector3(-axis)}) {
      const auto s = mic::orientation_support(hand, Vector3::Zero(), target, p, pt, mic::Reference{0.0, 0.0}, 10.0,
                                              kDamping, previous);
      EXPECT_NEAR(s.angle, std::numbers::pi, 1e-7);
      EXPECT_GT(s.axis.dot(previous), 0.999) << "the axis flipped against the previous tick's";
    }
  }
  // ϑ = 0: no axis of its own; the fallback is kept and the torque is the medium's only
  const Vector3 w(0.1, 0.0, -0.2);
  const auto z = mic::orientation_support(hand, w, hand, p, pt, mic::Reference{0.0, 0.0}, 10.0, kDamping,
                                          Vector3::UnitY());
  EXPECT_NEAR(z.angle, 0.0, 1e-12);
  EXPECT_NEAR((z.axis - Vector3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_EQ(z.axial_torque, 0.0);
  EXPECT_NEAR((z.torque - (-8.0) * Vector3(w.x(), 0.0, w.z())).norm(), 0.0, 1e-12);
}

TEST(MicSupport, NonFiniteInputsGiveAZeroWrench) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto s = mic::position_support<2>(Vector2(nan, 0.0), Vector2::Zero(), Vector2::Zero(),
                                          mic::Reference{0.1, 0.0}, 100.0, kDamping, Vector2::UnitX());
  EXPECT_FALSE(s.finite);
  EXPECT_TRUE(s.force.isZero(0.0));
  const auto o = mic::orientation_support(Matrix3::Constant(nan), Vector3::Zero(), Matrix3::Identity(),
                                          Vector3::Zero(), Vector3::Zero(), mic::Reference{}, 1.0, kDamping,
                                          Vector3::UnitX());
  EXPECT_FALSE(o.finite);
  EXPECT_TRUE(o.torque.isZero(0.0));
}

// ---- property tests: thousands of seeded random states

template <int N>
void random_position_states(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), vel(-3.0, 3.0), dist(0.0, 1.5), k(0.0, 1e4);
  const double limit = 40.0;
  int ahead = 0, behind = 0;
  for (int i = 0; i < 5000; ++i) {
    Vector<N> hand, target, v;
    for (int j = 0; j < N; ++j) {
      hand[j] = pos(rng);
      target[j] = pos(rng);
      v[j] = vel(rng);
    }
    if (i % 97 == 0) target = hand;                 // at the target
    if (i % 89 == 0) hand.setZero();                // at the origin (eq. 4)
    const mic::Reference ref{dist(rng), vel(rng)};
    const double s_k = k(rng);
    const auto s = mic::position_support<N>(hand, v, target, ref, s_k, kDamping, Vector<N>::Unit(0));
    ASSERT_TRUE(s.finite);
    ASSERT_TRUE(s.force.allFinite()) << i;
    const Vector<N> f = mic::limit_norm<N>(s.force, limit);
    ASSERT_LE(f.norm(), limit * (1.0 + 1e-12));
    ASSERT_NEAR((s.frame.transpose() * s.frame - Matrix<N>::Identity()).norm(), 0.0, 1e-9) << i;
    if (s.distance <= ref.distance) {
      ++ahead;
      ASSERT_NEAR(s.force.dot(s.axis), 0.0, 1e-9 * (1.0 + s.force.norm())) << "force along ψ_z while ahead, " << i;
      ASSERT_NEAR(f.dot(s.axis), 0.0, 1e-9 * (1.0 + f.norm()));
    } else {
      ++behind;
      // behind: K_x e + K_dz(e) (ẋ_r − ẋ) along ψ_z (002 eq. 15), K_dz blended in over the fade
      const double lag = s.distance - ref.distance;
      const double w = std::min(1.0, lag / kDamping.fade);
      const double expect = s_k * lag + w * kDamping.along * (ref.approach_speed - v.dot(s.axis));
      ASSERT_NEAR(s.force.dot(s.axis), expect, 1e-9 * (1.0 + std::fabs(expect))) << i;
    }
  }
  EXPECT_GT(ahead, 500);
  EXPECT_GT(behind, 500);
}

TEST(MicProperty, RandomPositionStatesIn2D) { random_position_states<2>(2002); }
TEST(MicProperty, RandomPositionStatesIn3D) { random_position_states<3>(3003); }
TEST(MicProperty, RandomPositionStatesIn1D) { random_position_states<1>(1001); }

TEST(MicProperty, RandomOrientationStates) {
  std::mt19937 rng(6006);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ang(0.0, std::numbers::pi), vel(-5.0, 5.0);
  int ahead = 0;
  for (int i = 0; i < 5000; ++i) {
    const Matrix3 rh = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    Matrix3 rt = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    if (i % 50 == 0) rt = rh;                                                       // ϑ = 0
    if (i % 50 == 1) rt = Eigen::AngleAxisd(std::numbers::pi, Vector3(u(rng), u(rng), u(rng)).normalized()) * rh;
    const Vector3 w(vel(rng), vel(rng), vel(rng));
    const mic::Reference ref{ang(rng), vel(rng)};
    const auto s = mic::orientation_support(rh, w, rt, Vector3(u(rng), u(rng), u(rng)), Vector3::Zero(), ref,
                                            100.0 * (1.0 + u(rng)), kDamping, Vector3::UnitZ());
    ASSERT_TRUE(s.torque.allFinite()) << i;
    ASSERT_GE(s.angle, 0.0);
    ASSERT_LE(s.angle, std::numbers::pi + 1e-12);
    ASSERT_NEAR(s.axis.norm(), 1.0, 1e-12);
    if (s.angle <= ref.distance) {
      ++ahead;
      ASSERT_NEAR(s.torque.dot(s.axis), 0.0, 1e-9 * (1.0 + s.torque.norm())) << i;
    }
  }
  EXPECT_GT(ahead, 500);
}

// ---- the law on MIT-MANUS

using Mic = MinimalIntervention<robots::FiveBar>;

ControlInput<2, 2> at(const Vector2& p, const Vector2& v, double t) {
  ControlInput<2, 2> in;
  const auto ik = inverse_kinematics(manus(), p);
  EXPECT_TRUE(ik.ok);
  in.time_s = t;
  in.joint.position = ik.q;
  in.joint.velocity = jacobian(manus(), ik.q).inverse() * v;
  in.task.position = forward_kinematics(manus(), ik.q);
  in.task.velocity = v;
  in.x_ref = p;
  return in;
}

Mic::Params no_gravity() {
  Mic::Params p;
  p.gravity_compensation = false;
  return p;
}

const Vector2 kCentre(0.0, 0.5792), kTarget(0.0, 0.4392);

TEST(MicLaw, ALaggingHandIsPushedTowardTheTargetAndAnAheadOneIsLeftAlone) {
  Mic law(manus(), no_gravity());
  auto in = at(kCentre, Vector2::Zero(), 0.0);
  in.move.active = true;
  in.move.from = kCentre;
  in.move.to = kTarget;
  in.move.move_time_s = 2.0;
  law.reset(in);
  (void)law.update(in);  // the move starts: d_r = 0.14 m
  // one second in, the reference is at half the distance; a hand still at the centre lags by 7 cm
  Mic lagging = law, leading = law;
  auto late = at(kCentre, Vector2::Zero(), 1.0);
  late.move = in.move;
  for (double t = 0.001; t <= 1.0 + 1e-9; t += 0.001) {
    late.time_s = t;
    (void)lagging.update(late);
  }
  const auto out = lagging.update(late);
  const Vector2 f = endpoint_force(manus(), late.joint.position, out.tau_joint);
  EXPECT_LT(f.y(), -5.0) << "pushed toward the target (−y)";
  EXPECT_NEAR(f.x(), 0.0, 1e-6);
  EXPECT_GT(lagging.stiffness(), law.stiffness()) << "002 eq. (17): K_x rose while behind";
  EXPECT_NEAR(out.support_force.y(), f.y(), 1e-6);
  EXPECT_NEAR((out.x_ref - Vector2(0.0, kTarget.y() + lagging.reference().reference().distance)).norm(), 0.0, 1e-9);
  // a hand already 2 cm from the target at that time is ahead: no axial force, and K_x decays
  auto early = at(Vector2(0.0, kTarget.y() + 0.02), Vector2(0.0, -0.05), 0.0);
  early.move = in.move;
  for (double t = 0.001; t <= 1.0 + 1e-9; t += 0.001) {
    early.time_s = t;
    (void)leading.update(early);
  }
  const auto quiet = leading.update(early);
  const Vector2 g = endpoint_force(manus(), early.joint.position, quiet.tau_joint);
  EXPECT_NEAR(g.y(), 0.0, 1e-9);
  EXPECT_TRUE(quiet.support_force.isZero(0.0));
  EXPECT_LT(leading.stiffness(), law.stiffness());
}

/// The largest change of the endpoint force from one tick to the next over
/// free → reaching (target A) → reaching (target B) → free, the hand moving smoothly.
double worst_force_step(const Mic::Params& p) {
  Mic law(manus(), p);
  auto in = at(kCentre, Vector2(0.2, -0.1), 0.0);
  law.reset(in);
  Vector2 last = Vector2::Zero();
  double worst_step = 0.0;
  const double dt = 0.001;
  for (int k = 0; k < 6000; ++k) {
    const double t = k * dt;
    const Vector2 pos = kCentre + Vector2(0.05 * std::sin(t), -0.1 * std::sin(0.5 * t));
    const Vector2 vel(0.05 * std::cos(t), -0.05 * std::cos(0.5 * t));
    in = at(pos, vel, t);
    in.period = Seconds(dt);
    in.move.active = (k >= 1000 && k < 5000);
    in.move.to = k < 3000 ? kTarget : Vector2(0.1, 0.6);
    in.move.move_time_s = 1.0;
    const auto out = law.update(in);
    const Vector2 f = endpoint_force(manus(), in.joint.position, out.tau_joint);
    if (k > 0) worst_step = std::max(worst_step, (f - last).norm());
    last = f;
  }
  return worst_step;
}

TEST(MicLaw, SwitchingModeOrTargetNeverStepsTheForce) {
  Mic::Params p = no_gravity();
  p.damping.across = 30.0;
  // Without the blend the target switch steps the force (the spring's lag starts again at zero) ...
  p.switch_blend_s = 0.0;
  EXPECT_GT(worst_force_step(p), 10.0) << "N in one tick: the scenario does switch a large force";
  // ... with it, the difference is spread over switch_blend_s: at most max_force_N per blend, plus
  // what the smooth motion itself changes in a tick
  p.switch_blend_s = 0.05;
  EXPECT_LT(worst_force_step(p), p.max_force_N * 0.001 / p.switch_blend_s + 0.1) << "N per tick";
}

TEST(MicLaw, ANonFiniteEstimateGivesNoForceAndDoesNotRestartTheMove) {
  Mic law(manus(), no_gravity());
  auto in = at(kCentre + Vector2(0.0, -0.01), Vector2::Zero(), 0.5);
  in.move.active = true;
  in.move.to = kTarget;
  in.move.move_time_s = 2.0;
  law.reset(in);
  (void)law.update(in);
  ASSERT_TRUE(law.reaching());
  const double t0 = law.reference().start_time(), d0 = law.reference().start_distance();
  auto bad = in;
  bad.time_s = 0.6;
  bad.task.position.x() = std::numeric_limits<double>::quiet_NaN();
  const auto out = law.update(bad);
  EXPECT_TRUE(out.tau_joint.isZero(0.0));
  EXPECT_NE(out.fault_bits & kFaultNaN, 0U);
  EXPECT_TRUE(law.reaching());
  in.time_s = 0.601;
  (void)law.update(in);
  EXPECT_EQ(law.reference().start_time(), t0) << "a NaN tick restarted the reference";
  EXPECT_EQ(law.reference().start_distance(), d0);
}

TEST(MicLaw, UpdateAllocatesNothingAndNeverReturnsNaN) {
  Mic law(manus(), Mic::Params{});
  auto in = at(kCentre, Vector2::Zero(), 0.0);
  law.reset(in);
  const long before = ctl_test::g_allocations;
  double sink = 0.0;
  for (int n = 0; n < 10000; ++n) {
    in.time_s = n * 0.001;
    in.task.position = kCentre + Vector2(0.05 * std::sin(n * 0.01), 0.08 * std::cos(n * 0.013));
    in.task.velocity = Vector2(0.5 * std::cos(n * 0.01), -0.8 * std::sin(n * 0.013));
    in.move.active = n % 700 < 500;
    in.move.to = n % 1400 < 700 ? kTarget : kCentre;
    if (n % 1000 == 999) in.task.position.x() = std::numeric_limits<double>::quiet_NaN();
    const auto out = law.update(in);
    EXPECT_TRUE(out.tau_joint.allFinite());
    sink += out.tau_joint[0];
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(MicLaw, ConfigMapAndTheTable) {
  bool listed = false;
  for (const auto& name : law_names()) listed |= name == "mic";
  EXPECT_TRUE(listed);
  ControllerConfig cfg;
  cfg.file = "robot.yaml";
  cfg.set("mic", "reference", "feedback");
  cfg.set("mic", "damping_along", "12");
  cfg.set("mic", "damping_across", "6");
  cfg.set("mic", "stiffness_initial", "50");
  cfg.set("mic", "stiffness_gain", "1000");
  cfg.set("mic", "stiffness_decay", "0.2");
  cfg.set("mic", "stiffness_epsilon_m", "0.003");
  cfg.set("mic", "stiffness_max", "800");
  cfg.set("mic", "damping_ahead", "4");
  cfg.set("mic", "damping_ratio", "0.7");
  cfg.set("mic", "gravity_compensation", "false");
  const auto p = Mic::Params::from_config(cfg);
  EXPECT_EQ(p.reference, mic::ReferenceForm::kFeedback);
  EXPECT_DOUBLE_EQ(p.damping.along, 12.0);
  EXPECT_DOUBLE_EQ(p.damping.across, 6.0);
  EXPECT_DOUBLE_EQ(p.stiffness.initial, 50.0);
  EXPECT_DOUBLE_EQ(p.stiffness.gain, 1000.0);
  EXPECT_DOUBLE_EQ(p.stiffness.decay, 0.2);
  EXPECT_DOUBLE_EQ(p.stiffness.epsilon, 0.003);
  EXPECT_DOUBLE_EQ(p.stiffness.max, 800.0);
  EXPECT_DOUBLE_EQ(p.damping.ahead, 4.0);
  EXPECT_DOUBLE_EQ(p.damping_ratio, 0.7);
  EXPECT_FALSE(p.gravity_compensation);
  EXPECT_FALSE(law_adds_gravity<robots::FiveBar>("mic", cfg));
  ASSERT_NE(make_controller("mic", cfg, manus(), 1), nullptr);  // in its passivity layer
  // assistive laws are observed by the passivity layer, never damped by its controller
  EXPECT_TRUE(law_supplies_energy("mic"));
  EXPECT_TRUE(law_supplies_energy("channel"));
  EXPECT_FALSE(law_supplies_energy("simple"));
  EXPECT_FALSE(law_supplies_energy("no-such-law"));
  ControllerConfig with_pc = cfg;
  with_pc.set("passivity", "controller", "true");
  EXPECT_FALSE(make_controller("mic", with_pc, manus(), 1)->params().controller_enabled);
  EXPECT_TRUE(make_controller("simple", with_pc, manus(), 1)->params().controller_enabled);
  ASSERT_NE(make_safety("mic", cfg, manus()), nullptr);
  const std::pair<const char*, const char*> bad_fields[] = {
      {"reference", "sideways"}, {"damping_along", "-1"}, {"stiffness_max", "-5"}, {"move_time_s", "0"}};
  for (const auto& [field, value] : bad_fields) {
    ControllerConfig bad;
    bad.file = "robot.yaml";
    bad.set("mic", field, value);
    try {
      (void)Mic::Params::from_config(bad);
      ADD_FAILURE() << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "robot.yaml");
      EXPECT_EQ(e.element(), std::string("controller.mic.") + field);
    }
  }
  ControllerConfig initial_above_max;
  initial_above_max.set("mic", "stiffness_initial", "2000");
  EXPECT_THROW((void)Mic::Params::from_config(initial_above_max), ConfigError);
}

// ---- adaptive arm-weight support, 002 eq. (18)-(23)

TEST(MicWeight, ReferenceHeightMovesFromStartToTargetWithTheReferenceDistance) {
  // 002 eq. (19), its evident intent: h_t + (h0 − h_t)·d_r/d0
  EXPECT_DOUBLE_EQ(mic::reference_height(0.30, 0.10, 0.14, 0.14), 0.30);
  EXPECT_DOUBLE_EQ(mic::reference_height(0.30, 0.10, 0.07, 0.14), 0.20);
  EXPECT_DOUBLE_EQ(mic::reference_height(0.30, 0.10, 0.0, 0.14), 0.10);
  EXPECT_DOUBLE_EQ(mic::reference_height(0.30, 0.10, 0.2, 0.0), 0.10) << "no start distance: the target's height";
  EXPECT_DOUBLE_EQ(mic::reference_height(0.30, 0.10, std::nan(""), 0.14), 0.10);
}

TEST(MicWeight, FeedbackOnlyBelowTheReferenceAndWithoutAStep) {
  mic::WeightSupportParams p;
  p.enabled = true;
  p.stiffness = 1000.0;
  p.damping = 50.0;
  p.fade = 0.002;
  EXPECT_EQ(mic::weight_feedback(-0.01, -0.2, p), 0.0) << "above the reference: nothing (eq. 20)";
  EXPECT_DOUBLE_EQ(mic::weight_feedback(0.01, -0.1, p), 1000.0 * 0.01 + 50.0 * 0.1);
  EXPECT_DOUBLE_EQ(mic::weight_feedback(0.01, 0.1, p), 1000.0 * 0.01 - 50.0 * 0.1) << "rising: damped";
  // falling through the reference height: eq. (20) as printed steps by k_vg·v = 10 N; blended, it does not
  EXPECT_LT(std::fabs(mic::weight_feedback(1e-6, -0.2, p)), 0.02);
  EXPECT_EQ(mic::weight_feedback(0.01, std::nan(""), p), 0.0);
}

TEST(MicWeight, FeedforwardIntegratesTheFeedbackAndDecaysAtEtaG) {
  mic::WeightSupportParams p;
  p.enabled = true;
  p.gain = 10.0;
  p.decay = 0.2;
  p.max = 40.0;
  const double dt = 0.001;
  // 002 eq. (21): F_gff(t_k) = (1 − η_g) F_gff(t_{k−1}) + k_g0 F_gfb(t_k), η_g = 0.2·dt, k_g0 = 10·dt
  mic::WeightSupport w{5.0, 0.0};
  const mic::WeightSupport a = mic::step_weight_support(w, true, 0.004, 0.0, dt, p);
  EXPECT_DOUBLE_EQ(a.feedback, 4.0);
  EXPECT_DOUBLE_EQ(a.feedforward, (1.0 - 0.2 * dt) * 5.0 + 10.0 * dt * 4.0);
  EXPECT_DOUBLE_EQ(a.force(), a.feedforward + 4.0) << "eq. (18)";
  // above the reference for 1 s: F_gff decays by (1 − η_g)^1000
  mic::WeightSupport b = w;
  for (int k = 0; k < 1000; ++k) b = mic::step_weight_support(b, true, -0.01, 0.0, dt, p);
  EXPECT_NEAR(b.feedforward, 5.0 * std::pow(1.0 - 0.2 * dt, 1000), 1e-12);
  EXPECT_EQ(b.feedback, 0.0);
  // free mode (no reference): no feedback, F_gff holds
  const mic::WeightSupport c = mic::step_weight_support(w, false, 0.05, -0.3, dt, p);
  EXPECT_EQ(c.feedback, 0.0);
  EXPECT_EQ(c.feedforward, 5.0);
  // bounds: F_gff in [0, max], F_g in [0, max]; a non-finite state restarts from `initial`
  mic::WeightSupport d{39.9, 0.0};
  d = mic::step_weight_support(d, true, 0.5, 0.0, dt, p);
  EXPECT_LE(d.feedforward, p.max);
  EXPECT_LE(d.force(), p.max + 1e-12);
  const mic::WeightSupport e = mic::step_weight_support(mic::WeightSupport{0.5, 0.0}, true, 0.001, 5.0, dt, p);
  EXPECT_GE(e.force(), 0.0) << "the support never pulls the arm down";
  EXPECT_TRUE(std::isfinite(mic::step_weight_support(mic::WeightSupport{std::nan(""), 0.0}, true, 0.0, 0.0, dt, p)
                                .force()));
}

TEST(MicWeight, ElbowAndWristShareTheSupportByLambda) {
  const mic::WeightSplit s = mic::split_weight_support(10.0);  // 002 eq. (22)-(23), λ_e ≈ 0.7
  EXPECT_DOUBLE_EQ(s.elbow, 7.0);
  EXPECT_DOUBLE_EQ(s.wrist, 10.0 - 7.0);
  EXPECT_DOUBLE_EQ(s.elbow + s.wrist, 10.0);
  const mic::WeightSplit handle = mic::split_weight_support(10.0, 0.0);  // an end-effector robot
  EXPECT_DOUBLE_EQ(handle.wrist, 10.0);
  EXPECT_DOUBLE_EQ(mic::split_weight_support(10.0, 3.0).elbow, 10.0) << "λ_e clamped to [0, 1]";
}

const robots::ManusVertical& manus_vertical() {
  static const robots::ManusVertical m = robots::load_model<robots::ManusVertical>(
      std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "manus_vertical.yaml");
  return m;
}

TEST(MicWeight, TheLawCarriesASaggingArmInEveryModeAndRefusesAPlanarRobot) {
  using Mic3 = MinimalIntervention<robots::ManusVertical>;
  Mic3::Params p;
  p.gravity_compensation = false;
  p.weight.enabled = true;
  Mic3 law(manus_vertical(), p);
  const Vector3 start(0.0, 0.5792, 0.18), target(0.0, 0.4392, 0.18);
  ControlInput<3, 3> in;
  in.period = Seconds(0.001);
  in.task.position = start;
  const auto ik = inverse_kinematics(manus_vertical(), start);
  ASSERT_TRUE(ik.ok);
  in.joint.position = ik.q;
  in.move.active = true;
  in.move.from = start;
  in.move.to = target;
  in.move.move_time_s = 2.0;
  law.reset(in);
  ControlOutput<3, 3> out = law.update(in);  // the move starts with the hand at the target's height
  EXPECT_EQ(law.weight_support().force(), 0.0);
  // then the hand sags 1 cm below the (horizontal) reference height for 0.2 s: F_gff rises, F_g pushes up
  in.task.position.z() = 0.17;
  for (int k = 1; k <= 200; ++k) {
    in.time_s = k * 0.001;
    out = law.update(in);
  }
  EXPECT_GT(law.weight_support().feedforward, 15.0) << "eq. (21): k_g0·F_gfb integrated (10/s × 10 N × 0.2 s)";
  ASSERT_LT(out.support_force.norm(), p.max_force_N) << "(below the |F| bound: nothing scaled)";
  EXPECT_NEAR(law.weight_support().feedback, p.weight.stiffness * 0.01, 1e-9) << "eq. (20), at rest";
  // support_force: the weight support up plus eq. (15)'s support along ψ_z (which points a little up here)
  const Vector3 axial = out.support_force - law.weight_support().force() * Vector3::UnitZ();
  EXPECT_NEAR(axial.normalized().dot((target - in.task.position).normalized()), 1.0, 1e-9);
  // free mode: the feed-forward part stays, the feedback part goes
  const double held = law.weight_support().feedforward;
  in.move.active = false;
  for (int k = 201; k <= 400; ++k) {
    in.time_s = k * 0.001;
    out = law.update(in);
  }
  EXPECT_DOUBLE_EQ(law.weight_support().feedforward, held);
  EXPECT_EQ(law.weight_support().feedback, 0.0);
  EXPECT_NEAR(out.support_force.z(), held, 1e-9);
  // a planar robot has no vertical axis
  ControllerConfig cfg;
  cfg.file = "robot.yaml";
  cfg.set("mic", "weight_support", "true");
  try {
    (void)Mic::Params::from_config(cfg);
    ADD_FAILURE() << "weight_support on a planar robot";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.element(), "controller.mic.weight_support");
  }
  cfg.set("mic", "weight_gain", "5");
  EXPECT_DOUBLE_EQ(Mic3::Params::from_config(cfg).weight.gain, 5.0);
  EXPECT_TRUE(Mic3::Params::from_config(cfg).weight.enabled);
}

TEST(MicWeight, AWeakPatientsUncarriedWeightPullsTheHandleDownAndShrinksAsItRecovers) {
  hal::sim::ActivePatient<3>::Params pp;
  pp.strength_N = 0.0;  // no voluntary force: only the weight
  pp.arm_weight_N = 30.0;
  pp.carried_fraction = 0.6;
  pp.recovery_per_move = 0.5;
  hal::sim::ActivePatient<3> patient(pp);
  patient.reset(7);
  TaskState<3> h;
  h.position = Vector3(0.0, 0.5, 0.2);
  EXPECT_NEAR(patient.force_world(0.0, h).z(), -12.0, 1e-12);
  patient.set_target(Vector3(0.1, 0.5, 0.2), 0.1);
  EXPECT_NEAR(patient.unsupported_weight_N(), 12.0, 1e-12) << "the first move: c_0";
  patient.set_target(Vector3(0.0, 0.5, 0.2), 0.2);
  EXPECT_NEAR(patient.unsupported_weight_N(), 6.0, 1e-12) << "one move done: half the gap closed";
  patient.set_target(Vector3(0.1, 0.5, 0.2), 0.3);
  EXPECT_NEAR(patient.force_world(0.4, h).z(), -3.0, 1e-12);
  patient.reset(7);
  EXPECT_NEAR(patient.unsupported_weight_N(), 12.0, 1e-12);
  hal::sim::ActivePatient<2>::Params flat;
  flat.arm_weight_N = 30.0;
  EXPECT_THROW({ hal::sim::ActivePatient<2> planar(flat); }, std::invalid_argument) << "a planar handle: no vertical";
  pp.carried_fraction = 1.5;
  EXPECT_THROW({ hal::sim::ActivePatient<3> bad(pp); }, std::invalid_argument);
}

TEST(MicPatient, APushAcrossThePathIsAHalfSineOncePerMovePerpendicularToIt) {
  hal::sim::ActivePatient<2>::Params pp;
  pp.strength_N = 0.0;  // only the push
  pp.onset_delay_s = 0.1;
  pp.push_N = 10.0;
  pp.push_delay_s = 0.3;
  pp.push_duration_s = 0.2;
  hal::sim::ActivePatient<2> patient(pp);
  patient.reset(3);
  TaskState<2> h;
  h.position = Vector2(0.0, 0.5);
  (void)patient.force_world(0.0, h);
  patient.set_target(Vector2(0.0, 0.36), 1.0);  // the path runs along −y
  EXPECT_TRUE(patient.push_at(1.39).isZero(0.0)) << "before onset + delay";
  const Vector2 peak = patient.force_world(1.5, h);  // the pulse's middle: 1 + 0.1 + 0.3 + 0.1
  EXPECT_NEAR(peak.norm(), 10.0, 1e-9);
  EXPECT_NEAR(peak.y(), 0.0, 1e-12) << "perpendicular to the path";
  EXPECT_NEAR(patient.push_at(1.45).norm(), 10.0 * std::sin(std::numbers::pi * 0.25), 1e-9);
  EXPECT_TRUE(patient.push_at(1.61).isZero(0.0)) << "after its duration, and once per move";
  pp.push_duration_s = 0.0;
  EXPECT_THROW({ hal::sim::ActivePatient<2> bad(pp); }, std::invalid_argument);
}

// ---- redundancy control, 002 eq. (24)

/// An arm with the shoulder at the origin, the wrist 0.5 m ahead (x), and the
/// elbow swivelled by φ about the shoulder-wrist axis from hanging straight down.
struct ArmPose {
  Vector3 shoulder = Vector3::Zero(), elbow, wrist = Vector3(0.5, 0.0, 0.0);
};
ArmPose arm_at(double phi) {
  ArmPose a;
  a.elbow = Vector3(0.25, 0.2 * std::sin(phi), -0.2 * std::cos(phi));  // ρ = 0.2 m
  return a;
}

TEST(MicRedundancy, ZeroAtTheReferencePostureRestoringOnEitherSideNoNetForceMagnitudeTauOverRho) {
  mic::RedundancyParams p;  // β_ref = π/3
  const Vector3 zero = Vector3::Zero();
  // hanging straight down (φ = 0) the elbow axis is horizontal (β = 0); at φ the arm's plane
  // tilts and β = φ: the reference posture is φ = π/3
  const auto at_ref = arm_at(std::numbers::pi / 3.0);
  const auto r0 = mic::redundancy_force(at_ref.shoulder, at_ref.elbow, at_ref.wrist, zero, zero, p);
  ASSERT_TRUE(r0.valid);
  EXPECT_NEAR(r0.angle, std::numbers::pi / 3.0, 1e-12);
  EXPECT_NEAR(r0.torque, 0.0, 1e-12);
  EXPECT_NEAR(r0.elbow.norm(), 0.0, 1e-12);
  EXPECT_NEAR(r0.radius, 0.2, 1e-12);
  for (const double phi : {-0.4, 0.3, 0.8, 1.3, 1.5}) {
    const auto pose = arm_at(phi);
    const auto r = mic::redundancy_force(pose.shoulder, pose.elbow, pose.wrist, zero, zero, p);
    ASSERT_TRUE(r.valid) << phi;
    EXPECT_NEAR(r.angle, phi, 1e-9);
    // restoring: a small swivel along the force moves β toward β_ref
    const double step = 1e-4;
    const auto moved = mic::redundancy_force(pose.shoulder, pose.elbow + step * r.elbow.normalized(), pose.wrist,
                                             zero, zero, p);
    EXPECT_LT(std::fabs(moved.angle - p.reference), std::fabs(r.angle - p.reference)) << phi;
    EXPECT_NEAR(std::fabs(r.torque), p.stiffness * std::fabs(phi - p.reference), 1e-9) << "dβ/dφ = 1 here";
    EXPECT_NEAR(r.elbow.norm(), std::fabs(r.torque) / r.radius, 1e-12) << "002 eq. (24): τ/ρ";
    EXPECT_NEAR((r.elbow + r.wrist).norm(), 0.0, 1e-15) << "no net force on the pair";
    EXPECT_NEAR(r.elbow.dot(pose.elbow - pose.shoulder), 0.0, 1e-12) << "along the swivel tangent";
    // its moment about the shoulder-wrist axis is τ_red
    const Vector3 a = (pose.wrist - pose.shoulder).normalized();
    const Vector3 moment = (pose.elbow - pose.shoulder).cross(r.elbow) + (pose.wrist - pose.shoulder).cross(r.wrist);
    EXPECT_NEAR(moment.dot(a), r.torque, 1e-12);
  }
  // a swivel rate is damped: the elbow swivelling toward larger β gets a force against it
  const auto pose = arm_at(std::numbers::pi / 3.0);
  const Vector3 tangent = Vector3(0.5, 0.0, 0.0).normalized().cross((pose.elbow - Vector3(0.25, 0, 0)).normalized());
  const auto moving = mic::redundancy_force(pose.shoulder, pose.elbow, pose.wrist, 0.5 * tangent, zero, p);
  EXPECT_LT(moving.elbow.dot(tangent), 0.0);
  // degenerate: the arm straight (ρ = 0), the wrist at the shoulder, non-finite input
  EXPECT_FALSE(mic::redundancy_force(Vector3::Zero(), Vector3(0.25, 0, 0), Vector3(0.5, 0, 0), zero, zero, p).valid);
  EXPECT_FALSE(mic::redundancy_force(Vector3::Zero(), Vector3(0.1, 0.1, 0), Vector3::Zero(), zero, zero, p).valid);
  EXPECT_FALSE(
      mic::redundancy_force(Vector3::Zero(), Vector3(std::nan(""), 0, 0), Vector3(0.5, 0, 0), zero, zero, p).valid);
  // through a horizontal elbow axis (β = 0) the force is smooth: β is signed
  double worst = 0.0;
  Vector3 last = mic::redundancy_force(Vector3::Zero(), arm_at(-0.2).elbow, arm_at(-0.2).wrist, zero, zero, p).elbow;
  for (int i = 1; i <= 400; ++i) {
    const auto q = arm_at(-0.2 + 0.4 * i / 400.0);
    const Vector3 f = mic::redundancy_force(q.shoulder, q.elbow, q.wrist, zero, zero, p).elbow;
    worst = std::max(worst, (f - last).norm());
    last = f;
  }
  EXPECT_LT(worst, 0.05) << "N per 1 mrad of swivel (an unsigned β stepped by ~10 N here)";
  // an arm nearly straight (ρ = 1 mm): the torque fades, |F| stays bounded
  const auto straight = mic::redundancy_force(Vector3::Zero(), Vector3(0.25, 0.0, -0.001), Vector3(0.5, 0, 0), zero,
                                              zero, p);
  ASSERT_TRUE(straight.valid);
  EXPECT_LE(straight.elbow.norm(), p.max_force_N);
  EXPECT_LT(straight.elbow.norm(), 1.0) << "faded as (ρ/ρ_min)²: |F| ∝ ρ below ρ_min (0.84 N at 1 mm)";
  const auto straighter = mic::redundancy_force(Vector3::Zero(), Vector3(0.25, 0.0, -0.0001), Vector3(0.5, 0, 0),
                                                zero, zero, p);
  EXPECT_NEAR(straighter.elbow.norm(), 0.1 * straight.elbow.norm(), 1e-3);
  // the elbow axis vertical (β = π/2, the arm's plane horizontal): finite, no step
  const auto flat = arm_at(std::numbers::pi / 2.0);
  const auto rf = mic::redundancy_force(flat.shoulder, flat.elbow, flat.wrist, zero, zero, p);
  EXPECT_TRUE(rf.valid);
  EXPECT_TRUE(rf.elbow.allFinite());
}

// ---- the constrained mode (002 §3.2: "constrain the movement of the hand to the grid")

TEST(MicConstraint, APathHoldsTheHandAcrossItAndLeavesItFreeAlong) {
  const Vector2 from(0.0, 0.5), to(0.1, 0.5);  // along +x
  const auto c = mic::path_constraint<2>(Vector2(0.04, 0.51), Vector2(0.2, 0.0), from, to, 500.0, 20.0);
  EXPECT_NEAR(c.force.x(), 0.0, 1e-12) << "free along the path (moving along it, too)";
  EXPECT_NEAR(c.force.y(), -500.0 * 0.01, 1e-9);
  EXPECT_NEAR((c.closest - Vector2(0.04, 0.5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.stiffness.x(), 0.0, 1e-12);
  EXPECT_NEAR(c.stiffness.y(), 500.0, 1e-12);
  const auto moving = mic::path_constraint<2>(Vector2(0.04, 0.5), Vector2(0.0, 0.1), from, to, 500.0, 20.0);
  EXPECT_NEAR(moving.force.y(), -20.0 * 0.1, 1e-12) << "damped across";
  const auto past = mic::path_constraint<2>(Vector2(0.13, 0.5), Vector2::Zero(), from, to, 500.0, 20.0);
  EXPECT_NEAR(past.force.x(), -500.0 * 0.03, 1e-9) << "past the end: back to it";
  const auto point = mic::path_constraint<3>(Vector3(0.0, 0.0, 0.01), Vector3::Zero(), Vector3::Zero(),
                                             Vector3::Zero(), 500.0, 20.0);
  EXPECT_TRUE(point.force.allFinite());
  EXPECT_NEAR(point.force.z(), -5.0, 1e-9) << "a segment of zero length is a point";
}

TEST(MicConstraint, AGridHoldsTheHandOnItsNearestLineWithoutAStepWhereThatLineChanges) {
  const Vector2 origin(0.0, 0.5);
  const double h = 0.05, k = 500.0;
  // near the line x = 0.05 (dx = 2 mm, dy = 20 mm): almost −k dx, almost nothing along the line
  const auto near_x = mic::grid_constraint(Vector2(0.052, 0.52), Vector2::Zero(), origin, h, k, 0.0);
  EXPECT_NEAR(near_x.force.x(), -k * 0.002, 0.02 * k * 0.002);
  EXPECT_LT(std::fabs(near_x.force.y()), 1e-3 * k * 0.02);
  EXPECT_NEAR((near_x.closest - Vector2(0.05, 0.52)).norm(), 0.0, 1e-12);
  // on a line: no force along it
  const auto on = mic::grid_constraint(Vector2(0.05, 0.517), Vector2(0.0, 0.3), origin, h, k, 20.0);
  EXPECT_NEAR(on.force.norm(), 0.0, 1e-12);
  // across the diagonal, where the nearest line changes, the force is continuous
  double worst = 0.0;
  Vector2 last = mic::grid_constraint(Vector2(0.01, 0.5 + 0.012), Vector2::Zero(), origin, h, k, 0.0).force;
  for (int i = 1; i <= 1000; ++i) {
    const double x = 0.01 + 0.005 * i / 1000.0;  // the point crosses dx = dy at x = 0.012
    const Vector2 f = mic::grid_constraint(Vector2(x, 0.5 + 0.012), Vector2::Zero(), origin, h, k, 0.0).force;
    worst = std::max(worst, (f - last).norm());
    last = f;
  }
  EXPECT_LT(worst, 0.01) << "N per 5 µm step";
}

/// The largest tick-to-tick change of the endpoint force over 3 s of a hand moving smoothly down
/// from the centre, the move of tick k at time t set by set_move(k, t, move), then
/// after(law, k, output) called (for checks).
template <class SetMove, class After>
double worst_step_on_a_smooth_hand(const Mic::Params& p, SetMove&& set_move, After&& after) {
  Mic law(manus(), p);
  auto in = at(kCentre, Vector2(0.05, -0.05), 0.0);
  law.reset(in);
  Vector2 last = Vector2::Zero();
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 0.001;
    in = at(kCentre + Vector2(0.02 * std::sin(t), -0.05 * t), Vector2(0.02 * std::cos(t), -0.05), t);
    in.period = Seconds(0.001);
    in.move.move_time_s = 1.0;
    set_move(k, t, in.move);
    const auto out = law.update(in);
    after(law, k, out);
    const Vector2 f = endpoint_force(manus(), in.joint.position, out.tau_joint);
    if (k > 0) worst = std::max(worst, (f - last).norm());
    last = f;
  }
  return worst;
}

TEST(MicConstraint, SwitchingReachToPathToFreeNeverStepsTheForce) {
  Mic::Params p = no_gravity();
  const double worst = worst_step_on_a_smooth_hand(
      p,
      [](int k, double, MoveGuidance<2>& m) {
        m.active = k < 2500;
        m.from = kCentre + Vector2(0.03, 0.0);  // a path 3 cm to the side of the hand
        m.to = kTarget + Vector2(0.03, 0.0);
        m.constrained = k >= 1000;
      },
      [](const Mic& law, int k, const Mic::Output&) { EXPECT_EQ(law.constrained(), k >= 1000 && k < 2500) << k; });
  // the path's spring is 500 N/m × 3 cm = 15 N when the mode switches: spread over the 50 ms blend
  EXPECT_LT(worst, p.max_force_N * 0.001 / p.switch_blend_s + 0.2) << "N per tick";
  ControllerConfig grid3;
  grid3.set("mic", "grid_spacing_m", "0.05");
  EXPECT_THROW((void)MinimalIntervention<robots::ManusVertical>::Params::from_config(grid3), ConfigError);
  EXPECT_DOUBLE_EQ(Mic::Params::from_config(grid3).grid_spacing, 0.05);
}

// ---- the moving target (002 Fig. 11)

/// A tick on MIT-MANUS with the hand at `hand` moving at v_hand, tracking a moving target at `target` with lead d_r.
ControlInput<2, 2> tracking(const Vector2& hand, const Vector2& v_hand, const Vector2& target, double t, double lead,
                            bool active = true) {
  auto in = at(hand, v_hand, t);
  in.period = Seconds(0.001);
  in.move.active = active;
  in.move.from = kCentre;
  in.move.to = target;
  in.move.moving_target = true;
  in.move.lead_distance_m = lead;
  return in;
}

// A target moving at constant velocity: a hand travelling with it inside the
// sphere of radius d_r feels nothing (the relative velocity is zero, the hand
// is ahead of the reference); a hand that falls behind by more than d_r is
// pushed toward the target, and the moving `to` never restarts anything.
TEST(MicTrack, TheSphereTravelsWithTheTargetAndOnlyALagBeyondItIsSupported) {
  Mic law(manus(), no_gravity());
  const Vector2 v_t(0.1, 0.0);
  const double lead = 0.03;
  auto input = [&](double t, const Vector2& offset, const Vector2& v_hand) {
    const Vector2 target = kCentre + Vector2(-0.1, -0.05) + v_t * t;
    return tracking(target + offset, v_hand, target, t, lead);
  };
  auto in = input(0.0, Vector2(-0.02, 0.0), v_t);
  law.reset(in);
  Mic behind = law;
  double worst = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    // 2 cm beside the target (inside the 3 cm sphere), moving with it: across ψ_z, so the medium
    // would damp the hand's own 0.1 m/s (1 N) if it acted on the absolute velocity
    const auto i1 = input(0.001 * k, Vector2(0.0, -0.02), v_t);
    const auto out = law.update(i1);
    EXPECT_TRUE(law.tracking());
    if (k > 100) worst = std::max(worst, endpoint_force(manus(), i1.joint.position, out.tau_joint).norm());
  }
  EXPECT_LT(worst, 1e-6) << "N: inside the sphere, moving with the target";
  Vector2 f = Vector2::Zero();
  for (int k = 0; k <= 1000; ++k) {
    const auto i2 = input(0.001 * k, Vector2(-0.05, 0.0), v_t);  // 5 cm behind: 2 cm beyond the sphere
    const auto out = behind.update(i2);
    f = endpoint_force(manus(), i2.joint.position, out.tau_joint);
    EXPECT_NEAR((out.x_ref - (i2.move.to - lead * Vector2::UnitX())).norm(), 0.0, 1e-9);
  }
  EXPECT_NEAR(f.x(), behind.stiffness() * 0.02, 1e-6) << "K_x times the lag beyond the sphere, toward the target";
  EXPECT_GT(f.x(), 1.0);
  EXPECT_NEAR(f.y(), 0.0, 1e-6);
  EXPECT_GT(behind.stiffness(), law.stiffness()) << "002 eq. (17) on the lag beyond d_r";
}

TEST(MicTrack, EnteringAndLeavingTheMovingTargetNeverStepsTheForce) {
  Mic::Params p = no_gravity();
  const double worst = worst_step_on_a_smooth_hand(
      p,
      [](int k, double t, MoveGuidance<2>& m) {
        m.active = k < 2500;
        m.from = kCentre;
        m.moving_target = k >= 1000;
        m.to = k >= 1000 ? Vector2(kTarget + Vector2(0.05 - 0.1 * t, 0.0)) : kTarget;
        m.lead_distance_m = 0.01;
      },
      [](const Mic& law, int k, const Mic::Output& out) {
        EXPECT_TRUE(out.tau_joint.allFinite());
        EXPECT_EQ(law.tracking(), k >= 1000 && k < 2500) << k;
      });
  EXPECT_LT(worst, p.max_force_N * 0.001 / p.switch_blend_s + 0.2) << "N per tick";
  ControllerConfig cfg;
  cfg.set("mic", "lead_distance_m", "0.05");
  EXPECT_DOUBLE_EQ(Mic::Params::from_config(cfg).lead_distance_m, 0.05);
  cfg.set("mic", "lead_distance_m", "-1");
  EXPECT_THROW((void)Mic::Params::from_config(cfg), ConfigError);
}

// d_r's rate is the reference's approach speed (eq. 12's sign): a shrinking lead asks the hand to
// close in, so it pushes harder than a steady lead of the same size; a tick without a lead holds
// the last one; a jump of the task's lead is followed smoothly (eq. 14's generator over lead_time_s).
TEST(MicTrack, AShrinkingLeadPushesHarderAMissingOneHoldsAndAJumpIsRateLimited) {
  const Vector2 target = kCentre + Vector2(-0.1, -0.05);
  auto input = [&](double t, double lead) {
    return tracking(target + Vector2(-0.05, 0.0), Vector2::Zero(), target, t, lead);
  };
  auto axial = [&](Mic& law, const ControlInput<2, 2>& in) {
    return endpoint_force(manus(), in.joint.position, law.update(in).tau_joint).x();
  };
  // The axial force less the spring's K_x (d_h − d_r) is the damping on the approach speeds: zero for a
  // steady lead (hand at rest), toward the target (> 0) while the lead shrinks (d_r from x_ref).
  auto damping_part = [&](Mic& law, const ControlInput<2, 2>& in) {
    const auto out = law.update(in);
    const double f = endpoint_force(manus(), in.joint.position, out.tau_joint).x();
    const double d_r = (in.move.to - out.x_ref).norm();
    return f - law.stiffness() * ((in.move.to - in.task.position).norm() - d_r);
  };
  Mic steady(manus(), no_gravity()), shrinking(manus(), no_gravity());
  steady.reset(input(0.0, 0.03));
  shrinking.reset(input(0.0, 0.03));
  double f_steady = 0.0, f_shrinking = 0.0;
  for (int k = 0; k <= 300; ++k) {
    const double t = 0.001 * k;
    f_steady = damping_part(steady, input(t, 0.03));
    f_shrinking = damping_part(shrinking, input(t, k < 200 ? 0.03 : 0.03 - 0.05 * (t - 0.2)));  // −0.05 m/s
  }
  EXPECT_NEAR(f_steady, 0.0, 1e-6);
  EXPECT_GT(f_shrinking, 0.1) << "N: the reference approaches, the damping pushes toward the target";
  f_steady = endpoint_force(manus(), input(0.3, 0.03).joint.position, steady.update(input(0.3, 0.03)).tau_joint).x();
  // a missing lead holds the last one: no change of force
  Mic holding = steady;
  const double f_before = axial(holding, input(0.301, 0.03));
  const double f_nan = axial(holding, input(0.302, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_NEAR(f_nan, f_before, 0.05);
  // a lead that jumps from 3 cm to 0: d_r follows it over lead_time_s (0.3 s), smoothly
  Mic jumping = steady;
  double worst = 0.0, last = axial(jumping, input(0.301, 0.03));
  for (int k = 302; k < 800; ++k) {
    const double f = axial(jumping, input(0.001 * k, 0.0));
    worst = std::max(worst, std::abs(f - last));
    last = f;
  }
  EXPECT_LT(worst, 1.0) << "N per tick";
  EXPECT_GT(last, f_steady + 10.0 * 0.02) << "and the force did rise: K_x times the 3 cm more of lag";
}

// Entering the moving target within the blend of another switch: the held tick does not add the
// old blend a second time.
TEST(MicTrack, ReenteringWithinABlendDoesNotDoubleTheForce) {
  Mic law(manus(), no_gravity());
  const Vector2 target = kCentre + Vector2(-0.1, -0.05);
  auto input = [&](int k, bool active) {
    return tracking(target + Vector2(-0.05, 0.0), Vector2::Zero(), target, 0.001 * k, 0.01, active);
  };
  Mic control(manus(), no_gravity());  // the same without the gap
  law.reset(input(0, true));
  control.reset(input(0, true));
  double f_max = 0.0, f_control = 0.0;
  for (int k = 0; k < 400; ++k) {
    const auto in = input(k, k != 300);  // one tick without a move at 0.3 s
    const double f = endpoint_force(manus(), in.joint.position, law.update(in).tau_joint).norm();
    const double fc = endpoint_force(manus(), in.joint.position, control.update(input(k, true)).tau_joint).norm();
    if (k >= 300) {
      f_max = std::max(f_max, f);
      f_control = std::max(f_control, fc);
    }
  }
  EXPECT_GT(f_control, 1.0);
  EXPECT_LT(f_max, f_control + 0.1) << "N: no doubled force after the re-entry (the force grows with K_x anyway)";
}

}  // namespace
