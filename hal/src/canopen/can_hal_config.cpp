// The `hal:` section of a robot yaml, read through config::YamlSection.
#include "backdrive/hal/canopen/can_hal_config.hpp"

#include "backdrive/config/yaml_section.hpp"

#include <set>

namespace backdrive::hal::canopen {
namespace {

using config::YamlSection;

DriveScaling read_drive(const YamlSection& d) {
  d.allow_only({"node", "counts_per_rev", "gear_ratio", "lead_m", "rated_torque_Nm", "direction", "position_offset",
                "max_torque_per_mille"});
  DriveScaling s;
  if (!d.has("node")) d.fail("node", "missing (the drive's CANopen node id, 1..127)");
  s.node = static_cast<int>(d.integer("node", 1, 127));
  if (!d.has("counts_per_rev")) d.fail("counts_per_rev", "missing (the motor encoder's counts per revolution)");
  s.counts_per_rev = d.positive_or("counts_per_rev", s.counts_per_rev, 1e9);
  if (d.has("gear_ratio") == d.has("lead_m")) {
    d.fail("gear_ratio", "give exactly one of gear_ratio (a revolute joint: motor revolutions per joint revolution) "
                         "or lead_m (a prismatic joint: joint metres per motor revolution)");
  }
  if (d.has("gear_ratio")) {
    s.joint_per_motor_rev = 2.0 * std::numbers::pi / d.positive_or("gear_ratio", 1.0, 1e6);
  } else {
    s.joint_per_motor_rev = d.positive_or("lead_m", 0.005, 10.0);
    s.prismatic = true;
  }
  if (!d.has("rated_torque_Nm")) d.fail("rated_torque_Nm", "missing (the motor's rated torque, 6076h: 1000 per mille)");
  s.rated_torque_Nm = d.positive_or("rated_torque_Nm", s.rated_torque_Nm, 1e4);
  s.direction = d.sign_or("direction", s.direction);
  s.position_offset = d.number_or("position_offset", s.position_offset, -1e3, 1e3);
  s.max_torque_per_mille = static_cast<std::int16_t>(d.integer_or("max_torque_per_mille", s.max_torque_per_mille, 1, 32767));
  return s;
}

CanHalConfig read_root(const YamlSection& root) {
  CanHalConfig cfg;
  cfg.file = root.file();
  if (!root.has("hal")) return cfg;
  const YamlSection h = root.section("hal");
  cfg.present = true;
  h.allow_only({"can_interface", "bitrate", "max_bus_load", "heartbeat_ms", "heartbeat_timeout_s", "pdo_timeout_s",
                "sdo_timeout_s", "bootup_timeout_s", "enable_timeout_s", "reset_faults_at_bring_up", "drives"});
  cfg.can_interface = h.word_or("can_interface", cfg.can_interface);
  if (cfg.can_interface.empty() || cfg.can_interface.size() > 15) {
    h.fail("can_interface", "expected an interface name of 1 to 15 characters (can0, vcan0)");
  }
  cfg.bitrate = h.number_or("bitrate", cfg.bitrate, 10'000.0, 1'000'000.0);
  cfg.max_bus_load = h.number_or("max_bus_load", cfg.max_bus_load, 0.05, 1.0);
  cfg.heartbeat_ms = static_cast<std::uint16_t>(h.integer_or("heartbeat_ms", cfg.heartbeat_ms, 1, 65535));
  cfg.heartbeat_timeout_s = h.positive_or("heartbeat_timeout_s", cfg.heartbeat_timeout_s, 65.0);
  if (cfg.heartbeat_timeout_s * 1e3 <= cfg.heartbeat_ms) {
    h.fail("heartbeat_timeout_s", "must be longer than heartbeat_ms (" + std::to_string(cfg.heartbeat_ms) +
                                      " ms), or every heartbeat would be late");
  }
  cfg.pdo_timeout_s = h.positive_or("pdo_timeout_s", cfg.pdo_timeout_s, 10.0);
  cfg.sdo_timeout_s = h.positive_or("sdo_timeout_s", cfg.sdo_timeout_s, 10.0);
  cfg.bootup_timeout_s = h.positive_or("bootup_timeout_s", cfg.bootup_timeout_s, 60.0);
  cfg.enable_timeout_s = h.positive_or("enable_timeout_s", cfg.enable_timeout_s, 60.0);
  cfg.reset_faults_at_bring_up = h.boolean_or("reset_faults_at_bring_up", cfg.reset_faults_at_bring_up);
  if (!h.has("drives")) h.fail("drives", "missing (one drive per joint, in joint order)");
  std::set<int> nodes;
  for (const YamlSection& d : h.sections("drives")) {
    cfg.drives.push_back(read_drive(d));
    if (!nodes.insert(cfg.drives.back().node).second) {
      d.fail("node", "node " + std::to_string(cfg.drives.back().node) + " is given to two drives");
    }
  }
  if (cfg.drives.empty()) h.fail("drives", "expected at least one drive");
  return cfg;
}

}  // namespace

CanHalConfig load_can_hal_config(const std::filesystem::path& yaml_file) {
  return read_root(config::load_yaml_file(yaml_file));
}

CanHalConfig parse_can_hal_config(const std::string& yaml_text, const std::string& label) {
  return read_root(config::parse_yaml_text(yaml_text, label));
}

}  // namespace backdrive::hal::canopen
