// Passivity observer and controller (Hannaford & Ryu 2002) at the handle port.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/passivity.hpp"

#include <gtest/gtest.h>

using namespace backdrive;
using namespace backdrive::controllers;
using ctl_test::Slider;
using ctl_test::input1;

namespace {
/// A law that returns a fixed torque, to see what the layer adds.
class Constant final : public Controller<1, 1> {
 public:
  explicit Constant(double tau) : tau_(tau) {}
  void reset(const Input&) noexcept override {}
  Output update(const Input&) noexcept override {
    Output o;
    o.tau_joint << tau_;
    return o;
  }

 private:
  double tau_;
};
}  // namespace

// Sign convention: positive = energy from the environment into the robot. A
// spring environment F_e = −k x compressed by the robot moving out from 0 to
// x_1 has received ½ k x_1² from the robot: E = −½ k x_1² (trapezoid is exact).
TEST(PassivityObserver, IntegratesPortEnergyWithTheDocumentedSign) {
  PassivityObserver<1> po;
  po.reset();
  const double k = 2000.0;
  for (int n = 0; n <= 100; ++n) {
    const double x = 1e-4 * n;
    po.update(Vector1(x), Vector1(-k * x));
  }
  EXPECT_NEAR(po.energy(), -0.5 * k * 0.01 * 0.01, 1e-12);
  // Pushing the robot along with the force: energy flows in.
  PassivityObserver<1> in;
  in.reset();
  for (int n = 0; n <= 10; ++n) in.update(Vector1(0.001 * n), Vector1(5.0));
  EXPECT_NEAR(in.energy(), 5.0 * 0.01, 1e-12);
  EXPECT_NEAR(in.min_energy(), 0.0, 1e-15);
}

TEST(PassivityController, AddsExactlyTheDampingThatDissipatesTheExcess) {
  PassivityParams p;
  p.controller_enabled = true;
  p.max_damping = 1e6;
  p.max_force_N = 1e5;
  PassivityLayer<Slider> layer(Slider{}, std::make_unique<Constant>(1.0), p);
  layer.reset(input1(0.0, 0.0, 0.0));
  // The robot moves +1 mm against a force of −10 N: E = −0.01 J.
  const double dt = 0.001, v = 1.0;
  auto out = layer.update(input1(0.001, v, -10.0));
  const double e = -0.5 * (0.0 + 10.0) * 0.001;  // trapezoid: ½(F0 + F1)·Δx with F0 = 0
  EXPECT_NEAR(out.passivity_energy_J, e, 1e-15);
  const double alpha = -e / (dt * v * v);
  EXPECT_NEAR(out.added_damping, alpha, 1e-9);
  EXPECT_NEAR(out.tau_joint[0], 1.0 - alpha * v, 1e-9);
  // Energy the damper removes in one tick equals the deficit.
  EXPECT_NEAR(alpha * v * v * dt, -e, 1e-12);
}

// With L ticks of command latency the PC is a delayed damper on the actuator's
// inertia: it caps α at κ_L·m/Δt, κ_L = 2 sin(π/(2(2L+1))) (κ_0 = 2, κ_1 = 1,
// κ_2 = 2 sin(π/10)), here with the Slider's 5.5 kg.
TEST(PassivityController, CapsTheDampingAtTheDelayedDamperBound) {
  for (const auto& [lat, kappa] : {std::pair{0, 2.0}, std::pair{1, 1.0}, std::pair{2, 2.0 * std::sin(3.141592653589793 / 10.0)}}) {
    PassivityParams p;
    p.controller_enabled = true;
    p.max_damping = 1e6;
    p.max_force_N = 1e5;
    p.command_latency_ticks = lat;
    PassivityLayer<Slider> layer(Slider{}, std::make_unique<Constant>(0.0), p);
    layer.reset(input1(0.0, 0.0, 0.0));
    const auto out = layer.update(input1(0.01, 0.1, -1000.0));  // E = −5 J: far beyond what one tick can dissipate
    // (the task inertia is regularised by 1e-9 relative: hence the relative tolerance)
    EXPECT_NEAR(out.added_damping, kappa * 5.5 / 0.001, 1e-8 * kappa * 5500.0) << "L = " << lat;
    EXPECT_NEAR(out.tau_joint[0], -kappa * 5.5 / 0.001 * 0.1, 1e-8 * kappa * 550.0);
  }
}

