// The simulated plant and device on the project's robot models, loaded from
// robots/*.yaml: energy conservation (frictionless, unforced, RK4 at 10 kHz for
// 10 s), the work balance with friction and gravity, the robot files' sim:
// sections, and the patient and scripted hand on MIT-MANUS.

#include "backdrive/hal/sim/plant.hpp"
#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace {

using namespace backdrive;
using namespace backdrive::hal::sim;

std::string robot_file(const std::string& name) { return std::string(BACKDRIVE_SOURCE_DIR) + "/robots/" + name; }

// Relative energy drift of the frictionless, unforced plant over 10 s from the
// handle position x0 (via IK) with joint velocity qd0. The scale is the initial
// kinetic energy plus the potential energy range the motion could visit.
template <RobotModel M>
double energy_drift(const M& model, const Vector<M::kTaskDim>& x0, const Vector<M::kDof>& qd0, double* energy_scale) {
  const auto ik = inverse_kinematics(model, x0);
  EXPECT_TRUE(ik.ok);
  PlantParams<M::kDof> p;
  p.friction_scale = 0.0;
  Plant<M> plant(model, p);
  JointState<M::kDof> s;
  s.position = ik.q;
  s.velocity = qd0;
  plant.reset(s);
  const double e0 = plant.total_energy();
  const double scale = plant.kinetic_energy();
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    plant.step(Vector<M::kDof>::Zero(), Vector<M::kTaskDim>::Zero(), 0.001);
    worst = std::max(worst, std::abs(plant.total_energy() - e0));
  }
  *energy_scale = scale;
  EXPECT_TRUE(plant.state().position.allFinite());
  return worst / scale;
}

TEST(SimRobots, EnergyConservedFiveBarManus) {
  const auto m = robots::load_five_bar(robot_file("manus.yaml"));
  double scale = 0.0;
  // slow enough to stay inside the workspace's singularity-free region for 10 s? the
  // unforced five-bar coasts; a small velocity keeps it in its assembly mode.
  const double drift = energy_drift(m, Vector2(0.0, 0.5792), Vector2(0.05, -0.03), &scale);
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift << " of " << scale << " J";
}

TEST(SimRobots, EnergyConservedScrewModule) {
  const auto m = robots::load_screw_module(robot_file("vertical.yaml"));
  // Thrown up from the middle of the travel: kinetic <-> potential (gravity along −z).
  PlantParams<1> p;
  p.friction_scale = 0.0;
  Plant<robots::ScrewModule> plant(m, p);
  JointState<1> s;
  s.position = inverse_kinematics(m, Vector1::Constant(0.18)).q;
  const double lead_per_rad = 0.019 / (2.0 * 3.141592653589793);
  s.velocity << 0.3 / lead_per_rad;  // 0.3 m/s up
  plant.reset(s);
  const double e0 = plant.total_energy();
  const double scale = plant.kinetic_energy();
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    plant.step(Vector1::Zero(), Vector1::Zero(), 0.001);
    worst = std::max(worst, std::abs(plant.total_energy() - e0));
  }
  EXPECT_LT(worst / scale, 1e-6) << "relative drift " << worst / scale;
  EXPECT_LT(plant.handle().position(0), 0.18);  // it fell back down (no end stops in the plant)
}

TEST(SimRobots, EnergyConservedCartesianBeltMotus) {
  const auto m = robots::load_cartesian_belt(robot_file("motus.yaml"));
  double scale = 0.0;
  const Vector2 qd = inverse_kinematics(m, Vector2(0.01, 0.005)).q - inverse_kinematics(m, Vector2::Zero()).q;
  const double drift = energy_drift(m, Vector2(-0.05, 0.02), qd, &scale);
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift;
}

TEST(SimRobots, EnergyConservedManusVertical) {
  const auto m = robots::load_manus_vertical(robot_file("manus_vertical.yaml"));
  double scale = 0.0;
  const Vector3 x0(0.0, 0.5792, 0.18);
  const auto ik = inverse_kinematics(m, x0);
  ASSERT_TRUE(ik.ok);
  Vector3 qd(0.05, -0.03, 0.0);
  qd(2) = 20.0;  // motor rad/s: a few cm/s up the screw
  const double drift = energy_drift(m, x0, qd, &scale);
  EXPECT_LT(drift, 1e-6) << "relative drift " << drift;
}

