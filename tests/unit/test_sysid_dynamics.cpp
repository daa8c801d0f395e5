// The dynamics fit of identification/dynamics_fit.hpp on signals whose truth
// is known exactly: hal::sim::Plant driven by a given torque and a given
// external force (no controller, no task, no log), sampled as a device would.
// The fit must recover the plant: CBM-Motus' per-axis parameters with a hand
// force the F/T sensor measures, the torque-constant scale when the drive
// reports its torque wrongly, the free handle's F/T bias, and MIT-MANUS'
// parallelogram base parameters including the sin(q2 − q1) coupling that the
// shipped model lacks. Also: the zero-phase filter is zero-phase, and a run
// without motion is refused.

#include "backdrive/identification/dynamics_fit.hpp"

#include "backdrive/hal/sim/plant.hpp"
#include "backdrive/robots/load.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace backdrive {
namespace {

namespace sysid = identification;
constexpr double kPi = std::numbers::pi;

std::filesystem::path robot(const std::string& name) {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / (name + ".yaml");
}

double multisine(double t, double f0, int n, double phase) {
  double s = 0.0;
  for (int k = 0; k < n; ++k) s += std::sin(2.0 * kPi * f0 * (k + 1) * t + phase - kPi * k * (k + 1) / n);
  return s;
}

const sysid::FitParameter& get(const sysid::DynamicsFit& f, const std::string& name) {
  const auto* p = f.find(name);
  if (p == nullptr) throw std::logic_error("no parameter " + name);
  return *p;
}
double value(const sysid::DynamicsFit& f, const std::string& name) { return get(f, name).value; }

void expect_rel(const sysid::DynamicsFit& f, const std::string& name, double truth, double tol) {
  const auto& p = get(f, name);
  EXPECT_NEAR(p.value, truth, tol * std::abs(truth)) << name;
  if (!p.fixed) {
    EXPECT_GT(p.std, 0.0) << name;
    EXPECT_TRUE(std::isfinite(p.std)) << name;
  }
}

/// CBM-Motus' plant, open loop: a multisine belt force on each axis and a hand force.
struct MotusRun {
  sysid::RunSamples<2, 2> samples;
  robots::CartesianBelt model;
  hal::sim::PlantParams<2> plant;
};

MotusRun motus_run(double reported_torque_scale, const Vector2& ft_bias, bool hand) {
  MotusRun r;
  r.model = robots::load_cartesian_belt(robot("motus"));
  r.plant.mass_scale = 1.1;
  r.plant.friction_scale = 1.0;
  r.plant.extra_coulomb = Vector2(0.8, 0.3);
  r.plant.extra_viscous = Vector2(0.5, 1.0);
  r.plant.coulomb_velocity_scale = 1e-4;
  r.plant.current_loop_time_constant_s = 0.0005;
  hal::sim::Plant<robots::CartesianBelt> plant(r.model, r.plant);
  const double dt = 1e-3;
  r.samples.period_s = dt;
  for (int k = 0; k < 30000; ++k) {
    const double t = k * dt;
    // A weak spring keeps the belts near the middle; the fit needs no knowledge of it (it is in τ).
    const Vector2 q = plant.state().position;
    const Vector2 tau(12.0 * multisine(t, 0.23, 6, 0.0) - 40.0 * q.x(), 12.0 * multisine(t, 0.29, 6, 1.0) - 40.0 * q.y());
    const Vector2 f_hand = hand ? Vector2(4.0 * std::sin(2.0 * kPi * 0.7 * t) - 30.0 * plant.state().velocity.x(),
                                          3.0 * std::cos(2.0 * kPi * 1.1 * t) + 2.0 * std::sin(2.0 * kPi * 0.3 * t))
                                : Vector2::Zero();
    plant.step(tau, f_hand, dt);
    r.samples.joint_position.push_back(plant.state().position);
    r.samples.motor_torque.push_back(plant.motor_torque() / reported_torque_scale);
    r.samples.force_world.push_back(plant.last_force_env_world() + ft_bias);
  }
  return r;
}

TEST(DynamicsFit, MotusWithAMeasuredHandForce) {
  const MotusRun r = motus_run(1.0, Vector2(0.2, -0.1), true);
  const auto f = sysid::fit_dynamics(r.model, r.samples);
  EXPECT_TRUE(f.converged) << f.report;
  EXPECT_TRUE(f.covariance_ok);
  const Vector2 mass = r.plant.mass_scale * r.model.effective_mass();
  expect_rel(f, "inertia_x_kg", mass[0], 2e-3);
  expect_rel(f, "inertia_y_kg", mass[1], 2e-3);
  expect_rel(f, "coulomb_x_N", 0.8, 5e-3);
  expect_rel(f, "coulomb_y_N", 0.3, 1e-2);
  expect_rel(f, "viscous_x_N_s_per_m", 1.53 + 0.5, 5e-3);
  expect_rel(f, "viscous_y_N_s_per_m", 1.53 + 1.0, 5e-3);
  expect_rel(f, "ft_bias_x_N", 0.2, 1e-2);
  expect_rel(f, "ft_bias_y_N", -0.1, 2e-2);
  expect_rel(f, "torque_scale", 1.0, 1e-3);
  // The sampled current loop's torque lags its continuous value by a fraction of a tick.
  EXPECT_GT(value(f, "torque_delay_s"), 0.0);
  EXPECT_LT(value(f, "torque_delay_s"), 1e-3);
  EXPECT_GT(f.samples_used, 1000U);
}

TEST(DynamicsFit, TheTorqueScaleFollowsTheForceSensor) {
  // The drive reports 1/1.1 of its torque: with the F/T's force as the reference, k = 1.1.
  const MotusRun r = motus_run(1.1, Vector2::Zero(), true);
  const auto f = sysid::fit_dynamics(r.model, r.samples);
  expect_rel(f, "torque_scale", 1.1, 2e-3);
  const Vector2 mass = r.plant.mass_scale * r.model.effective_mass();
  expect_rel(f, "inertia_x_kg", mass[0], 3e-3);
  expect_rel(f, "viscous_y_N_s_per_m", 1.53 + 1.0, 1e-2);
}

TEST(DynamicsFit, AFreeHandleGivesTheBiasAndFixesTheScale) {
  MotusRun r = motus_run(1.0, Vector2(0.3, -0.2), false);
  sysid::DynamicsFitOptions o;
  o.free_handle = true;
  const auto f = sysid::fit_dynamics(r.model, r.samples, o);
  const auto& k = get(f, "torque_scale");
  EXPECT_TRUE(k.fixed);
  EXPECT_EQ(k.value, 1.0);
  EXPECT_EQ(k.std, 0.0);
  EXPECT_TRUE(get(f, "ft_delay_s").fixed);
  EXPECT_NEAR(value(f, "ft_bias_x_N"), 0.3, 1e-12) << "the mean of a constant reading";
  EXPECT_NEAR(value(f, "ft_bias_y_N"), -0.2, 1e-12);
  expect_rel(f, "inertia_y_kg", r.plant.mass_scale * r.model.effective_mass()[1], 2e-3);
  expect_rel(f, "coulomb_x_N", 0.8, 5e-3);
  // Without the flag: the constant F/T reading cannot set the torque's scale (the fit with it free is
  // singular), so it is fixed with a note, and the bias is found from the dynamics (this model has
  // no other constant).
  const auto g = sysid::fit_dynamics(r.model, r.samples);
  EXPECT_TRUE(get(g, "torque_scale").fixed);
  EXPECT_NE(get(g, "torque_scale").note.find("not identifiable"), std::string::npos);
  EXPECT_TRUE(g.covariance_ok);
  EXPECT_NEAR(value(g, "ft_bias_x_N"), 0.3, 0.01);
  expect_rel(g, "inertia_y_kg", r.plant.mass_scale * r.model.effective_mass()[1], 2e-3);
}

TEST(DynamicsFit, ManusBaseParametersIncludingTheSinCoupling) {
  robots::FiveBar model = robots::load_five_bar(robot("manus"));
  // A forearm whose centre of mass is off its axis gives b12 a sin(q2 − q1) term (S ≠ 0).
  model.distal[1].mass = 0.4;
  model.distal[1].com = Vector2(0.2, 0.25);
  hal::sim::PlantParams<2> pp;
  pp.mass_scale = 1.05;
  pp.friction_scale = 0.8;
  pp.coulomb_velocity_scale = 1e-4;
  pp.current_loop_time_constant_s = 0.0005;
  hal::sim::Plant<robots::FiveBar> plant(model, pp);
  const auto ik = inverse_kinematics(model, Vector2(0.0, 0.5792));
  ASSERT_TRUE(ik.ok);
  JointState<2> start;
  start.position = ik.q;
  plant.reset(start);
  sysid::RunSamples<2, 2> run;
  run.period_s = 1e-3;
  for (int k = 0; k < 40000; ++k) {
    const double t = k * 1e-3;
    const Vector2 e = ik.q - plant.state().position;
    const Vector2 tau = 60.0 * e - 2.0 * plant.state().velocity +
                        Vector2(3.0 * multisine(t, 0.21, 6, 0.0), 2.5 * multisine(t, 0.27, 6, 2.0));
    plant.step(tau, Vector2::Zero(), 1e-3);
    run.joint_position.push_back(plant.state().position);
    run.motor_torque.push_back(plant.motor_torque());
    run.force_world.push_back(Vector2::Zero());
  }
  sysid::DynamicsFitOptions o;
  o.free_handle = true;
  const auto f = sysid::fit_dynamics(model, run, o);
  EXPECT_TRUE(f.converged) << f.report;
  const auto k = robots::five_bar_detail::parallelogram_inertia(model);
  ASSERT_GT(std::abs(k.big_s), 0.005) << "the test's model has a sin coupling";
  expect_rel(f, "inertia_11_kg_m2", 1.05 * k.b11, 2e-3);
  expect_rel(f, "inertia_22_kg_m2", 1.05 * k.b22, 2e-3);
  expect_rel(f, "inertia_12_cos_kg_m2", 1.05 * k.big_a, 5e-3);
  expect_rel(f, "inertia_12_sin_kg_m2", 1.05 * k.big_s, 2e-2);
  expect_rel(f, "coulomb_1_N_m", 0.8 * model.joint_friction[0].coulomb, 1e-2);
  expect_rel(f, "coulomb_2_N_m", 0.8 * model.joint_friction[1].coulomb, 1e-2);
  expect_rel(f, "viscous_1_N_m_s_per_rad", 0.8 * model.joint_friction[0].viscous, 1e-2);
  expect_rel(f, "viscous_2_N_m_s_per_rad", 0.8 * model.joint_friction[1].viscous, 1e-2);
}

TEST(DynamicsFit, ARunWithoutMotionIsRefused) {
  const auto model = robots::load_cartesian_belt(robot("motus"));
  sysid::RunSamples<2, 2> run;
  for (int k = 0; k < 5000; ++k) {
    run.joint_position.push_back(Vector2::Zero());
    run.motor_torque.push_back(Vector2::Zero());
    run.force_world.push_back(Vector2::Zero());
  }
  EXPECT_THROW((void)sysid::fit_dynamics(model, run), std::runtime_error);
}

TEST(ZeroPhaseLowPass, PassesASineWithoutShiftAndHalvesThePowerAtTheCutoff) {
  const double dt = 1e-3;
  const sysid::ZeroPhaseLowPass lp(15.0, dt);
  for (const double f : {2.0, 15.0}) {
    std::vector<Vector1> x(8000);
    for (std::size_t i = 0; i < x.size(); ++i) x[i][0] = std::sin(2.0 * kPi * f * static_cast<double>(i) * dt);
    lp.apply(x, 0, x.size());
    // Away from the ends: y = g·sin(ωt) with no phase (least-squares sin and cos parts).
    double s = 0.0, c = 0.0, n = 0.0;
    for (std::size_t i = 2000; i < 6000; ++i) {
      const double w = 2.0 * kPi * f * static_cast<double>(i) * dt;
      s += x[i][0] * std::sin(w);
      c += x[i][0] * std::cos(w);
      n += 1.0;
    }
    const double gain_sin = 2.0 * s / n, gain_cos = 2.0 * c / n;
    EXPECT_NEAR(gain_cos, 0.0, 2e-3) << f << " Hz: no phase";
    if (f == 15.0) {
      EXPECT_NEAR(gain_sin, std::sqrt(0.5), 0.005) << "−3 dB at the cutoff";
    } else {
      EXPECT_NEAR(gain_sin, 1.0, 0.03) << "a 4th-order roll-off: 2 Hz is within 3 % of the pass band";
    }
  }
}

}  // namespace
}  // namespace backdrive
