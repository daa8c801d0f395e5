// Natural admittance control: with the model mass equal to the plant's
// inertia the closed loop follows the admittance model whatever the
// compensator gain, friction is rejected, and the port stays passive; asking
// for less than the natural inertia makes the port active.
#define CTL_TEST_COUNT_ALLOCATIONS
#include "test_ctl_model.hpp"
#include "loop_harness.hpp"

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/natural_admittance.hpp"
#include "backdrive/controllers/passivity.hpp"

#include <gtest/gtest.h>

using namespace backdrive;
using namespace backdrive::controllers;
using ctl_test::Slider;
using ctl_test::input1;
using ctl_test::Skewed;

namespace {

NaturalAdmittance<Slider>::Params nac_params(double kv, double ki, double mass_scale) {
  NaturalAdmittance<Slider>::Params p;
  p.stiffness << 100.0;
  p.damping << 5.0;
  p.velocity_gain << kv;
  p.integral_gain << ki;
  p.mass_scale = mass_scale;
  p.rolloff_hz = 0.0;
  p.gravity_compensation = true;
  return p;
}

struct NacRun {
  double max_abs_x = 0.0;
  double final_x = 0.0;
  double min_energy = 0.0;   // the plant's port energy (∫F_env·ẋ dt), its minimum: the truth
  double x_at_1s = 0.0;
};

/// A push of peak `push` N over the first 0.5 s, smooth (sin²) so that its
/// samples carry it exactly; zero afterwards.
double push_force(double t, double push) {
  if (!(t < 0.5)) return 0.0;
  const double s = std::sin(3.141592653589793 * t / 0.5);
  return push * s * s;
}

/// Slider under `law`, through the loop's tick, pushed for 0.5 s then released,
/// or coupled to a spring `k_env` (environment at x = 0) when k_env > 0.
NacRun run(Controller<1, 1>& law, const Slider& plant, double push, double k_env, double seconds, double x_start = 0.0) {
  JointState<1> start;
  start.position << x_start;
  hal::sim::SimDevice<Slider> dev(plant, test::ideal_device<1, 1>(start),
                                  test::environment<1>([=](double t, const TaskState<1>& h) {
                                    double f = push_force(t, push);
                                    if (k_env > 0.0) f += -k_env * h.position[0] - 2.0 * h.velocity[0];
                                    return Vector1(f);
                                  }));
  controllers::SafetySupervisor<Slider> safety(plant, test::permissive_safety(plant));
  runtime::ScriptedTask<1, 1> hold([](double, Vector1& x, Vector1&) { x.setZero(); });
  NacRun r;
  test::run_loop(plant, dev, law, test::ideal_loop(seconds), &hold, &safety, [&](const auto& view) {
    const double x = dev.plant().state().position[0];
    r.max_abs_x = std::max(r.max_abs_x, std::abs(x));
    if (view.timing.slot == 999) r.x_at_1s = x;
    r.final_x = x;
    r.min_energy = std::min(r.min_energy, dev.plant().work().environment);
  });
  return r;
}

}  // namespace

// The model M ẍ + Bẋ + Kx = F with M = 5.5, B = 5, K = 100 pushed by 4 N for
// 0.5 s: the robot with μ = 1 moves as the model, for two very different gains.
TEST(Nac, ClosedLoopFollowsTheAdmittanceModelForAnyGain) {
  Slider plant;  // frictionless, gravity-free: the model is exact
  plant.mass = 5.5;
  // The model's own response, integrated finely.
  double xm = 0.0, vm = 0.0, x_ref_1s = 0.0;
  for (int n = 0; n < 100000; ++n) {
    const double t = n * 1e-5;
    const double f = push_force(t, 4.0) - 100.0 * xm - 5.0 * vm;
    vm += 1e-5 * f / 5.5;
    xm += 1e-5 * vm;
    if (n == 99999) x_ref_1s = xm;
  }
  for (double kv : {50.0, 1500.0}) {
    NaturalAdmittance<Slider> law(plant, nac_params(kv, 0.0, 1.0));
    const NacRun r = run(law, plant, 4.0, 0.0, 1.0);
    EXPECT_NEAR(r.x_at_1s, x_ref_1s, 2e-4) << "K_v = " << kv;
  }
}

