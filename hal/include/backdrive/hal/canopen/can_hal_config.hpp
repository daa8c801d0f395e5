#pragma once
// The `hal:` section of a robot yaml: how the robot's joints sit on a CANopen
// bus (issue 11). Read once, outside the loop, by `backdrive-run --hal
// socketcan` and `backdrive-simdrive`; both ends take their node ids and
// scaling from it, so they agree.
//
//   hal:
//     can_interface: can0          # --can-interface overrides it
//     bitrate: 1000000             # the bus's bit rate [bit/s] (the bus-load check; set the
//                                  # interface's own with `ip link set can0 type can bitrate ...`)
//     max_bus_load: 0.9            # the share of each cycle the cyclic frames may take, worst-case stuffing
//     heartbeat_ms: 20             # written to each drive's 1017h
//     heartbeat_timeout_s: 0.05    # the master's consumer time (> heartbeat_ms)
//     pdo_timeout_s: 0.01          # no status PDO for this long is a fault
//     sdo_timeout_s: 0.1
//     bootup_timeout_s: 1.0
//     enable_timeout_s: 1.0
//     reset_faults_at_bring_up: false
//     drives:                      # one per joint, in joint order
//       - node: 1
//         counts_per_rev: 4096     # the motor encoder's counts per motor revolution (6064h, 606Ch units)
//         gear_ratio: 10           # revolute joint: motor revolutions per joint revolution, or
//         # lead_m: 0.005          # prismatic joint: joint metres per motor revolution (screw lead over its gearing)
//         rated_torque_Nm: 0.5     # the motor's rated torque (6076h): 1000 ‰
//         direction: 1             # -1 when the motor turns against the joint's positive sense
//         position_offset: 0.0     # the joint position at encoder count 0 [rad or m]
//         max_torque_per_mille: 1000   # the drive's last bound on the target torque
//     ft_sensor:                   # optional: a force/torque sensor on the same bus (ft_sensor.hpp, docs/can.md)
//       force_id: 0x1A5            # 11-bit identifier of its force frame (Fx Fy Fz, sequence, status)
//       # torque_id: 0x1A6         # the torque frame (Tx Ty Tz, sequence, status) of a 6-axis sensor
//       counts_per_N: 20           # int16 counts per newton
//       # counts_per_Nm: 1000      # int16 counts per newton metre (with torque_id)
//       axes: [x, y]               # the task-space components, in order, from the sensor's axes, with signs
//       # timeout_s: 0.01          # a SYNC without the sensor's frame for this long is a fault (default pdo_timeout_s)
//       synchronous: true          # the sensor sends on every SYNC (the only kind built)
//
// One conversion serves both joint kinds: a motor revolution moves the joint
// by `joint_per_motor_rev` (2π/gear_ratio rad, or lead_m m), so
//   q = direction · counts / counts_per_rev · joint_per_motor_rev + position_offset
//   τ_joint = direction · τ_motor · 2π / joint_per_motor_rev      (power: τ_m ω_m = τ_j q̇)
//   τ_motor = ‰ / 1000 · rated_torque_Nm

#include "backdrive/config/error.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

namespace backdrive::hal::canopen {

struct DriveScaling {
  int node = 1;
  double counts_per_rev = 4096.0;
  double joint_per_motor_rev = 2.0 * std::numbers::pi;  // rad or m per motor revolution
  bool prismatic = false;                                // given as lead_m
  double rated_torque_Nm = 1.0;
  int direction = 1;
  double position_offset = 0.0;
  std::int16_t max_torque_per_mille = 1000;

  double joint_position(std::int32_t counts) const noexcept {
    return direction * (static_cast<double>(counts) / counts_per_rev) * joint_per_motor_rev + position_offset;
  }
  double joint_velocity(std::int32_t counts_per_s) const noexcept {
    return direction * (static_cast<double>(counts_per_s) / counts_per_rev) * joint_per_motor_rev;
  }
  /// The joint's effort [N·m or N] for a motor torque in ‰ of rated.
  double joint_effort(double per_mille) const noexcept {
    return direction * (per_mille / 1000.0) * rated_torque_Nm * 2.0 * std::numbers::pi / joint_per_motor_rev;
  }
  /// The target torque [‰ of rated, rounded, within ±32767] for a joint effort; 0 for a NaN.
  std::int16_t per_mille(double joint_effort_value) const noexcept {
    const double pm =
        direction * joint_effort_value * joint_per_motor_rev / (2.0 * std::numbers::pi) / rated_torque_Nm * 1000.0;
    if (!std::isfinite(pm)) return pm > 0 ? 32767 : (pm < 0 ? -32767 : 0);
    const double r = std::round(pm);
    return static_cast<std::int16_t>(r > 32767.0 ? 32767.0 : (r < -32767.0 ? -32767.0 : r));
  }
  /// The encoder count of a joint position (the simulated drive's side).
  std::int32_t counts(double joint_position_value) const noexcept {
    const double c = (joint_position_value - position_offset) / joint_per_motor_rev * counts_per_rev * direction;
    if (!std::isfinite(c)) return 0;
    return static_cast<std::int32_t>(std::round(c > 2.1e9 ? 2.1e9 : (c < -2.1e9 ? -2.1e9 : c)));
  }
};

/// One task-space component of the F/T measurement: which sensor axis, with which sign.
struct FtAxis {
  int source = 0;  // 0..2: Fx, Fy, Fz of the force frame; 3..5: Tx, Ty, Tz of the torque frame
  int sign = 1;    // +1 or −1
};

/// `hal.ft_sensor`: a force/torque sensor whose frames ride the drives' bus (ft_sensor.hpp).
struct FtSensorConfig {
  bool present = false;       // the hal: section had an ft_sensor: section
  std::uint32_t force_id = 0x1A5;
  int torque_id = -1;         // -1: no torque frame (a force-only sensor)
  double counts_per_N = 20.0;
  double counts_per_Nm = 1000.0;
  std::vector<FtAxis> axes;   // one per task-space component, in order
  double timeout_s = 0.01;    // a SYNC left without the sensor's frame this long is a fault
  bool synchronous = true;    // sends on every SYNC (one frame, or two with torque_id, per cycle)
  /// The frames it puts on the bus each cycle.
  int frames_per_cycle() const noexcept { return present ? (torque_id >= 0 ? 2 : 1) : 0; }
};

struct CanHalConfig {
  std::string file = "(defaults)";  // for error messages
  bool present = false;             // the file had a hal: section
  std::string can_interface = "can0";
  double bitrate = 1'000'000.0;
  double max_bus_load = 0.9;  // of the worst case (every frame maximally stuffed), a bound real traffic stays under
  std::uint16_t heartbeat_ms = 20;
  double heartbeat_timeout_s = 0.05;
  double pdo_timeout_s = 0.01;
  double sdo_timeout_s = 0.1;
  double bootup_timeout_s = 1.0;
  double enable_timeout_s = 1.0;
  bool reset_faults_at_bring_up = false;
  std::vector<DriveScaling> drives;
  FtSensorConfig ft_sensor;
};

/// The `hal:` section of `yaml_file` (absent: present == false, no drives).
/// Throws ConfigError(file, "hal.xxx", "...") on malformed input.
CanHalConfig load_can_hal_config(const std::filesystem::path& yaml_file);
/// The same from yaml text (`label` names it in errors).
CanHalConfig parse_can_hal_config(const std::string& yaml_text, const std::string& label);

}  // namespace backdrive::hal::canopen
