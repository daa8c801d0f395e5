// The simulated plant: energy conservation of RK4 at 10 kHz, the work
// bookkeeping, exact dynamics, torque saturation and the current loop.

#include "backdrive/hal/sim/plant.hpp"
#include "test_sim_models.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using backdrive::JointState;
using backdrive::Vector;
using backdrive::Vector1;
using backdrive::Vector2;
using backdrive::hal::sim::FreeSpace;
using backdrive::hal::sim::Plant;
using backdrive::hal::sim::PlantParams;

template <class M>
PlantParams<M::kDof> frictionless() {
  PlantParams<M::kDof> p;
  p.friction_scale = 0.0;
  p.current_loop_time_constant_s = 0.0;
  return p;
}

// Max |E(t) − E(0)| over 10 s of an unforced, frictionless plant stepped at 1 kHz
// (RK4 substeps at 10 kHz), relative to the energy scale `scale`.
template <class M>
double energy_drift(const M& model, const JointState<M::kDof>& x0, double scale) {
  Plant<M> plant(model, frictionless<M>());
  plant.reset(x0);
  const double e0 = plant.total_energy();
  double worst = 0.0;
  const Vector<M::kDof> zero = Vector<M::kDof>::Zero();
  const Vector<M::kTaskDim> no_force = Vector<M::kTaskDim>::Zero();
  for (int k = 0; k < 10000; ++k) {
    plant.step(zero, no_force, 0.001);
    worst = std::max(worst, std::abs(plant.total_energy() - e0));
  }
  return worst / scale;
}

TEST(SimPlant, SubstepsAtLeastTheInternalRate) {
  Plant<simtest::Slider> plant(simtest::Slider{}, PlantParams<1>{});
  EXPECT_EQ(plant.substeps(0.001), 10);
  EXPECT_EQ(plant.substeps(0.00101), 11);
  EXPECT_EQ(plant.substeps(1e-5), 1);
}

TEST(SimPlant, EnergyConservedSliderWithGravity) {
  simtest::Slider m;
  JointState<1> x0;
  x0.velocity << 3.0;  // thrown up: kinetic <-> potential
  const double scale = 0.5 * m.mass * 9.0;
  const double drift = energy_drift(m, x0, scale);
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift;
}

TEST(SimPlant, EnergyConservedTwoLinkWithGravity) {
  simtest::TwoLink m;
  m.g0 = 9.81;  // vertical plane: a chaotic double pendulum
  JointState<2> x0;
  x0.position << 0.3, 1.2;
  x0.velocity << 1.0, -2.0;
  Plant<simtest::TwoLink> probe(m, frictionless<simtest::TwoLink>());
  probe.reset(x0);
  const double scale = probe.kinetic_energy() + (m.m1 + m.m2) * m.g0 * (m.l1 + m.l2);
  const double drift = energy_drift(m, x0, scale);
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift;
}

TEST(SimPlant, EnergyConservedTwoLinkHorizontal) {
  simtest::TwoLink m;
  JointState<2> x0;
  x0.position << 0.1, 1.5;
  x0.velocity << 2.0, 3.0;
  Plant<simtest::TwoLink> probe(m, frictionless<simtest::TwoLink>());
  probe.reset(x0);
  const double drift = energy_drift(m, x0, probe.kinetic_energy());
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift;
}

TEST(SimPlant, FreeFallMatchesClosedForm) {
  simtest::Slider m;
  Plant<simtest::Slider> plant(m, frictionless<simtest::Slider>());
  const Vector1 tau = Vector1::Constant(5.0);
  for (int k = 0; k < 1000; ++k) plant.step(tau, Vector1::Zero(), 0.001);
  const double a = (5.0 - m.mass * m.g0) / m.mass;
  EXPECT_NEAR(plant.state().position(0), 0.5 * a, 1e-9);
  EXPECT_NEAR(plant.state().velocity(0), a, 1e-9);
  EXPECT_NEAR(plant.time(), 1.0, 1e-9);
}

