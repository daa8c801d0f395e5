// What holds the handle: wall, passive arm, active patient, scripted hand,
// alone and coupled to a plant.

#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/plant.hpp"
#include "test_sim_models.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using backdrive::JointState;
using backdrive::TaskState;
using backdrive::Vector1;
using backdrive::Vector2;
using namespace backdrive::hal::sim;

TaskState<2> at(double x, double y, double vx = 0.0, double vy = 0.0) {
  TaskState<2> s;
  s.position << x, y;
  s.velocity << vx, vy;
  return s;
}

JointState<2> two_link_start() {
  JointState<2> s;
  s.position << 0.3, 1.6;
  return s;
}

TEST(SimWall, PushesOnlyWhenPenetrating) {
  SpringDamperWall<2>::Params p;
  p.position << 0.5, 0.0;
  p.normal << -2.0, 0.0;  // wall occupies x > 0.5, free space toward −x; normalized
  p.stiffness = 5000.0;
  p.damping = 50.0;
  SpringDamperWall<2> wall(p);
  EXPECT_EQ(wall.force_world(0.0, at(0.4, 0.0)), Vector2::Zero());
  EXPECT_EQ(wall.force_world(0.0, at(0.5, 0.3)), Vector2::Zero());
  const Vector2 f = wall.force_world(0.0, at(0.51, 0.2));
  EXPECT_NEAR(f(0), -5000.0 * 0.01, 1e-9);
  EXPECT_NEAR(f(1), 0.0, 1e-12);
  EXPECT_NEAR(wall.penetration(), 0.01, 1e-12);
  EXPECT_NEAR(wall.stored_energy(), 0.5 * 5000.0 * 1e-4, 1e-9);
  // Moving in: damping adds; leaving fast: never pulls.
  EXPECT_LT(wall.force_world(0.0, at(0.51, 0.0, 0.2, 0.0))(0), f(0));
  EXPECT_EQ(wall.force_world(0.0, at(0.51, 0.0, -5.0, 0.0)), Vector2::Zero());
}

TEST(SimWall, SliderRestsOnWallAtWeightOverStiffness) {
  simtest::Slider m;
  PlantParams<1> pp;
  pp.current_loop_time_constant_s = 0.0;
  Plant<simtest::Slider> plant(m, pp);
  JointState<1> x0;
  x0.position << 0.05;  // 5 cm above the floor
  plant.reset(x0);
  SpringDamperWall<1>::Params wp;
  wp.normal << 1.0;  // floor at 0, free space above
  wp.stiffness = 20000.0;
  wp.damping = 100.0;
  SpringDamperWall<1> floor(wp);
  for (int k = 0; k < 3000; ++k) plant.step(Vector1::Zero(), floor, k * 0.001, 0.001);
  EXPECT_NEAR(plant.state().position(0), -m.mass * m.g0 / wp.stiffness, 1e-5);
  EXPECT_NEAR(plant.last_force_env_world()(0), m.mass * m.g0, 0.05);
}

TEST(SimWall, StiffWallStableAtTheInternalRate) {
  simtest::TwoLink m;
  PlantParams<2> pp;
  pp.friction_scale = 0.0;
  Plant<simtest::TwoLink> plant(m, pp);
  JointState<2> s = two_link_start();
  plant.reset(s);
  const Vector2 x0 = plant.handle().position;
  SpringDamperWall<2>::Params wp;
  wp.position = x0;  // touching
  wp.normal << -1.0, 0.0;
  wp.stiffness = 100000.0;  // 100 kN/m
  wp.damping = 0.0;
  SpringDamperWall<2> wall(wp);
  // Push the handle into the wall with a constant Cartesian force.
  const Vector2 f_push(20.0, 0.0);
  double max_depth = 0.0, late_max_depth = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const Vector2 tau = jacobian(m, plant.state().position).transpose() * f_push;
    plant.step(tau, wall, k * 0.001, 0.001);
    const double d = plant.handle().position(0) - wp.position(0);
    max_depth = std::max(max_depth, d);
    if (k >= 1800) late_max_depth = std::max(late_max_depth, d);
  }
  EXPECT_TRUE(std::isfinite(plant.state().velocity.norm()));
  // 20 N step into an undamped 100 kN/m wall: 0.2 mm static, the oscillation
  // peaks at twice that, and the zero-order hold at 10 kHz does not make it grow.
  EXPECT_GT(max_depth, 0.35e-3);
  EXPECT_LT(max_depth, 0.45e-3);
  EXPECT_LT(late_max_depth, 0.45e-3);
}