TEST(SimRobots, WorkBalanceOnScrewModuleWithFrictionAndGravity) {
  const auto m = robots::load_screw_module(robot_file("vertical.yaml"));
  Plant<robots::ScrewModule> plant(m, PlantParams<1>{});
  JointState<1> s;
  s.position = inverse_kinematics(m, Vector1::Constant(0.1)).q;
  plant.reset(s);
  const double e0 = plant.total_energy();
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 0.001;
    plant.step(Vector1::Constant(0.8 * std::sin(4.0 * t)), Vector1::Constant(20.0 * std::cos(3.0 * t)), 0.001);
  }
  const auto& w = plant.work();
  EXPECT_GT(w.dissipated, 0.0);  // the 10 N Coulomb friction of the nut
  EXPECT_NEAR(plant.total_energy() - e0, w.motor + w.environment - w.dissipated, 1e-6 * (1.0 + std::abs(w.motor)));
}

TEST(SimRobots, RobotFilesSimSectionsBuildDevices) {
  {
    const auto m = robots::load_five_bar(robot_file("manus.yaml"));
    const auto cfg = load_sim_config(robot_file("manus.yaml"));
    auto dev = make_sim_device(m, cfg);
    ASSERT_EQ(dev->configure(), hal::Status::kOk);
    EXPECT_TRUE(dev->plant().handle().position.allFinite());
  }
  {
    const auto m = robots::load_screw_module(robot_file("vertical.yaml"));
    auto dev = make_sim_device(m, load_sim_config(robot_file("vertical.yaml")));
    ASSERT_EQ(dev->configure(), hal::Status::kOk);
  }
  {
    const auto m = robots::load_cartesian_belt(robot_file("motus.yaml"));
    auto dev = make_sim_device(m, load_sim_config(robot_file("motus.yaml")));
    ASSERT_EQ(dev->configure(), hal::Status::kOk);
  }
  {
    const auto m = robots::load_manus_vertical(robot_file("manus_vertical.yaml"));
    auto dev = make_sim_device(m, load_sim_config(robot_file("manus_vertical.yaml")));
    ASSERT_EQ(dev->configure(), hal::Status::kOk);
  }
}

// The demo's situation: MIT-MANUS with zero torque, the patient reaching 14 cm
// to a clock target. A strong patient gets there; the F/T sensor sees the force.
TEST(SimRobots, PatientReachesClockTargetOnManus) {
  const auto m = robots::load_five_bar(robot_file("manus.yaml"));
  SimDeviceParams<2, 2> p;
  const Vector2 centre(0.0, 0.5792);
  p.initial_state.position = inverse_kinematics(m, centre).q;
  ActivePatient<2>::Params pp;
  pp.strength_N = 40.0;
  pp.movement_duration_s = 1.2;
  SimDevice<robots::FiveBar> dev(m, p, std::make_unique<ActivePatient<2>>(pp));
  ASSERT_EQ(dev.configure(), hal::Status::kOk);
  ASSERT_EQ(dev.activate(), hal::Status::kOk);
  const Vector2 target = centre + Vector2(0.14 * std::cos(0.7), 0.14 * std::sin(0.7));
  dev.set_task_target(target);
  double max_force = 0.0;
  for (int k = 0; k < 4000; ++k) {
    SimDevice<robots::FiveBar>::MeasurementT meas;
    dev.read(meas);
    max_force = std::max(max_force, meas.force_sensor.norm());
    dev.write({});
    dev.advance(0.001);
  }
  EXPECT_LT((dev.plant().handle().position - target).norm(), 0.01);
  EXPECT_GT(max_force, 1.0);
}

TEST(SimRobots, ScriptedHandDrivesMotusAlongAPath) {
  const auto m = robots::load_cartesian_belt(robot_file("motus.yaml"));
  Plant<robots::CartesianBelt> plant(m, PlantParams<2>{});
  ScriptedHand<2>::Params hp;
  hp.use_sine = true;
  hp.sine.amplitude << 0.05, 0.0;
  hp.sine.frequency_hz = 1.0;
  ScriptedHand<2> hand(hp);
  double worst = 0.0, max_force = 0.0;
  for (int k = 0; k < 3000; ++k) {
    plant.step(Vector2::Zero(), hand, k * 0.001, 0.001);
    const double t = (k + 1) * 0.001;
    if (t > 0.5) worst = std::max(worst, (plant.handle().position - hand.scripted(t).position).norm());
    max_force = std::max(max_force, hand.last_force_world().norm());
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(max_force, 0.1);  // it takes force to move the robot's inertia and viscous friction
}

}  // namespace