TEST(SimPlant, ExternalForceEntersThroughJacobianTranspose) {
  simtest::TwoLink m;
  JointState<2> x0;
  x0.position << 0.2, 1.3;
  Plant<simtest::TwoLink> plant(m, frictionless<simtest::TwoLink>());
  plant.reset(x0);
  const Vector2 f(3.0, -1.0);
  plant.step(Vector2::Zero(), f, 1e-4);  // one substep from rest: q̈ ≈ B⁻¹ Jᵀ F
  const Vector2 qdd_expected = mass_matrix(m, x0.position).ldlt().solve(jacobian(m, x0.position).transpose() * f);
  EXPECT_NEAR(plant.state().velocity(0) / 1e-4, qdd_expected(0), 1e-3 * std::abs(qdd_expected(0)) + 1e-6);
  EXPECT_NEAR(plant.state().velocity(1) / 1e-4, qdd_expected(1), 1e-3 * std::abs(qdd_expected(1)) + 1e-6);
}

TEST(SimPlant, WorkBalanceWithFrictionMotorAndForce) {
  simtest::TwoLink m;
  m.g0 = 9.81;
  m.viscous = 0.3;
  PlantParams<2> p;
  p.extra_coulomb << 0.2, 0.1;
  p.current_loop_time_constant_s = 0.001;
  Plant<simtest::TwoLink> plant(m, p);
  JointState<2> x0;
  x0.position << 0.4, 1.0;
  plant.reset(x0);
  const double e0 = plant.total_energy();
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 0.001;
    const Vector2 tau(2.0 * std::sin(3.0 * t), 1.0 * std::cos(2.0 * t));
    const Vector2 f(1.5 * std::sin(t), -0.5);
    plant.step(tau, f, 0.001);
  }
  const auto& w = plant.work();
  EXPECT_GT(w.dissipated, 0.0);
  EXPECT_GT(std::abs(w.motor), 0.01);
  const double balance = plant.total_energy() - e0 - (w.motor + w.environment - w.dissipated);
  EXPECT_NEAR(balance, 0.0, 1e-6);
}

TEST(SimPlant, TorqueSaturatesAtModelPeak) {
  simtest::Slider m;  // tau_peak 100 N
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.0;
  Plant<simtest::Slider> plant(m, p);
  plant.step(Vector1::Constant(1000.0), Vector1::Zero(), 0.001);
  EXPECT_DOUBLE_EQ(plant.motor_torque()(0), 100.0);
  plant.step(Vector1::Constant(-1e6), Vector1::Zero(), 0.001);
  EXPECT_DOUBLE_EQ(plant.motor_torque()(0), -100.0);
  plant.step(Vector1::Constant(42.0), Vector1::Zero(), 0.001);
  EXPECT_DOUBLE_EQ(plant.motor_torque()(0), 42.0);
}

TEST(SimPlant, TorqueLimitOverrideAndSaturatedDynamics) {
  simtest::Slider m;
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.0;
  p.friction_scale = 0.0;
  p.tau_max << 30.0;
  Plant<simtest::Slider> plant(m, p);
  EXPECT_DOUBLE_EQ(plant.torque_limit()(0), 30.0);
  for (int k = 0; k < 100; ++k) plant.step(Vector1::Constant(500.0), Vector1::Zero(), 0.001);
  const double a = (30.0 - m.mass * m.g0) / m.mass;  // saturated force, not 500 N
  EXPECT_NEAR(plant.state().velocity(0), a * 0.1, 1e-9);
}

TEST(SimPlant, CurrentLoopLagsCommand63PercentAtTimeConstant) {
  simtest::Slider m;
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.002;
  Plant<simtest::Slider> plant(m, p);
  plant.step(Vector1::Constant(10.0), Vector1::Zero(), 0.001);
  EXPECT_NEAR(plant.motor_torque()(0), 10.0 * (1.0 - std::exp(-0.5)), 1e-9);
  plant.step(Vector1::Constant(10.0), Vector1::Zero(), 0.001);  // t = T
  EXPECT_NEAR(plant.motor_torque()(0), 10.0 * (1.0 - std::exp(-1.0)), 1e-9);
  EXPECT_NEAR(plant.motor_torque()(0) / 10.0, 0.632, 1e-3);
  for (int k = 0; k < 20; ++k) plant.step(Vector1::Constant(10.0), Vector1::Zero(), 0.001);
  EXPECT_NEAR(plant.motor_torque()(0), 10.0, 1e-3);
}

