// The low-level admittance structure of 002 Fig. 5 (controllers/admittance.hpp):
// under a push the robot moves at the admittance's velocity whatever friction
// the model lacks; a blocked robot does not wind the filter up; gravity is
// compensated once; a NaN stops the torque; the factory puts it between the
// law and the passivity layer; update() allocates nothing.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"
#include "loop_harness.hpp"

#include "backdrive/controllers/admittance.hpp"
#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/simple_impedance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

using namespace backdrive;
using namespace backdrive::controllers;
using ctl_test::Skewed;
using ctl_test::Slider;
using ctl_test::input1;

namespace {

/// A task-level law that asks for a fixed force (and g(q) if `adds_gravity`).
class FixedForce final : public Controller<1, 1> {
 public:
  FixedForce(const Slider& m, double force, bool adds_gravity) : m_(m), f_(force), g_(adds_gravity) {}
  void reset(const Input&) noexcept override {}
  Output update(const Input& in) noexcept override {
    Output out;
    out.tau_joint << f_;
    if (g_) out.tau_joint += gravity(m_, in.joint.position);
    out.x_ref << 0.123;  // passed through
    return out;
  }

 private:
  Slider m_;
  double f_;
  bool g_;
};

AdmittanceParams<1> params(double mass, double damping, double kp, double ki) {
  AdmittanceParams<1> p;
  p.enabled = true;
  p.mass << mass;
  p.damping << damping;
  p.velocity_gain << kp;
  p.position_gain << ki;
  p.friction_compensation = true;
  return p;
}

struct Outcome {
  double final_v = 0.0;
  double final_x = 0.0;
  double max_abs_tau = 0.0;
};

/// The Slider plant pushed by `push` N, through the loop's tick, optionally against a stiff wall at x = wall.
Outcome run(Controller<1, 1>& law, const Slider& plant, double push, double seconds, double wall = 1e9) {
  JointState<1> start;
  start.position << 0.0;
  hal::sim::SimDevice<Slider> dev(plant, test::ideal_device<1, 1>(start),
                                  test::environment<1>([=](double, const TaskState<1>& h) {
                                    double f = push;
                                    if (h.position[0] > wall) f -= 1e5 * (h.position[0] - wall) + 200.0 * h.velocity[0];
                                    return Vector1(f);
                                  }));
  controllers::SafetySupervisor<Slider> safety(plant, test::permissive_safety(plant));
  Outcome o;
  test::run_loop(plant, dev, law, test::ideal_loop(seconds), nullptr, &safety, [&](const auto& view) {
    o.final_v = dev.plant().state().velocity[0];
    o.final_x = dev.plant().state().position[0];
    o.max_abs_tau = std::max(o.max_abs_tau, std::abs(view.output.tau_joint[0]));
  });
  return o;
}

}  // namespace

// ʲY_c = 1/(m_c s + b_c): a constant push F gives q̇_d → F/b_c, and the PI
// tracks it with no steady error even though the plant has viscous and Coulomb
// friction the model does not know of (the integral supplies it).
TEST(Admittance, PushGivesTheAdmittanceVelocityDespiteUnmodelledFriction) {
  Slider model;
  model.mass = 3.0;
  Slider plant = model;
  plant.viscous = 4.0;
  plant.coulomb = 1.5;
  for (double b_c : {20.0, 40.0}) {
    AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, true), params(0.5, b_c, 150.0, 1500.0),
                                  true);
    const Outcome o = run(layer, plant, 6.0, 1.5);
    EXPECT_NEAR(o.final_v, 6.0 / b_c, 0.01 * 6.0 / b_c) << "b_c = " << b_c;
  }
  // Without the structure (the bare zero-force law) the plant's friction decides the speed:
  // m v̇ = 6 − 1.5 − 4 v from rest, v(1.5 s) = 1.125 (1 − e^(−2)).
  FixedForce bare(model, 0.0, true);
  const Outcome o = run(bare, plant, 6.0, 1.5);
  EXPECT_NEAR(o.final_v, 1.125 * (1.0 - std::exp(-2.0)), 0.01);
}

// The task force enters as τ_e: a law asking for +3 N with no hand force moves the robot at 3/b_c.
TEST(Admittance, TheLawsForceDrivesTheFilterLikeAPush) {
  Slider model;
  model.mass = 3.0;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 3.0, false), params(0.5, 30.0, 150.0, 1500.0),
                                false);
  const Outcome o = run(layer, model, 0.0, 1.5);
  EXPECT_NEAR(o.final_v, 0.1, 0.002);
}