namespace {

// The plant's combined terms equal the concept's functions (so the fast path
// changes speed, not physics).
template <RobotModel M>
void expect_terms_match(const M& m, const Vector<M::kTaskDim>& x, std::uint64_t seed) {
  static_assert(robots::HasModelTerms<M>);
  SimRng rng(seed);
  const auto ik = inverse_kinematics(m, x);
  ASSERT_TRUE(ik.ok);
  const Vector<M::kDof> q0 = ik.q;
  for (int k = 0; k < 200; ++k) {
    Vector<M::kDof> q = q0, qd;
    for (int i = 0; i < M::kDof; ++i) {
      q(i) += 0.05 * rng.gaussian();
      qd(i) = 2.0 * rng.gaussian();
    }
    const auto t = robots::ModelTerms<M>::compute(m, q, qd);
    const double s = 1.0 + mass_matrix(m, q).norm();
    EXPECT_LT((t.mass_matrix - mass_matrix(m, q)).norm(), 1e-12 * s);
    EXPECT_LT((t.coriolis - coriolis(m, q, qd)).norm(), 1e-12 * s * (1.0 + qd.squaredNorm()));
    EXPECT_LT((t.gravity - gravity(m, q)).norm(), 1e-12 * (1.0 + gravity(m, q).norm()));
    EXPECT_LT((t.jacobian - jacobian(m, q)).norm(), 1e-12);
    EXPECT_LT((t.position - forward_kinematics(m, q)).norm(), 1e-12);
    const auto hk = robots::ModelTerms<M>::kinematics(m, q);
    EXPECT_LT((hk.jacobian - jacobian(m, q)).norm(), 1e-12);
    EXPECT_LT((hk.position - forward_kinematics(m, q)).norm(), 1e-12);
    if constexpr (robots::HasAnchoredModelTerms<M>) {
      // anchored at a pose an RK4 stage away (h·|q̇| ~ 1e-4), at one just inside
      // the series' 0.01 rad, one outside it (std::sin/cos again), and at q itself
      for (const double step : {0.0, 1e-4, 0.0099, 0.02, 0.5}) {
        Vector<M::kDof> q_anchor = q;
        for (int i = 0; i < M::kDof; ++i) q_anchor(i) -= step * (i % 2 == 0 ? 1.0 : -0.7);
        const auto a = robots::ModelTerms<M>::compute(m, q, qd, robots::ModelTerms<M>::anchor(m, q_anchor));
        EXPECT_LT((a.mass_matrix - t.mass_matrix).norm(), 1e-14 * s) << step;
        EXPECT_LT((a.coriolis - t.coriolis).norm(), 1e-14 * s * (1.0 + qd.squaredNorm())) << step;
        EXPECT_LT((a.gravity - t.gravity).norm(), 1e-14 * (1.0 + t.gravity.norm())) << step;
        EXPECT_LT((a.jacobian - t.jacobian).norm(), 1e-15) << step;
        EXPECT_LT((a.position - t.position).norm(), 1e-15) << step;
      }
    }
  }
}

TEST(SimRobots, FiveBarCombinedTermsMatchTheModel) {
  static_assert(robots::HasAnchoredModelTerms<robots::FiveBar>);  // the plant's stages share the sin/cos
  expect_terms_match(robots::load_five_bar(robot_file("manus.yaml")), Vector2(0.05, 0.55), 3);
  // also with gravity in the plane (a tilted table)
  auto m = robots::load_five_bar(robot_file("manus.yaml"));
  m.gravity_world << 0.0, -2.0;
  expect_terms_match(m, Vector2(-0.05, 0.6), 4);
}

TEST(SimRobots, GeneralFiveBarCombinedTermsMatchTheModel) {
  robots::FiveBar m;  // a non-parallelogram five-bar: circle-intersection closure
  m.base = {Vector2(0.0, 0.0), Vector2(0.12, 0.0)};
  m.proximal_length << 0.25, 0.25;
  m.distal_length << 0.35, 0.35;
  m.handle << 0.35, 0.0;  // at the closure point C
  m.loop = robots::FiveBarLoop::kGeneral;
  for (std::size_t i = 0; i < 2; ++i) {
    m.proximal[i].mass = 1.0 + 0.2 * static_cast<double>(i);
    m.proximal[i].com << 0.12, 0.01;
    m.proximal[i].inertia_com = 0.01;
    m.distal[i].mass = 0.6;
    m.distal[i].com << 0.15, -0.01;
    m.distal[i].inertia_com = 0.006;
  }
  m.gravity_world << 0.0, -9.81;
  expect_terms_match(m, Vector2(0.06, 0.45), 6);
}

TEST(SimRobots, ManusVerticalCombinedTermsMatchTheModel) {
  expect_terms_match(robots::load_manus_vertical(robot_file("manus_vertical.yaml")), Vector3(0.0, 0.58, 0.2), 5);
}

}  // namespace