// With 10 N of Coulomb friction the simple impedance law stalls short of where
// the push should take the robot; NAC (μ = 1, high-gain PI) gets there.
TEST(Nac, RejectsCoulombFriction) {
  Slider plant;
  plant.mass = 5.5;
  plant.coulomb = 10.0;
  Slider ideal = plant;
  ideal.coulomb = 0.0;
  NaturalAdmittance<Slider> ideal_law(ideal, nac_params(600.0, 20000.0, 1.0));
  const NacRun reference = run(ideal_law, ideal, 20.0, 0.0, 0.45);  // still pushing at 0.45 s
  NaturalAdmittance<Slider> law(plant, nac_params(600.0, 20000.0, 1.0));
  const NacRun with_friction = run(law, plant, 20.0, 0.0, 0.45);
  CartesianImpedance<Slider>::Params ps;
  ps.stiffness << 100.0;
  ps.damping << 5.0;
  CartesianImpedance<Slider> simple(plant, ps);
  const NacRun simple_run = run(simple, plant, 20.0, 0.0, 0.45);
  const double err_nac = std::abs(with_friction.final_x - reference.final_x);
  const double err_simple = std::abs(simple_run.final_x - reference.final_x);
  EXPECT_LT(err_nac, 0.1 * err_simple) << "NAC " << with_friction.final_x << " simple " << simple_run.final_x
                                        << " ideal " << reference.final_x;
}

// Coupled to a stiff spring (the environment holds the stored energy), a robot
// displaced from rest returns at most what it was given: μ = 1 keeps the port
// energy ≥ 0; μ = 0.3 (less than the natural inertia) drives it negative.
TEST(Nac, LessThanNaturalInertiaLosesPassivity) {
  Slider plant;
  plant.mass = 5.5;
  NaturalAdmittance<Slider> passive(plant, nac_params(600.0, 0.0, 1.0));
  NaturalAdmittance<Slider> active(plant, nac_params(600.0, 0.0, 0.3));
  const NacRun rp = run(passive, plant, 30.0, 5000.0, 2.0);
  const NacRun ra = run(active, plant, 30.0, 5000.0, 2.0);
  EXPECT_GT(rp.min_energy, -1e-3);
  EXPECT_LT(ra.min_energy, -1e-2);
}

TEST(Nac, UsesTheTaskSpaceInertiaAsTheModelMass) {
  const Skewed m;
  NaturalAdmittance<Skewed>::Params p;
  NaturalAdmittance<Skewed> law(m, p);
  ControlInput<2, 2> in;
  law.reset(in);
  law.update(in);
  const Matrix2 lambda = (m.j * m.inertia.asDiagonal().inverse() * m.j.transpose()).inverse();
  EXPECT_TRUE(law.model_mass().isApprox(lambda, 1e-6));
}

TEST(Nac, RejectsInvalidParametersNamingTheField) {
  ControllerConfig cfg;
  cfg.file = "v.yaml";
  cfg.set("nac", "mass_scale", 0.0);
  try {
    make_controller("nac", cfg, Slider{}, 1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.element(), "controller.nac.mass_scale");
    EXPECT_NE(e.problem().find("allowed range"), std::string::npos);
  }
}

// NAC integrates the force the plant felt: the estimator's unfiltered sample
// (ControlInput::force_world_raw), never the filtered one (docs/controllers/natural_admittance.md).
TEST(Nac, IntegratesTheRawForceNotTheFilteredOne) {
  Slider plant;
  plant.mass = 2.0;
  NaturalAdmittance<Slider> a(plant, nac_params(0.0, 0.0, 1.0));
  NaturalAdmittance<Slider> b(plant, nac_params(0.0, 0.0, 1.0));
  auto in = input1(0.0, 0.0, 0.0, 0.0);
  a.reset(in);
  b.reset(in);
  in.period = Seconds(0.001);
  auto raw = in;
  raw.force_world_raw << 10.0;  // raw 10 N, filtered still 0
  auto filtered = in;
  filtered.force_world << 10.0;  // filtered 10 N, raw 0
  a.update(raw);
  b.update(filtered);
  // v_r += dt/M · ½(F_e + F_e,prev): 0.001/2 · 5 = 2.5 mm/s from the raw force, nothing from the filtered.
  EXPECT_NEAR(a.reference_velocity()[0], 0.0025, 1e-11);  // (the inertia inverse is regularised by 1e-9)
  EXPECT_NEAR(b.reference_velocity()[0], 0.0, 1e-15);
}

TEST(Nac, UpdateAllocatesNothing) {
  NaturalAdmittance<Skewed> law(Skewed{}, NaturalAdmittance<Skewed>::Params{});
  ControlInput<2, 2> in;
  law.reset(in);
  const long before = ctl_test::g_allocations;
  double sink = 0.0;
  for (int n = 0; n < 10000; ++n) {
    in.force_world << std::sin(n * 0.01), 1.0;
    sink += law.update(in).tau_joint[1];
  }
  EXPECT_EQ(ctl_test::g_allocations - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}
