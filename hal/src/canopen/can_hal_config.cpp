// The `hal:` section of a robot yaml, read through config::YamlSection.
#include "backdrive/hal/canopen/can_hal_config.hpp"

#include "backdrive/config/yaml_section.hpp"

#include <cstdio>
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

std::string hex_id(long id) {
  char b[16];
  std::snprintf(b, sizeof b, "%03lXh", id);
  return b;
}

// An 11-bit identifier, written as 0x1A5 or 421.
long read_can_id(const YamlSection& s, const std::string& key) {
  const YAML::Node n = s.raw(key);
  if (!n.IsDefined() || n.IsNull()) s.fail(key, "missing (an 11-bit CAN identifier, 0x001..0x7FF)");
  const std::string text = n.IsScalar() ? n.Scalar() : std::string();
  long v = -1;
  std::size_t used = 0;
  try {
    const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
    v = std::stol(hex ? text.substr(2) : text, &used, hex ? 16 : 10);
    if (hex) used += 2;
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size()) {
    s.fail(key, "expected an 11-bit CAN identifier (0x1A5 or 421), got '" + (text.empty() ? "(not a number)" : text) + "'");
  }
  if (v < 1 || v > 0x7FF) s.fail(key, text + " is outside the 11-bit identifiers 0x001..0x7FF");
  return v;
}

// Which of the drives' and the master's identifiers `id` is, or "".
std::string canopen_use_of(long id, const std::vector<DriveScaling>& drives) {
  if (id == 0x000) return "NMT";
  if (id == 0x080) return "SYNC";
  for (const DriveScaling& d : drives) {
    const struct {
      long base;
      const char* what;
    } uses[] = {{0x080, "EMCY"}, {0x180, "TPDO1"}, {0x200, "RPDO1"}, {0x280, "TPDO2"},
                {0x580, "SDO answer"}, {0x600, "SDO request"}, {0x700, "heartbeat"}};
    for (const auto& u : uses) {
      if (id == u.base + d.node) return std::string(u.what) + " of node " + std::to_string(d.node);
    }
  }
  return "";
}

FtAxis read_axis(const YamlSection& f, std::size_t i, const std::string& word) {
  static const char* const kNames[] = {"x", "y", "z", "tx", "ty", "tz"};
  FtAxis a;
  std::string w = word;
  if (!w.empty() && (w[0] == '-' || w[0] == '+')) {
    a.sign = w[0] == '-' ? -1 : 1;
    w = w.substr(1);
  }
  for (int k = 0; k < 6; ++k) {
    if (w == kNames[k]) {
      a.source = k;
      return a;
    }
  }
  f.fail("axes[" + std::to_string(i) + "]",
         "'" + word + "': expected a sensor axis x, y, z (force) or tx, ty, tz (torque), optionally with a sign (-y)");
}

FtSensorConfig read_ft_sensor(const YamlSection& f, const CanHalConfig& hal_cfg) {
  f.allow_only({"force_id", "torque_id", "counts_per_N", "counts_per_Nm", "axes", "timeout_s", "synchronous"});
  FtSensorConfig c;
  c.present = true;
  const long force_id = read_can_id(f, "force_id");
  if (const std::string use = canopen_use_of(force_id, hal_cfg.drives); !use.empty()) {
    f.fail("force_id", hex_id(force_id) + " is the " + use + "; give the sensor an identifier of its own");
  }
  c.force_id = static_cast<std::uint32_t>(force_id);
  if (f.has("torque_id")) {
    const long torque_id = read_can_id(f, "torque_id");
    if (const std::string use = canopen_use_of(torque_id, hal_cfg.drives); !use.empty()) {
      f.fail("torque_id", hex_id(torque_id) + " is the " + use + "; give the sensor an identifier of its own");
    }
    if (torque_id == force_id) f.fail("torque_id", "is force_id too: the force and torque frames need two identifiers");
    c.torque_id = static_cast<int>(torque_id);
  }
  if (!f.has("counts_per_N")) f.fail("counts_per_N", "missing (the force frame's int16 counts per newton)");
  c.counts_per_N = f.positive_or("counts_per_N", c.counts_per_N, 1e6);
  if (f.has("counts_per_Nm") && c.torque_id < 0) {
    f.fail("counts_per_Nm", "belongs to a sensor with a torque frame (torque_id)");
  }
  if (c.torque_id >= 0 && !f.has("counts_per_Nm")) {
    f.fail("counts_per_Nm", "missing (the torque frame's int16 counts per newton metre)");
  }
  c.counts_per_Nm = f.positive_or("counts_per_Nm", c.counts_per_Nm, 1e6);
  const YAML::Node axes = f.raw("axes");
  if (!axes.IsDefined() || axes.IsNull()) {
    f.fail("axes", "missing (the task-space components from the sensor's axes, in order, e.g. [x, y] or [-y, x])");
  }
  if (!axes.IsSequence() || axes.size() < 1 || axes.size() > 6) {
    f.fail("axes", "expected a list of 1 to 6 sensor axes, e.g. [x, y] or [-y, x]");
  }
  bool used[6] = {};
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (!axes[i].IsScalar()) f.fail("axes[" + std::to_string(i) + "]", "expected a sensor axis (x, -y, tz, ...)");
    const FtAxis a = read_axis(f, i, axes[i].Scalar());
    if (used[a.source]) {
      f.fail("axes[" + std::to_string(i) + "]", "'" + axes[i].Scalar() + "': that sensor axis is given twice");
    }
    used[a.source] = true;
    if (a.source >= 3 && c.torque_id < 0) {
      f.fail("axes[" + std::to_string(i) + "]", "'" + axes[i].Scalar() + "' is a torque axis: it needs torque_id");
    }
    c.axes.push_back(a);
  }
  c.timeout_s = f.positive_or("timeout_s", hal_cfg.pdo_timeout_s, 10.0);
  c.synchronous = f.boolean_or("synchronous", c.synchronous);
  if (!c.synchronous) {
    f.fail("synchronous", "false is not built yet: the sensor must send its frames on every SYNC (synchronous: true)");
  }
  return c;
}

CanHalConfig read_root(const YamlSection& root) {
  CanHalConfig cfg;
  cfg.file = root.file();
  if (!root.has("hal")) return cfg;
  const YamlSection h = root.section("hal");
  cfg.present = true;
  h.allow_only({"can_interface", "bitrate", "max_bus_load", "heartbeat_ms", "heartbeat_timeout_s", "pdo_timeout_s",
                "sdo_timeout_s", "bootup_timeout_s", "enable_timeout_s", "reset_faults_at_bring_up", "drives",
                "ft_sensor"});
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
  if (h.has("ft_sensor")) cfg.ft_sensor = read_ft_sensor(h.section("ft_sensor"), cfg);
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