TEST(SimPassiveArm, CouplingForceAndItsOwnDynamics) {
  PassiveArm<2>::Params p;
  p.mass = 1.0;
  p.coupling_stiffness = 100.0;
  p.coupling_damping = 0.0;
  p.rest_stiffness = 0.0;
  p.rest_damping = 0.0;
  PassiveArm<2> arm(p);
  arm.reset(1);
  EXPECT_EQ(arm.force_world(0.0, at(0.0, 0.0)), Vector2::Zero());  // starts at the handle
  // Handle held 1 cm away: the arm oscillates about it with ω = sqrt(k/m) = 10 rad/s.
  const double pi = 3.141592653589793;
  Vector2 f = Vector2::Zero();
  for (int k = 1; k <= 1000; ++k) {
    const double t = k * 1e-3 * (pi / 10.0);  // over half a period
    f = arm.force_world(t, at(0.01, 0.0));
  }
  EXPECT_NEAR(arm.arm_position()(0), 0.02, 1e-6);  // x_a = 0.01(1 − cos ωt), at ωt = π
  EXPECT_NEAR(f(0), 100.0 * 0.01, 1e-4);
}

TEST(SimPassiveArm, Dissipates) {
  simtest::TwoLink m;
  PlantParams<2> pp;
  pp.friction_scale = 0.0;  // only the arm can take the energy away
  Plant<simtest::TwoLink> plant(m, pp);
  JointState<2> s = two_link_start();
  s.velocity << 1.0, -0.5;
  plant.reset(s);
  PassiveArm<2>::Params ap;
  PassiveArm<2> arm(ap);
  arm.reset(3);
  arm.force_world(0.0, plant.handle());  // the arm starts attached, moving with the handle
  const double plant_e0 = plant.total_energy();
  const double e0 = plant.total_energy() + arm.stored_energy();
  double prev = e0;
  double worst_rise = 0.0;
  for (int k = 0; k < 5000; ++k) {
    plant.step(Vector2::Zero(), arm, k * 0.001, 0.001);
    const double e = plant.total_energy() + arm.stored_energy();
    worst_rise = std::max(worst_rise, e - prev);
    prev = e;
  }
  EXPECT_LT(prev, 0.05 * e0);
  EXPECT_LT(worst_rise, 1e-4 * e0);  // (practically) never gains energy
  EXPECT_LT(plant.work().environment, -0.9 * plant_e0);  // the arm took the plant's energy
}

TEST(SimPatient, StrongPatientReachesTarget) {
  simtest::TwoLink m;  // horizontal plane, small viscous friction
  Plant<simtest::TwoLink> plant(m, PlantParams<2>{});
  plant.reset(two_link_start());
  ActivePatient<2>::Params pp;
  pp.strength_N = 60.0;
  pp.onset_delay_s = 0.25;
  pp.movement_duration_s = 1.0;
  pp.tremor_amplitude_N = 0.5;
  pp.tremor_frequency_hz = 6.0;
  ActivePatient<2> patient(pp);
  patient.reset(7);
  const Vector2 start = plant.handle().position;
  const Vector2 target = start + Vector2(0.10, -0.05);
  patient.set_target(target, 0.0);
  double moved_before_onset = 0.0;
  for (int k = 0; k < 3000; ++k) {
    plant.step(Vector2::Zero(), patient, k * 0.001, 0.001);
    if ((k + 1) * 0.001 <= 0.2) moved_before_onset = std::max(moved_before_onset, (plant.handle().position - start).norm());
  }
  EXPECT_LT(moved_before_onset, 5e-4);  // waits for the onset delay
  EXPECT_LT((plant.handle().position - target).norm(), 0.005);
  EXPECT_LT(patient.last_force_world().norm(), 1.0);  // at the target only tremor remains
}

TEST(SimPatient, WeakPatientIsLimitedByStrength) {
  ActivePatient<2>::Params pp;
  pp.strength_N = 2.0;
  pp.onset_delay_s = 0.0;
  pp.movement_duration_s = 0.5;
  ActivePatient<2> patient(pp);
  patient.reset(1);
  const TaskState<2> h = at(0.0, 0.4);
  patient.force_world(0.0, h);
  patient.set_target(Vector2(0.2, 0.4), 0.0);
  double max_f = 0.0;
  for (int k = 0; k < 1000; ++k) max_f = std::max(max_f, patient.force_world(k * 0.001, h).norm());
  EXPECT_NEAR(max_f, 2.0, 1e-9);
}

