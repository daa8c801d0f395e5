// backdrive-run refuses a bad configuration with exit status 2 and a message
// naming the problem, before any torque is written (it never starts the loop:
// no "ended:" summary, no JSON line).
#include "process.hpp"

#include <yaml-cpp/yaml.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

/// robots/manus.yaml with its URDF path made absolute and `edit` applied.
template <class Edit>
fs::path edited_manus(const std::string& name, Edit edit) {
  YAML::Node root = YAML::LoadFile(source_path("robots/manus.yaml"));
  root["robot"]["urdf"] = source_path("robots/") + root["robot"]["urdf"].as<std::string>();
  edit(root);
  const fs::path dir = temp_dir(name);
  const fs::path file = dir / "robot.yaml";
  std::ofstream(file) << YAML::Dump(root) << "\n";
  return file;
}

void expect_refused(const ProcessResult& r, const std::string& needle) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(r.out.find("ended:"), std::string::npos) << "the loop must not have started";
  EXPECT_EQ(r.out.find("\"ticks\""), std::string::npos);
}

TEST(RunConfigErrors, NonexistentConfig) {
  const auto r = run_process({backdrive_run(), "--config", "/nonexistent/robot.yaml", "--fast", "--duration", "1",
                              "--lcm-url", "memq://", "--json"});
  expect_refused(r, "/nonexistent/robot.yaml");
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

TEST(RunConfigErrors, NegativeStiffness) {
  const auto file = edited_manus("neg_stiffness", [](YAML::Node& root) {
    root["controller"]["name"] = "simple";
    root["controller"]["simple"]["stiffness"] = std::vector<double>{-200.0, 200.0};
  });
  const auto r = run_process({backdrive_run(), "--config", file.string(), "--fast", "--duration", "1", "--lcm-url",
                              "memq://", "--json"});
  expect_refused(r, "controller.simple.stiffness");
  EXPECT_NE(r.err.find(file.string()), std::string::npos) << r.err;
  fs::remove_all(file.parent_path());
}

TEST(RunConfigErrors, UnknownRobot) {
  const auto file = edited_manus("unknown_robot", [](YAML::Node& root) { root["robot"]["type"] = "hexapod"; });
  const auto r = run_process({backdrive_run(), "--config", file.string(), "--fast", "--duration", "1", "--lcm-url",
                              "memq://", "--json"});
  expect_refused(r, "robot.type");
  EXPECT_NE(r.err.find("hexapod"), std::string::npos) << r.err;
  fs::remove_all(file.parent_path());
}

TEST(RunConfigErrors, BadLoopTaskAndTelemetrySections) {
  struct Case {
    const char* name;
    void (*edit)(YAML::Node&);
    const char* element;
  };
  const Case cases[] = {
      {"loop_rate", [](YAML::Node& r) { r["loop"]["rate_hz"] = -1000.0; }, "loop.rate_hz"},
      {"loop_key", [](YAML::Node& r) { r["loop"]["rate"] = 1000.0; }, "loop.rate"},
      {"task_name", [](YAML::Node& r) { r["task"]["name"] = "juggling"; }, "task.name"},
      {"task_radius", [](YAML::Node& r) { r["task"]["clock"]["radius"] = -0.1; }, "task.clock.radius"},
      {"telemetry_key", [](YAML::Node& r) { r["telemetry"]["colour"] = "red"; }, "telemetry.colour"},
  };
  for (const auto& c : cases) {
    const auto file = edited_manus(c.name, c.edit);
    const auto r = run_process({backdrive_run(), "--config", file.string(), "--fast", "--duration", "1", "--lcm-url",
                                "memq://", "--json"});
    SCOPED_TRACE(c.name);
    expect_refused(r, c.element);
    fs::remove_all(file.parent_path());
  }
}

TEST(RunConfigErrors, SocketcanIsRefusedWithWhatIsMissing) {
  // --fast on a real bus, a yaml without a hal: section, --can-interface without socketcan
  auto r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--hal", "socketcan", "--fast",
                        "--duration", "1", "--lcm-url", "memq://"});
  expect_refused(r, "--hal socketcan takes no --fast");
  r = run_process({backdrive_run(), "--config", source_path("robots/motus.yaml"), "--hal", "socketcan", "--duration",
                   "1", "--lcm-url", "memq://"});
  expect_refused(r, "hal: missing: --hal socketcan needs the drives' node ids and scaling");
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--can-interface", "vcan0",
                   "--fast", "--duration", "1", "--lcm-url", "memq://"});
  expect_refused(r, "--can-interface: belongs to --hal socketcan");
  // this machine's kernel has no AF_CAN (the vm tests run on one that has): the message says what to do
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--hal", "socketcan",
                   "--can-interface", "bdnosuch0", "--duration", "1", "--lcm-url", "memq://"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_TRUE(r.err.find("this kernel has no AF_CAN") != std::string::npos ||
              r.err.find("no CAN interface 'bdnosuch0'") != std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("\"ticks\""), std::string::npos);
}

