#pragma once
// The `analysis:` section of robots/NAME.yaml, read by backdrive-ellipses:
//
//   analysis:
//     task: clock
//     clock:
//       centre: [0.0, 0.579]      # P1, m, world frame
//       radius: 0.14              # m
//       p2_direction_deg: -90     # direction from P1 to P2, degrees from +x (counterclockwise)
//       order: clockwise          # P2 -> P9, seen from above
//     torque_bound: [14, 14]      # τ_bound of 004 eq. (12) in the paper's convention
//     bound_convention: paper     # default convention: paper | physical
//     physical_torque_bound: [14, 14]  # optional; default: the model's peak actuator efforts
//     note: "..."                 # optional; printed with the tables
//
// See docs/ellipsoids.md. ConfigError names the file and the element.

#include "backdrive/analysis/clock_task.hpp"
#include "backdrive/config/error.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::analysis {

enum class BoundConvention { kPaper, kPhysical };

struct AnalysisConfig {
  std::string task = "clock";
  ClockTask clock{};
  std::vector<double> torque_bound;                         ///< paper convention, per actuator
  BoundConvention convention = BoundConvention::kPaper;
  std::optional<std::vector<double>> physical_torque_bound;  ///< absent: use the model's tau_peak
  std::string note;
};

/// Read the `analysis:` section of `yaml_file`; `dof` is the number of actuators
/// (the length torque_bound must have; a single number is broadcast).
AnalysisConfig load_analysis_config(const std::filesystem::path& yaml_file, int dof);

}  // namespace backdrive::analysis
