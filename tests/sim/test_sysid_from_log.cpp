// Identification from a log (issue 10, Must show): for the vertical module,
// CBM-Motus and MIT-MANUS, backdrive-run drives the simulated plant with the
// robot file's excitation (--task excite, 60 s, sensor noise on as the files
// set it) and logs it; backdrive-sysid LOG --model X --json identifies the
// plant from the log's measured signals. The test knows the truth: the plant's
// own parameters, from the robot file's model and its sim.plant mismatch
// (mass_scale, friction_scale, extra_viscous, extra_coulomb, the F/T bias),
// exactly as hal::sim::Plant applies them. Inertia and viscous friction within
// 2 %, Coulomb friction within 5 %, every reported standard deviation covering
// the true error within 3 std, fit_time_s under 2 s. The plant's Stribeck peak
// (sim.plant.stribeck_N) is not in the fitted model: the fit must keep it out.
//
// The vertical module runs --controller nac: simple impedance's 100 N/m spring
// (robots/vertical.yaml, with the passivity controller's damping) cannot move
// the screw through its static friction (tests/sim/test_run_all_robots.cpp),
// so its excitation log has almost no motion to identify from
// (docs/identification.md). Its handle is free: --free-handle.

#include "process.hpp"

#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/robots/load.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

struct Truth {
  double value;
  double rel_tol;  // relative tolerance of the Must show (0: only the 3-std check, e.g. a true value of 0)
};
using TruthTable = std::map<std::string, Truth>;