TEST(RunConfigErrors, AForceLawOnSocketcanNeedsTheFtSensor) {
  // without hal.ft_sensor the CAN device measures no force: a law that needs it is refused, naming the section
  const auto file = edited_manus("no_ft_sensor", [](YAML::Node& root) { root["hal"].remove("ft_sensor"); });
  for (const char* law : {"nac", "force-feedback"}) {
    const auto r = run_process({backdrive_run(), "--config", file.string(), "--hal", "socketcan", "--controller", law,
                                "--can-interface", "bdnosuch0", "--duration", "1", "--lcm-url", "memq://"});
    SCOPED_TRACE(law);
    expect_refused(r, "hal.ft_sensor: missing: the law '" + std::string(law) + "' uses the handle's measured force");
  }
  // a law without the force is not refused for it (it gets as far as the bus, which this machine lacks)
  auto r = run_process({backdrive_run(), "--config", file.string(), "--hal", "socketcan", "--controller", "simple",
                        "--can-interface", "bdnosuch0", "--duration", "1", "--lcm-url", "memq://"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.find("hal.ft_sensor"), std::string::npos) << r.err;
  // with the sensor (robots/manus.yaml as shipped) the force law is allowed as far as the bus too
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--hal", "socketcan", "--controller",
                   "nac", "--can-interface", "bdnosuch0", "--duration", "1", "--lcm-url", "memq://"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.find("hal.ft_sensor"), std::string::npos) << r.err;
  EXPECT_TRUE(r.err.find("this kernel has no AF_CAN") != std::string::npos ||
              r.err.find("no CAN interface 'bdnosuch0'") != std::string::npos)
      << r.err;
  // the simulated robot's sensor faults need the sensor too
  const std::string simdrive = std::string(BACKDRIVE_BIN_DIR) + "/backdrive-simdrive";
  r = run_process({simdrive, "--config", file.string(), "--can-interface", "bdnosuch0", "--fault", "ft_stop@1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("ft_stop needs an F/T sensor"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("has no hal.ft_sensor section"), std::string::npos) << r.err;
  fs::remove_all(file.parent_path());
}

TEST(SimdriveConfigErrors, BadFaultsAndMissingSectionsAreRefused) {
  const std::string simdrive = std::string(BACKDRIVE_BIN_DIR) + "/backdrive-simdrive";
  auto r = run_process({simdrive, "--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--fault"), std::string::npos);
  for (const auto& [fault, needle] : std::vector<std::pair<std::string, std::string>>{
           {"heartbeat_stop", "expected KIND:NODE@T"},
           {"melt:1@2", "unknown fault 'melt'"},
           {"emcy:x@2", "expected KIND:NODE@T"},
           {"emcy:1@-3", "T seconds >= 0"},
           {"emcy:9@1", "node 9 is not a drive"},
           {"ft_stop@soon", "expected ft_stop@T, T seconds >= 0"},
           {"ft_saturate:1@2", "expected ft_saturate@T"},
           {"ft_drop:0@1", "ft_drop:N@T drops the frames of N >= 1 SYNCs"},
           {"delay_pdos:1@2", "expected delay_pdos:NODE:MS@T, 0 < MS <= 1000"},
           {"delay_pdos:1:0@2", "0 < MS <= 1000"}}) {
    r = run_process({simdrive, "--config", source_path("robots/manus.yaml"), "--can-interface", "vcan0", "--fault", fault});
    EXPECT_EQ(r.status, 2) << fault;
    EXPECT_NE(r.err.find(needle), std::string::npos) << fault << ": " << r.err;
  }
  r = run_process({simdrive, "--config", source_path("robots/motus.yaml")});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("hal: missing"), std::string::npos) << r.err;
  // a well-formed delay gets as far as the interface
  r = run_process({simdrive, "--config", source_path("robots/manus.yaml"), "--can-interface", "bdnosuch0", "--fault",
                   "delay_pdos:1:5@2"});
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.err.find("this kernel has no AF_CAN") != std::string::npos ||
              r.err.find("no CAN interface 'bdnosuch0'") != std::string::npos)
      << r.err;
  // a script: each line a --fault spec; an error names the file and the line
  const auto script = std::filesystem::temp_directory_path() / "backdrive_test_fault_script.txt";
  {
    std::ofstream out(script);
    out << "# a campaign\nheartbeat_stop:1@2.0   # the first drive's heartbeat\n\n  emcy:2@3\nmelt:1@4\n";
  }
  r = run_process({simdrive, "--config", source_path("robots/manus.yaml"), "--can-interface", "vcan0", "--fault-script",
                   script.string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(script.string() + ": line 5: unknown fault 'melt'"), std::string::npos) << r.err;
  r = run_process({simdrive, "--config", source_path("robots/manus.yaml"), "--fault-script", "/nonexistent/faults"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/nonexistent/faults"), std::string::npos) << r.err;
  std::filesystem::remove(script);
}

TEST(RunConfigErrors, BadCommandLine) {
  auto r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--hal", "ethercat",
                        "--duration", "1", "--lcm-url", "memq://"});
  expect_refused(r, "--hal");
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--controller", "nonsense",
                   "--fast", "--duration", "1", "--lcm-url", "memq://"});
  expect_refused(r, "unknown controller 'nonsense'");
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--task", "nonsense", "--fast",
                   "--duration", "1", "--lcm-url", "memq://"});
  expect_refused(r, "unknown task 'nonsense'");
  r = run_process({backdrive_run(), "--no-such-option"});
  EXPECT_EQ(r.status, 2);
  r = run_process({backdrive_run(), "--config", source_path("robots/manus.yaml"), "--fast", "--duration", "1",
                   "--lcm-url", "memq://", "--log", "/nonexistent/dir/a.lcmlog"});
  expect_refused(r, "/nonexistent/dir/a.lcmlog");
}

TEST(RunConfigErrors, HelpExitsZero) {
  const auto r = run_process({backdrive_run(), "--help"});
  EXPECT_EQ(r.status, 0);
  for (const char* opt : {"--config", "--hal", "--controller", "--task", "--duration", "--fast", "--seed", "--log",
                          "--lcm-url", "--channel-prefix", "--json"}) {
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  }
}

}  // namespace
}  // namespace backdrive::test