TEST(SimPatient, IntentIsMinimumJerkWithPerpendicularDrift) {
  ActivePatient<2>::Params pp;
  pp.onset_delay_s = 0.3;
  pp.movement_duration_s = 1.0;
  pp.drift_m = 0.02;
  ActivePatient<2> patient(pp);
  patient.reset(11);
  const TaskState<2> h = at(0.0, 0.0);
  patient.force_world(0.0, h);
  patient.set_target(Vector2(0.1, 0.0), 0.0);
  patient.force_world(0.3 + 0.5, h);  // τ = 0.5
  const auto& i = patient.intent();
  EXPECT_NEAR(i.position(0), 0.05, 1e-12);  // s(0.5) = 0.5 (10/8 − 15/16 + 6/32)
  EXPECT_NEAR(std::abs(i.position(1)), 0.02, 1e-12);
  EXPECT_NEAR(i.velocity(0), 0.1 * 1.875, 1e-9);  // peak speed 1.875·D/T
  patient.force_world(1.3, h);
  EXPECT_NEAR(patient.intent().position(0), 0.1, 1e-12);
  EXPECT_NEAR(patient.intent().position(1), 0.0, 1e-12);
}

TEST(SimPatient, TremorAtItsFrequencyAndAmplitude) {
  ActivePatient<2>::Params pp;
  pp.tremor_amplitude_N = 1.5;
  pp.tremor_frequency_hz = 5.0;
  ActivePatient<2> patient(pp);
  patient.reset(5);
  const TaskState<2> h = at(0.1, 0.3);
  double max_f = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const Vector2 f = patient.force_world(k * 1e-3, h);  // no target: holds, only tremor
    max_f = std::max(max_f, f.norm());
    const Vector2 f_later = patient.force_world(k * 1e-3 + 0.2, h);  // one period later
    EXPECT_NEAR((f - f_later).norm(), 0.0, 1e-9);
  }
  EXPECT_NEAR(max_f, 1.5, 1e-3);
}

TEST(SimPatient, DeterministicFromSeed) {
  ActivePatient<2>::Params pp;
  pp.tremor_amplitude_N = 1.0;
  pp.force_noise_std_N = 0.3;
  pp.drift_m = 0.01;
  ActivePatient<2> a(pp), b(pp), c(pp);
  a.reset(42);
  b.reset(42);
  c.reset(43);
  bool differs = false;
  for (int k = 0; k < 500; ++k) {
    const TaskState<2> h = at(0.01 * std::sin(k * 0.01), 0.4);
    if (k == 100) {
      a.set_target(Vector2(0.1, 0.4), 0.1);
      b.set_target(Vector2(0.1, 0.4), 0.1);
      c.set_target(Vector2(0.1, 0.4), 0.1);
    }
    const Vector2 fa = a.force_world(k * 1e-3, h);
    const Vector2 fb = b.force_world(k * 1e-3, h);
    const Vector2 fc = c.force_world(k * 1e-3, h);
    ASSERT_EQ(fa, fb);
    differs = differs || fa != fc;
  }
  EXPECT_TRUE(differs);
}