// A robot held fast by something the F/T sensor does not see (100 kN·s/m of
// friction in a heavy plant, none in the model) under a steady 20 N push: the
// sensed force keeps driving the filter, but q̇_d is bounded and the desired
// position runs ahead of the robot only by max_position_error, so the torque
// stays at k_p·max_velocity + k_i·max_position_error (+ the push's share). Without
// the position bound k_i (q_d − q) would grow by 1000 N per second here.
TEST(Admittance, ABlockedRobotDoesNotWindTheFilterUp) {
  Slider model;
  model.mass = 3.0;
  Slider plant = model;
  plant.mass = 300.0;      // (heavy, so that the plant's RK4 step stays well inside its stability region)
  plant.viscous = 1e5;
  auto p = params(0.5, 10.0, 100.0, 2000.0);
  p.max_velocity << 0.5;
  p.max_position_error << 0.01;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, false), p, false);
  const Outcome o = run(layer, plant, 20.0, 3.0);
  EXPECT_LT(std::abs(o.final_x), 3e-3);  // held fast: < 90 N / 100 kN·s/m × 3 s
  EXPECT_LE(layer.desired_position()[0] - o.final_x, 0.01 + 1e-9);
  EXPECT_LE(std::abs(layer.desired_velocity()[0]), 0.5 + 1e-12);
  EXPECT_LT(o.max_abs_tau, 100.0 * 0.5 + 2000.0 * 0.01 + 1.0);
  EXPECT_GT(o.max_abs_tau, 100.0 * 0.5 + 2000.0 * 0.01 - 1.0);  // the bound is reached: the push does drive it
}

// ʲẐ_r q̇: with the PI off (k_p = k_i = 0) and the filter holding the robot's
// velocity (b_c = 0), the torque is exactly the model's friction at q̇, and
// μ M̂ q̈ once the acceleration estimate has settled on a steady ramp.
TEST(Admittance, CompensatesTheModelsFrictionAndAShareOfItsInertia) {
  Slider model;
  model.mass = 4.0;
  model.coulomb = 1.2;
  model.viscous = 3.0;
  model.v_smooth = 0.01;
  auto p = params(1.0, 0.0, 0.0, 0.0);
  for (bool on : {true, false}) {
    p.friction_compensation = on;
    AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, false), p, false);
    const auto in = input1(0.0, 0.005, 0.0);
    layer.reset(in);
    const double expected = on ? 1.2 * std::tanh(0.5) + 3.0 * 0.005 : 0.0;
    EXPECT_NEAR(layer.update(in).tau_joint[0], expected, 1e-12) << "friction_compensation " << on;
  }
  p.friction_compensation = false;
  p.inertia_compensation = 0.5;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, false), p, false);
  auto in = input1(0.0, 0.0, 0.0);
  layer.reset(in);
  double tau = 0.0;
  for (int k = 1; k <= 500; ++k) {  // q̈ = 2 m/s² for 0.5 s: 0.5 × 4 kg × 2 = 4 N
    in.joint.velocity << 2.0 * 0.001 * k;
    in.task.velocity = in.joint.velocity;
    tau = layer.update(in).tau_joint[0];
  }
  EXPECT_NEAR(tau, 4.0, 0.01);
}

// The law's g(q) is taken out of τ_e and compensated once: at rest with no
// force the torque is exactly g and the desired velocity stays zero.
TEST(Admittance, GravityIsCompensatedOnce) {
  Slider model;
  model.g0 = 9.81;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, true), params(1.0, 10.0, 100.0, 1000.0),
                                true);
  const auto in = input1(0.0, 0.0, 0.0);
  layer.reset(in);
  for (int i = 0; i < 10; ++i) {
    const auto out = layer.update(in);
    EXPECT_NEAR(out.tau_joint[0], gravity(model, in.joint.position)[0], 1e-12);
    EXPECT_DOUBLE_EQ(out.x_ref[0], 0.123);  // the law's internals pass through
  }
  EXPECT_DOUBLE_EQ(layer.desired_velocity()[0], 0.0);
  // A law that leaves gravity out: so does the structure.
  AdmittanceLayer<Slider> bare(model, std::make_unique<FixedForce>(model, 0.0, false), params(1.0, 10.0, 100.0, 1000.0),
                               false);
  bare.reset(in);
  EXPECT_EQ(bare.update(in).tau_joint[0], 0.0);
}

// A fault the law raises is the safety stage's: its output passes as it is and the filter holds.
TEST(Admittance, PassesTheLawsFaultOnAndHoldsTheFilter) {
  class Faulting final : public Controller<1, 1> {
   public:
    bool fault = false;
    void reset(const Input&) noexcept override {}
    Output update(const Input&) noexcept override {
      Output o;
      if (fault) o.fault_bits |= kFaultNaN;  // and no torque, as the laws do
      return o;
    }
  };
  Slider model;
  model.g0 = 9.81;
  auto law = std::make_unique<Faulting>();
  Faulting* f = law.get();
  AdmittanceLayer<Slider> layer(model, std::move(law), params(1.0, 10.0, 100.0, 1000.0), true);
  const auto in = input1(0.0, 0.0, 1.0);
  layer.reset(in);
  for (int i = 0; i < 20; ++i) layer.update(in);
  const double held = layer.desired_velocity()[0];
  f->fault = true;
  for (int i = 0; i < 20; ++i) {
    const auto out = layer.update(in);
    EXPECT_EQ(out.tau_joint[0], 0.0);
    EXPECT_NE(out.fault_bits & kFaultNaN, 0u);
  }
  EXPECT_EQ(layer.desired_velocity()[0], held);
}