TEST(SimPlant, DisabledAmplifierGivesZeroTorque) {
  simtest::Slider m;
  PlantParams<1> p;
  p.gravity_scale = 0.0;
  Plant<simtest::Slider> plant(m, p);
  plant.step(Vector1::Constant(20.0), Vector1::Zero(), 0.01);
  EXPECT_GT(plant.motor_torque()(0), 10.0);
  plant.set_amplifier_enabled(false);
  EXPECT_EQ(plant.motor_torque()(0), 0.0);
  const double v = plant.state().velocity(0);
  plant.step(Vector1::Constant(20.0), Vector1::Zero(), 0.01);
  EXPECT_EQ(plant.motor_torque()(0), 0.0);
  EXPECT_LE(plant.state().velocity(0), v);  // only friction acts: no acceleration
}

TEST(SimPlant, NonFiniteCommandNeverReachesTheMotor) {
  simtest::Slider m;
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.0;
  Plant<simtest::Slider> plant(m, p);
  plant.step(Vector1::Constant(std::nan("")), Vector1::Zero(), 0.001);
  EXPECT_EQ(plant.motor_torque()(0), 0.0);
  EXPECT_TRUE(std::isfinite(plant.state().position(0)));
}

TEST(SimPlant, MassScaleMakesAHeavierPlant) {
  simtest::Slider m;
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.0;
  p.friction_scale = 0.0;
  p.gravity_scale = 0.0;
  p.mass_scale = 2.0;
  Plant<simtest::Slider> plant(m, p);
  for (int k = 0; k < 100; ++k) plant.step(Vector1::Constant(8.0), Vector1::Zero(), 0.001);
  EXPECT_NEAR(plant.state().velocity(0), 8.0 / (2.0 * m.mass) * 0.1, 1e-9);
}

TEST(SimPlant, EnvironmentCoupledStepUsesTheEnvironment) {
  simtest::Slider m;
  Plant<simtest::Slider> plant(m, frictionless<simtest::Slider>());
  FreeSpace<1> free;
  Plant<simtest::Slider> reference(m, frictionless<simtest::Slider>());
  for (int k = 0; k < 100; ++k) {
    plant.step(Vector1::Constant(1.0), free, k * 0.001, 0.001);
    reference.step(Vector1::Constant(1.0), Vector1::Zero(), 0.001);
  }
  EXPECT_EQ(plant.state().position(0), reference.state().position(0));
  EXPECT_EQ(plant.handle().position(0), plant.state().position(0));
}

}  // namespace

namespace {

TEST(SimPlant, DynamicsTermsFastPathGivesTheSameMotion) {
  static_assert(backdrive::hal::sim::ProvidesDynamicsTerms<simtest::TwoLinkFast>);
  static_assert(!backdrive::hal::sim::ProvidesDynamicsTerms<simtest::TwoLink>);
  simtest::TwoLinkFast fast;
  fast.g0 = 9.81;
  simtest::TwoLink slow = fast;
  JointState<2> x0;
  x0.position << 0.3, 1.2;
  x0.velocity << 0.5, -1.0;
  Plant<simtest::TwoLinkFast> a(fast, PlantParams<2>{});
  Plant<simtest::TwoLink> b(slow, PlantParams<2>{});
  a.reset(x0);
  b.reset(x0);
  backdrive::hal::sim::SpringDamperWall<2>::Params wp;
  wp.position = forward_kinematics(slow, x0.position) + Vector2(0.0, -0.02);
  wp.normal << 0.0, 1.0;
  backdrive::hal::sim::SpringDamperWall<2> wa(wp), wb(wp);
  for (int k = 0; k < 2000; ++k) {
    const Vector2 tau(std::sin(k * 0.01), 0.5);
    a.step(tau, wa, k * 0.001, 0.001);
    b.step(tau, wb, k * 0.001, 0.001);
  }
  EXPECT_NEAR((a.state().position - b.state().position).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.state().velocity - b.state().velocity).norm(), 0.0, 1e-10);
  EXPECT_NEAR(a.work().environment, b.work().environment, 1e-9);
  EXPECT_NE(a.work().environment, 0.0);  // the wall was touched
}

}  // namespace

