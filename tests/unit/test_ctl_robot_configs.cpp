// The `controller:` sections of the shipped robot files build every law, wrapped
// in the passivity layer and the safety supervisor, and one update on the
// model's initial state returns finite torques within the limits.
#include "backdrive/controllers/factory.hpp"
#include "backdrive/robots/load.hpp"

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
  const ControllerConfig cfg = load_controller_config(yaml);
  EXPECT_FALSE(cfg.laws.empty()) << file << ": no controller section";
  bool default_known = false;
  for (const auto& name : controller_names()) default_known |= name == cfg.name;
  EXPECT_TRUE(default_known) << file << ": controller.name " << cfg.name;
  for (const auto& name : controller_names()) {
    SCOPED_TRACE(std::string(file) + " " + name);
    auto sup = make_supervised(name, cfg, model);
    ControlInput<M::kDof, M::kTaskDim> in;
    Vector<M::kTaskDim> x = 0.5 * (model.workspace_min + model.workspace_max);
    const auto ik = inverse_kinematics(model, x);
    ASSERT_TRUE(ik.ok);
    in.joint.position = ik.q;
    in.task.position = forward_kinematics(model, ik.q);
    in.x_ref = in.task.position;
    sup->reset(in);
    const auto out = sup->update(in, Seconds(0.001));
    EXPECT_FALSE(out.safe_mode) << std::hex << out.fault_bits;
    EXPECT_TRUE(out.tau_joint.allFinite());
    for (int i = 0; i < M::kDof; ++i) EXPECT_LE(std::abs(out.tau_joint[i]), sup->params().tau_limit[i]);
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
    make_controller(cfg.name, cfg, model);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), f.string());
    EXPECT_EQ(e.element(), "controller.force-feedback.force_gain");
  }
}