std::string sysid_bin() { return std::string(BACKDRIVE_BIN_DIR) + "/backdrive-sysid"; }

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("bd_sysid_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

template <class M>
hal::sim::SimDeviceParams<M::kDof, M::kTaskDim> plant_of(const std::string& robot, const M& model) {
  return hal::sim::make_sim_device_params(hal::sim::load_sim_config(source_path("robots/" + robot + ".yaml")), model);
}

/// The F/T bias in the world frame.
template <int T>
Vector<T> bias_world(const hal::sim::ForceSensorParams<T>& f) {
  return f.rotation_world_sensor * f.bias_N;
}

TruthTable vertical_truth() {
  const auto m = robots::load_screw_module(source_path("robots/vertical.yaml"));
  const auto p = plant_of("vertical", m);
  const double r = m.ratio();
  const double s = p.plant.mass_scale;
  return {
      // B = s·(I_rotor + m r²) at the motor; at the nut B/r².
      {"inertia_kg", {s * m.apparent_mass(), 0.02}},
      // f_p = friction_scale·r·F_f(ż) + b_extra q̇ + c_extra tanh: at the nut F_f·scale + b/r² ż + c/r.
      {"coulomb_N", {p.plant.friction_scale * m.nut_friction.coulomb + p.plant.extra_coulomb[0] / r, 0.05}},
      {"viscous_N_s_per_m", {p.plant.friction_scale * m.nut_friction.viscous + p.plant.extra_viscous[0] / (r * r), 0.02}},
      {"gravity_N", {s * p.plant.gravity_scale * m.moving_mass * m.gravity_accel, 0.02}},
      {"ft_bias_N", {bias_world(p.force_sensor)[0], 0.0}},
  };
}

TruthTable motus_truth() {
  const auto m = robots::load_cartesian_belt(source_path("robots/motus.yaml"));
  const auto p = plant_of("motus", m);
  const Vector2 mass = p.plant.mass_scale * m.effective_mass();
  const Vector2 bias = bias_world(p.force_sensor);
  TruthTable t;
  const char* axis[2] = {"x", "y"};
  for (int i = 0; i < 2; ++i) {
    const auto& f = m.joint_friction[static_cast<std::size_t>(i)];
    const std::string a = axis[i];
    t["inertia_" + a + "_kg"] = {mass[i], 0.02};
    t["coulomb_" + a + "_N"] = {p.plant.friction_scale * f.coulomb + p.plant.extra_coulomb[i], 0.05};
    t["viscous_" + a + "_N_s_per_m"] = {p.plant.friction_scale * f.viscous + p.plant.extra_viscous[i], 0.02};
    t["ft_bias_" + a + "_N"] = {bias[i], 0.0};
  }
  t["torque_scale"] = {1.0, 0.0};  // the simulated drive reports its torque exactly
  return t;
}

TruthTable manus_truth() {
  const auto m = robots::load_five_bar(source_path("robots/manus.yaml"));
  const auto p = plant_of("manus", m);
  const double s = p.plant.mass_scale;  // the plant scales the whole of B (and C)
  const auto k = robots::five_bar_detail::parallelogram_inertia(m);
  const Vector2 bias = bias_world(p.force_sensor);
  TruthTable t{
      {"inertia_11_kg_m2", {s * k.b11, 0.02}},
      {"inertia_22_kg_m2", {s * k.b22, 0.02}},
      {"inertia_12_cos_kg_m2", {s * k.big_a, 0.02}},
      {"inertia_12_sin_kg_m2", {s * k.big_s, 0.0}},  // 0 for this model: checked by its std only
      {"ft_bias_x_N", {bias[0], 0.0}},
      {"ft_bias_y_N", {bias[1], 0.0}},
      {"torque_scale", {1.0, 0.0}},
  };
  for (int i = 0; i < 2; ++i) {
    const auto& f = m.joint_friction[static_cast<std::size_t>(i)];
    const std::string j = std::to_string(i + 1);
    t["coulomb_" + j + "_N_m"] = {p.plant.friction_scale * f.coulomb + p.plant.extra_coulomb[i], 0.05};
    t["viscous_" + j + "_N_m_s_per_rad"] = {p.plant.friction_scale * f.viscous + p.plant.extra_viscous[i], 0.02};
  }
  return t;
}

struct Case {
  std::string robot;
  std::string law;
  bool free_handle;
  TruthTable (*truth)();
};

/// The excitation run and the fit; returns the fit's JSON.
nlohmann::json excite_and_fit(const Case& c, const fs::path& dir) {
  const fs::path log = dir / (c.robot + "_excite.lcmlog");
  const auto run = run_process({backdrive_run(), "--config", source_path("robots/" + c.robot + ".yaml"), "--task",
                                "excite", "--controller", c.law, "--fast", "--duration", "60", "--seed", "1",
                                "--lcm-url", "memq://", "--log", log.string(), "--json"});
  EXPECT_EQ(run.status, 0) << run.err << run.out;
  if (run.status != 0) return {};
  const auto rj = nlohmann::json::parse(run.last_line());
  EXPECT_EQ(rj.at("exit_reason"), "completed");
  EXPECT_EQ(rj.at("faults"), 0) << rj.at("fault_names").dump();
  std::vector<std::string> argv{sysid_bin(), log.string(), "--model", c.robot, "--json"};
  if (c.free_handle) argv.push_back("--free-handle");
  const auto fit = run_process(argv);
  fs::remove(log);
  EXPECT_EQ(fit.status, 0) << fit.err << fit.out;
  if (fit.status != 0) return {};
  return nlohmann::json::parse(fit.last_line());
}

void check(const Case& c, const nlohmann::json& j) {
  ASSERT_TRUE(j.contains("parameters")) << j.dump();
  EXPECT_EQ(j.at("model"), c.robot);
  EXPECT_LT(j.at("fit_time_s").get<double>(), 2.0);
  EXPECT_GT(j.at("samples_used").get<int>(), 500) << "too little of the run survived the speed threshold";
  EXPECT_GT(j.at("residual_rms").get<double>(), 0.0);
  const auto& params = j.at("parameters");
  for (const auto& [name, truth] : c.truth()) {
    SCOPED_TRACE(c.robot + " " + name);
    ASSERT_TRUE(params.contains(name)) << params.dump();
    const auto& p = params.at(name);
    const double value = p.at("value").get<double>();
    ASSERT_FALSE(p.at("std").is_null()) << "no standard deviation";
    const double sd = p.at("std").get<double>();
    const double err = value - truth.value;
    const bool relative = std::abs(truth.value) > 1e-9;
    std::printf("  %-8s %-26s %12.6g  true %12.6g  error %+10.3g %s  %+.2f std\n", c.robot.c_str(), name.c_str(), value,
                relative ? truth.value : 0.0, relative ? 100.0 * err / truth.value : err, relative ? "%" : " ",
                sd > 0.0 ? err / sd : 0.0);
    if (truth.rel_tol > 0.0) {
      EXPECT_LE(std::abs(err), truth.rel_tol * std::abs(truth.value))
          << value << " vs the plant's " << truth.value << " (" << 100.0 * truth.rel_tol << " %)";
    }
    EXPECT_GT(sd, 0.0);
    EXPECT_LE(std::abs(err), 3.0 * sd) << value << " vs the plant's " << truth.value << ", std " << sd;
  }
}

TEST(SysidFromLog, VerticalModuleRecoversThePlant) {
  const Case c{"vertical", "nac", true, vertical_truth};
  const auto j = excite_and_fit(c, temp_dir());
  check(c, j);
  if (j.contains("parameters")) {
    EXPECT_TRUE(j["parameters"]["torque_scale"].value("fixed", false)) << "a free handle cannot scale the torque";
  }
}

TEST(SysidFromLog, MotusRecoversThePlant) {
  const Case c{"motus", "simple", false, motus_truth};
  check(c, excite_and_fit(c, temp_dir()));
}

TEST(SysidFromLog, ManusRecoversThePlant) {
  const Case c{"manus", "simple", false, manus_truth};
  check(c, excite_and_fit(c, temp_dir()));
}

TEST(SysidFromLog, HelpAndBadFiles) {
  const auto help = run_process({sysid_bin(), "--help"});
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--model"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("manus-tables"), std::string::npos) << help.out;
  const fs::path dir = temp_dir();
  const fs::path missing = dir / "no_such.lcmlog";
  const auto r1 = run_process({sysid_bin(), missing.string(), "--model", "vertical"});
  EXPECT_EQ(r1.status, 2) << r1.err;
  EXPECT_NE(r1.err.find(missing.string()), std::string::npos) << r1.err;
  const fs::path text = dir / "not_a_log.lcmlog";
  std::ofstream(text) << "this is not an LCM log\n";
  const auto r2 = run_process({sysid_bin(), text.string(), "--model", "manus"});
  EXPECT_EQ(r2.status, 2) << r2.err;
  EXPECT_NE(r2.err.find(text.string()), std::string::npos) << r2.err;
  const auto r3 = run_process({sysid_bin(), text.string(), "--model", "scara"});
  EXPECT_EQ(r3.status, 2) << r3.err;
  const auto r4 = run_process({sysid_bin(), text.string()});
  EXPECT_EQ(r4.status, 2) << "--model is required: " << r4.err;
  fs::remove(text);
}

TEST(SysidFromLog, ALogOfAnotherRobotIsRefused) {
  const fs::path dir = temp_dir();
  const fs::path log = dir / "vertical_short.lcmlog";
  const auto run = run_process({backdrive_run(), "--config", source_path("robots/vertical.yaml"), "--fast",
                                "--duration", "1", "--lcm-url", "memq://", "--log", log.string()});
  ASSERT_EQ(run.status, 0) << run.err;
  const auto r = run_process({sysid_bin(), log.string(), "--model", "motus"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("1 joints"), std::string::npos) << r.err;
  fs::remove(log);
}

}  // namespace
}  // namespace backdrive::test