namespace {

TEST(SimPlant, EndStopsHoldTheJointAndKeepTheEnergyBalance) {
  simtest::Slider m;
  m.limits.q_min << 0.0;
  m.limits.q_max << 0.5;
  PlantParams<1> p;
  p.current_loop_time_constant_s = 0.0;
  p.joint_stop_stiffness << 50000.0;
  p.joint_stop_damping << 100.0;
  Plant<simtest::Slider> plant(m, p);
  JointState<1> x0;
  x0.position << 0.2;
  plant.reset(x0);
  const double e0 = plant.total_energy();
  for (int k = 0; k < 2000; ++k) plant.step(Vector1::Zero(), Vector1::Zero(), 0.001);  // falls onto the stop
  EXPECT_NEAR(plant.state().position(0), -m.mass * m.g0 / 50000.0, 1e-5);
  const auto& w = plant.work();
  // (the damper's force jumps at contact, so RK4 is locally first order there: 1e-4 J of 4 J)
  EXPECT_NEAR(plant.total_energy() - e0, w.motor + w.environment - w.dissipated, 1e-4);
  EXPECT_GT(w.dissipated, 0.9 * m.mass * m.g0 * 0.2 - 0.5);  // the fall's energy went into friction and the stop
  // Driven up into the upper stop with 300 N: held at q_max + (300 − m·g)/k.
  for (int k = 0; k < 2000; ++k) plant.step(Vector1::Constant(300.0), Vector1::Zero(), 0.001);
  EXPECT_NEAR(plant.state().position(0), 0.5 + (100.0 - m.mass * m.g0) / 50000.0, 2e-5);  // tau_peak 100
}

TEST(SimPlant, NoEndStopsByDefault) {
  simtest::Slider m;
  m.limits.q_min << 0.0;
  Plant<simtest::Slider> plant(m, PlantParams<1>{});
  for (int k = 0; k < 500; ++k) plant.step(Vector1::Zero(), Vector1::Zero(), 0.001);
  EXPECT_LT(plant.state().position(0), -0.5);  // falls through: stops are opt-in
}

TEST(SimPlant, PlantFrictionIsTheDocumentedLaw) {
  // f_p = friction_scale·friction + b_extra·q̇ + (c_extra + s_extra·exp(−(q̇/v_s)²))·tanh(q̇/v_c),
  // against std::tanh and std::exp, on both sides of where the Stribeck term is skipped (u² >= 690)
  simtest::Slider m;
  PlantParams<1> p;
  p.friction_scale = 0.8;
  p.extra_viscous << 0.3;
  p.extra_coulomb << 0.4;
  p.extra_stribeck << 0.12;
  p.coulomb_velocity_scale = 1e-3;
  p.stribeck_velocity = 0.05;
  Plant<simtest::Slider> plant(m, p);
  for (double v = -3.0; v <= 3.0; v += 1e-3) {
    const Vector1 qd = Vector1::Constant(v);
    const double model = m.coulomb * std::tanh(v / m.v_smooth) + m.viscous * v;
    const double u = v / p.stribeck_velocity;
    const double expected =
        0.8 * model + 0.3 * v + (0.4 + 0.12 * std::exp(-u * u)) * std::tanh(v / p.coulomb_velocity_scale);
    EXPECT_NEAR(plant.plant_friction(Vector1::Zero(), qd)(0), expected, 1e-15) << v;
    EXPECT_GE(v * plant.plant_friction(Vector1::Zero(), qd)(0), 0.0) << v;
  }
}

}  // namespace