TEST(Admittance, ANonFiniteSampleGivesNoTorqueAndHoldsTheState) {
  Slider model;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 0.0, false), params(1.0, 10.0, 100.0, 1000.0),
                                false);
  auto in = input1(0.0, 0.0, 2.0);
  layer.reset(in);
  for (int i = 0; i < 50; ++i) layer.update(in);
  const double qd_d = layer.desired_velocity()[0];
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    auto b = in;
    b.force_world_raw << bad;
    const auto out = layer.update(b);
    EXPECT_EQ(out.tau_joint[0], 0.0);
    EXPECT_NE(out.fault_bits & kFaultNaN, 0u);
    EXPECT_EQ(layer.desired_velocity()[0], qd_d);
    auto c = in;
    c.joint.velocity << bad;
    EXPECT_EQ(layer.update(c).tau_joint[0], 0.0);
  }
  const auto out = layer.update(in);
  EXPECT_TRUE(std::isfinite(out.tau_joint[0]));
  EXPECT_EQ(out.fault_bits & kFaultNaN, 0u);
}

// τ_hs = −Jᵀ F_s on a robot whose Jacobian is not the identity.
TEST(Admittance, MapsTheForceThroughTheJacobianTranspose) {
  const Skewed m;
  AdmittanceParams<2> p;
  p.enabled = true;
  p.mass.setZero();  // pure dampers: q̇_d = u / b_c in one tick
  p.damping << 10.0, 20.0;
  p.velocity_gain.setZero();
  p.position_gain.setZero();
  p.friction_compensation = false;
  ControllerConfig cfg;
  cfg.set("simple", "stiffness", 0.0);
  cfg.set("simple", "damping", 0.0);
  cfg.set("simple", "gravity_compensation", "false");
  AdmittanceLayer<Skewed> layer(m, make_law("simple", cfg, m), p, false);
  ControlInput<2, 2> in;
  in.period = Seconds(0.001);
  in.force_world_raw << 3.0, -2.0;
  layer.reset(in);
  layer.update(in);
  const Vector2 u = m.j.transpose() * in.force_world_raw;
  EXPECT_NEAR(layer.desired_velocity()[0], u[0] / 10.0, 1e-12);
  EXPECT_NEAR(layer.desired_velocity()[1], u[1] / 20.0, 1e-12);
}

TEST(Admittance, FactoryPutsItBetweenTheLawAndThePassivityLayer) {
  ControllerConfig cfg;
  auto plain = make_controller("simple", cfg, Slider{}, 1);
  EXPECT_EQ(dynamic_cast<AdmittanceLayer<Slider>*>(&plain->inner()), nullptr);
  cfg.set("admittance", "enabled", "true");
  cfg.set("admittance", "damping", 25.0);
  auto layered = make_controller("simple", cfg, Slider{}, 1);
  auto* a = dynamic_cast<AdmittanceLayer<Slider>*>(&layered->inner());
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->params().damping[0], 25.0);
  EXPECT_NE(dynamic_cast<CartesianImpedance<Slider>*>(&a->inner()), nullptr);
}

TEST(Admittance, RejectsBadParametersNamingTheField) {
  auto expect_error = [](const char* field, const std::string& value, const std::string& element) {
    ControllerConfig cfg;
    cfg.file = "a.yaml";
    cfg.set("admittance", "enabled", "true");
    cfg.set("admittance", field, value);
    try {
      make_controller("simple", cfg, Slider{}, 1);
      ADD_FAILURE() << field << " = " << value << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "a.yaml");
      EXPECT_EQ(e.element(), element) << e.what();
    }
  };
  expect_error("damping", "-1", "controller.admittance.damping");
  expect_error("velocity_gain", "[1, 2]", "controller.admittance.velocity_gain");  // one joint, two numbers
  expect_error("inertia_compensation", "1.5", "controller.admittance.inertia_compensation");
  expect_error("stiffness", "3", "controller.admittance.stiffness");  // not a field of the structure
  {
    ControllerConfig cfg;
    cfg.set("admittance", "mass", 0.0);
    cfg.set("admittance", "damping", 0.0);
    EXPECT_THROW(make_controller("simple", cfg, Slider{}, 1), ConfigError);  // 1/(0 s + 0)
  }
}

TEST(Admittance, UpdateAllocatesNothing) {
  Slider model;
  model.coulomb = 1.0;
  model.viscous = 2.0;
  auto p = params(1.0, 10.0, 100.0, 1000.0);
  p.inertia_compensation = 0.3;
  AdmittanceLayer<Slider> layer(model, std::make_unique<FixedForce>(model, 1.0, true), p, true);
  auto in = input1(0.01, 0.02, 1.0);
  layer.reset(in);
  const long before = ctl_test::g_allocations;
  for (int i = 0; i < 1000; ++i) {
    in.joint.velocity[0] = 0.02 * std::sin(0.01 * i);
    (void)layer.update(in);
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
}