TEST(SimScriptedHand, WaypointPathAndReaction) {
  ScriptedHand<2>::Params p;
  p.waypoints = {{0.0, Vector2(0.0, 0.4)}, {1.0, Vector2(0.1, 0.4)}, {2.0, Vector2(0.1, 0.5)}};
  ScriptedHand<2> hand(p);
  EXPECT_EQ(hand.scripted(-1.0).position, Vector2(0.0, 0.4));
  EXPECT_NEAR((hand.scripted(0.5).position - Vector2(0.05, 0.4)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hand.scripted(0.5).velocity - Vector2(0.1, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hand.scripted(1.5).position - Vector2(0.1, 0.45)).norm(), 0.0, 1e-12);
  EXPECT_EQ(hand.scripted(9.0).position, Vector2(0.1, 0.5));
  EXPECT_EQ(hand.scripted(9.0).velocity, Vector2::Zero());
  const Vector2 f = hand.force_world(0.5, at(0.05, 0.399));
  EXPECT_NEAR(f(1), 20000.0 * 0.001, 1e-9);
  EXPECT_NEAR(f(0), 200.0 * 0.1, 1e-9);
  EXPECT_EQ(hand.hand_reaction_world(), Vector2(-f));
}

TEST(SimScriptedHand, DrivesThePlantAlongItsPath) {
  simtest::TwoLink m;
  Plant<simtest::TwoLink> plant(m, PlantParams<2>{});
  plant.reset(two_link_start());
  const Vector2 x0 = plant.handle().position;
  ScriptedHand<2>::Params p;
  p.waypoints = {{0.0, x0}, {1.0, x0 + Vector2(0.08, 0.0)}, {2.0, x0 + Vector2(0.08, 0.06)}};
  ScriptedHand<2> hand(p);
  double worst = 0.0;
  for (int k = 0; k < 2500; ++k) {
    plant.step(Vector2::Zero(), hand, k * 0.001, 0.001);
    const double t = (k + 1) * 0.001;
    if (t > 0.1) worst = std::max(worst, (plant.handle().position - hand.scripted(t).position).norm());
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR((plant.handle().position - (x0 + Vector2(0.08, 0.06))).norm(), 0.0, 1e-4);
}

TEST(SimScriptedHand, SinePath) {
  ScriptedHand<1>::Params p;
  p.use_sine = true;
  p.sine.center << 0.2;
  p.sine.amplitude << 0.01;
  p.sine.frequency_hz = 2.0;
  ScriptedHand<1> hand(p);
  EXPECT_NEAR(hand.scripted(0.125).position(0), 0.21, 1e-12);  // quarter period
  EXPECT_NEAR(hand.scripted(0.0).velocity(0), 0.01 * 2.0 * 3.141592653589793 * 2.0, 1e-12);
}

TEST(SimEnvironment, RejectsBadParameters) {
  SpringDamperWall<2>::Params w;
  w.normal = Vector2::Zero();
  EXPECT_THROW(SpringDamperWall<2>{w}, std::invalid_argument);
  PassiveArm<2>::Params a;
  a.mass = 0.0;
  EXPECT_THROW(PassiveArm<2>{a}, std::invalid_argument);
  ScriptedHand<2>::Params h;  // no waypoints
  EXPECT_THROW(ScriptedHand<2>{h}, std::invalid_argument);
  h.waypoints = {{1.0, Vector2::Zero()}, {1.0, Vector2::Zero()}};
  EXPECT_THROW(ScriptedHand<2>{h}, std::invalid_argument);
  ActivePatient<2>::Params pa;
  pa.movement_duration_s = 0.0;
  EXPECT_THROW(ActivePatient<2>{pa}, std::invalid_argument);
}

}  // namespace

namespace {

TEST(SimPatient, ThreeAxisDriftIsHorizontalAndOneAxisHasNone) {
  using backdrive::Vector3;
  ActivePatient<3>::Params pp;
  pp.onset_delay_s = 0.0;
  pp.movement_duration_s = 1.0;
  pp.drift_m = 0.02;
  ActivePatient<3> p3(pp);
  p3.reset(2);
  TaskState<3> h;
  p3.force_world(0.0, h);
  p3.set_target(Vector3(0.1, 0.0, 0.1), 0.0);
  p3.force_world(0.5, h);
  const Vector3 off = p3.intent().position - Vector3(0.05, 0.0, 0.05);
  EXPECT_NEAR(off.norm(), 0.02, 1e-12);
  EXPECT_NEAR(off(2), 0.0, 1e-12);                               // horizontal
  EXPECT_NEAR(off.dot(Vector3(0.1, 0.0, 0.1)), 0.0, 1e-12);      // perpendicular to the movement

  ActivePatient<1>::Params p1p = {};
  p1p.onset_delay_s = 0.0;
  p1p.drift_m = 0.02;
  ActivePatient<1> p1(p1p);
  p1.reset(2);
  TaskState<1> h1;
  p1.force_world(0.0, h1);
  p1.set_target(Vector1::Constant(0.1), 0.0);
  p1.force_world(0.75, h1);
  EXPECT_NEAR(p1.intent().position(0), 0.05, 1e-12);  // τ = 0.5: exactly halfway, no drift in 1-D
}

}  // namespace