// The observer pairs force and position of the same sample: it reads the
// unfiltered force (a filtered force lags the motion and hides energy flow).
TEST(PassivityObserver, TheLayerObservesTheRawForce) {
  PassivityLayer<Slider> layer(Slider{}, std::make_unique<Constant>(0.0), PassivityParams{});
  layer.reset(input1(0.0, 0.0, 0.0));
  auto in = input1(0.001, 1.0, 0.0);
  in.force_world_raw << -10.0;  // the sample
  in.force_world << 0.0;        // the filtered force lags behind it
  EXPECT_NEAR(layer.update(in).passivity_energy_J, -0.005, 1e-15);
}

TEST(PassivityController, IsBoundedNearZeroVelocity) {
  PassivityParams p;
  p.controller_enabled = true;
  p.max_damping = 500.0;
  p.max_force_N = 20.0;
  p.min_velocity = 1e-3;
  PassivityLayer<Slider> layer(Slider{}, std::make_unique<Constant>(0.0), p);
  layer.reset(input1(0.0, 0.0, 0.0));
  layer.update(input1(0.01, 0.5, -100.0));  // E ≈ −0.5 J
  // v below v_min: no damping at all (no 1/v² blow-up).
  auto out = layer.update(input1(0.01, 1e-4, -100.0));
  EXPECT_EQ(out.added_damping, 0.0);
  EXPECT_EQ(out.tau_joint[0], 0.0);
  // Small v: α capped at α_max.
  out = layer.update(input1(0.01, 0.01, -100.0));
  EXPECT_NEAR(out.added_damping, 500.0, 1e-9);
  EXPECT_NEAR(out.tau_joint[0], -5.0, 1e-9);
  // Larger v: the force is capped at max_force_N.
  out = layer.update(input1(0.01, 0.2, -100.0));
  EXPECT_NEAR(std::abs(out.tau_joint[0]), 20.0, 1e-9);
}

TEST(PassivityController, ObserveOnlyByDefaultAndPositiveEnergyAddsNothing) {
  PassivityLayer<Slider> observe(Slider{}, std::make_unique<Constant>(2.0), PassivityParams{});
  observe.reset(input1(0.0, 0.0, 0.0));
  auto out = observe.update(input1(0.01, 1.0, -100.0));
  EXPECT_LT(out.passivity_energy_J, 0.0);
  EXPECT_EQ(out.tau_joint[0], 2.0);
  PassivityParams p;
  p.controller_enabled = true;
  PassivityLayer<Slider> on(Slider{}, std::make_unique<Constant>(2.0), p);
  on.reset(input1(0.0, 0.0, 0.0));
  out = on.update(input1(0.01, 1.0, 100.0));  // energy in: passive
  EXPECT_GT(out.passivity_energy_J, 0.0);
  EXPECT_EQ(out.added_damping, 0.0);
  EXPECT_EQ(out.tau_joint[0], 2.0);
}

// make_controller wraps every law: the energy reaches the telemetry fields.
TEST(PassivityController, EveryFactoryLawReportsEnergy) {
  ControllerConfig cfg;
  for (const auto& name : law_names()) {
    auto law = make_controller(name, cfg, Slider{}, 1);
    law->reset(input1(0.0, 0.0, 0.0));
    const auto out = law->update(input1(0.001, 0.1, 3.0));
    EXPECT_NEAR(out.passivity_energy_J, 0.5 * 3.0 * 0.001 + 0.0, 2e-3) << name;
    EXPECT_GT(out.passivity_energy_J, 0.0) << name;
  }
}

TEST(PassivityController, UpdateAllocatesNothing) {
  PassivityParams p;
  p.controller_enabled = true;
  PassivityLayer<Slider> layer(Slider{}, std::make_unique<Constant>(0.0), p);
  layer.reset(input1(0.0, 0.0, 0.0));
  const long before = ctl_test::g_allocations;
  double sink = 0.0;
  for (int n = 0; n < 10000; ++n) {
    sink += layer.update(input1(std::sin(n * 0.01), std::cos(n * 0.01), -50.0 * std::sin(n * 0.01)))
                .tau_joint[0];
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}
