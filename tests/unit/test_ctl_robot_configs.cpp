// The `controller:` sections of the shipped robot files build every law of the
// table (in its passivity layer) and its safety stage, and half a second of the
// loop's tick on the file's simulated robot (its sensing, latency and plant)
// gives finite torques within the limits and no fault.
#include "backdrive/controllers/factory.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/system.hpp"

#include <gtest/gtest.h>

#include <filesystem>

using namespace backdrive;
using namespace backdrive::controllers;

namespace {
std::filesystem::path robot(const char* name) {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / name;
}

template <class M>
void build_all(const char* file) {
  const auto yaml = robot(file);
  const M model = robots::load_model<M>(yaml);
  runtime::RobotFile rf = runtime::load_robot_file(yaml);
  EXPECT_GT(rf.controller.law("simple").keys().size(), 0U) << file << ": no controller section";
  bool default_known = false;
  for (const auto& name : law_names()) default_known |= name == rf.controller.name;
  EXPECT_TRUE(default_known) << file << ": controller.name " << rf.controller.name;
  rf.loop.clock = runtime::ClockMode::kFast;
  rf.loop.duration_s = 0.5;
  rf.loop.handle_signals = false;
  for (const auto& name : law_names()) {
    SCOPED_TRACE(std::string(file) + " " + name);
    auto device = hal::sim::make_sim_device(model, rf.sim);
    auto stages = runtime::make_stages(model, rf, name, device->command_latency_ticks());
    runtime::ControlLoop<M> loop(model, rf.loop);
    stages.attach(loop);
    double worst = 0.0;
    loop.set_observer([&](const auto& v) {
      for (int i = 0; i < M::kDof; ++i) {
        worst = std::max(worst, std::abs(v.command.joint_torque[i]) / stages.safety->params().tau_limit[i]);
      }
      EXPECT_TRUE(v.command.joint_torque.allFinite());
    });
    const auto result = loop.run(*device, *stages.law);
    EXPECT_EQ(result.reason, runtime::ExitReason::kCompleted);
    EXPECT_EQ(loop.statistics().fault_bits, 0U) << std::hex << loop.statistics().fault_bits;
    EXPECT_EQ(loop.statistics().ticks, 500);
    EXPECT_LE(worst, 1.0);
  }
}
}  // namespace

TEST(RobotControllerConfigs, Vertical) { build_all<robots::ScrewModule>("vertical.yaml"); }
TEST(RobotControllerConfigs, Manus) { build_all<robots::FiveBar>("manus.yaml"); }
TEST(RobotControllerConfigs, Motus) { build_all<robots::CartesianBelt>("motus.yaml"); }
TEST(RobotControllerConfigs, ManusVertical) { build_all<robots::ManusVertical>("manus_vertical.yaml"); }

TEST(RobotControllerConfigs, BadValueNamesFileAndField) {
  const auto dir = std::filesystem::temp_directory_path() / "backdrive_ctl_cfg_test";
  std::filesystem::create_directories(dir);
  const auto f = dir / "bad.yaml";
  {
    std::FILE* fp = std::fopen(f.string().c_str(), "w");
    ASSERT_NE(fp, nullptr);
    std::fputs("controller:\n  name: force-feedback\n  force-feedback:\n    force_gain: 500\n", fp);
    std::fclose(fp);
  }
  const ControllerConfig cfg = load_controller_config(f);
  const auto model = robots::load_model<robots::ScrewModule>(robot("vertical.yaml"));
  try {
    make_controller(cfg.name, cfg, model, 1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), f.string());
    EXPECT_EQ(e.element(), "controller.force-feedback.force_gain");
  }
}

// ControllerConfig::set changes only the config it is called on: copies share
// the yaml node until one of them sets a value (a bug once assigned into the
// shared node, so a copy's override reached the original).
TEST(RobotControllerConfigs, SetOnACopyLeavesTheOriginalAlone) {
  const ControllerConfig original = load_controller_config(robot("manus.yaml"));
  const double damping = original.law("channel").node()["damping"].as<double>();
  ControllerConfig copy = original;
  copy.set("channel", "damping", damping + 123.0);
  copy.set("nac", "brand_new_field", "1");
  EXPECT_EQ(original.law("channel").node()["damping"].as<double>(), damping);
  EXPECT_FALSE(original.law("nac").node()["brand_new_field"].IsDefined());
  EXPECT_EQ(copy.law("channel").node()["damping"].as<double>(), damping + 123.0);
  EXPECT_EQ(copy.law("nac").node()["brand_new_field"].as<int>(), 1);
  // and a second copy of the changed one is independent again
  ControllerConfig second = copy;
  second.set("channel", "damping", 1.0);
  EXPECT_EQ(copy.law("channel").node()["damping"].as<double>(), damping + 123.0);
  // a config without a section (set in code) starts an empty map
  ControllerConfig in_code;
  in_code.section = YAML::Node();
  in_code.set("channel", "damping", 42.0);
  EXPECT_EQ(in_code.law("channel").node()["damping"].as<double>(), 42.0);
}
