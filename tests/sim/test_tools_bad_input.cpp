// Every tool that reads robot files refuses a malformed URDF or YAML with exit
// status 2 and a message that names the file and the element (issue 2, Must show).

#include "process.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

void replace_once(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << "fixture text '" << from << "' not found";
  text.replace(at, from.size(), to);
}

// A copy of robots/ in a fresh temporary folder, one file of which is broken.
class BrokenRobots : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("backdrive_bad_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const auto& e : fs::directory_iterator(fs::path(BACKDRIVE_SOURCE_DIR) / "robots")) {
      fs::copy_file(e.path(), dir_ / e.path().filename());
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  void break_file(const std::string& name, const std::string& from, const std::string& to) {
    std::string text = backdrive::test::slurp(dir_ / name);
    replace_once(text, from, to);
    write(dir_ / name, text);
  }

  // Each tool's way of being pointed at a robot file (or the folder of them).
  std::vector<std::vector<std::string>> commands_for(const std::string& yaml) const {
    const std::string bin = BACKDRIVE_BIN_DIR;
    const std::string cfg = (dir_ / yaml).string();
    return {
        {bin + "/backdrive-ellipses", "--config", cfg},
        {bin + "/backdrive-run", "--config", cfg, "--fast", "--duration", "0.01", "--lcm-url", "memq://"},
        {bin + "/backdrive-sysid", "manus-tables", "--config", cfg},
        {bin + "/backdrive-experiments", "run", "manus-stiffness", "--robots", dir_.string()},
    };
  }

  void expect_all_refuse(const std::string& yaml, const std::string& file_named,
                         const std::string& element_named) {
    for (const auto& argv : commands_for(yaml)) {
      const auto r = backdrive::test::run_process(argv);
      const std::string& tool = argv.front();
      EXPECT_EQ(r.status, 2) << tool << "\n" << r.out << r.err;
      EXPECT_NE(r.err.find(file_named), std::string::npos)
          << tool << ": message does not name " << file_named << "\n" << r.err;
      EXPECT_NE(r.err.find(element_named), std::string::npos)
          << tool << ": message does not name " << element_named << "\n" << r.err;
    }
  }

  fs::path dir_;
};

}  // namespace

TEST_F(BrokenRobots, UrdfWithANegativeMass) {
  break_file("manus.urdf", "<mass value=\"1.2", "<mass value=\"-1.2");  // the handle
  expect_all_refuse("manus.yaml", (dir_ / "manus.urdf").string(), "mass");
}

TEST_F(BrokenRobots, UrdfThatIsNotXml) {
  break_file("manus.urdf", "<inertial>", "<inertial><oops");
  expect_all_refuse("manus.yaml", (dir_ / "manus.urdf").string(), "line");
}

TEST_F(BrokenRobots, YamlWithAWordForANumber) {
  break_file("manus.yaml", "peak_torque: [14, 14]", "peak_torque: [fourteen, 14]");
  expect_all_refuse("manus.yaml", (dir_ / "manus.yaml").string(), "peak_torque");
}

TEST_F(BrokenRobots, YamlThatIsNotYaml) {
  break_file("manus.yaml", "robot:\n", "robot: [\n");
  expect_all_refuse("manus.yaml", (dir_ / "manus.yaml").string(), "line");
}
