#pragma once
// Loading robot models from robots/NAME.yaml (+ the URDF it names).
//
// The yaml's `robot:` section says which model it describes and holds what URDF
// cannot express; the URDF gives link lengths (joint origins), masses and
// inertias (<inertial>), joint ranges and effort/velocity limits. See
// docs/robots/robot_files.md for the schema.
//
//   robot:
//     name: manus
//     type: five_bar            # five_bar | screw_module | cartesian_belt | manus_vertical
//     urdf: manus.urdf          # relative to the yaml's folder
//     five_bar: {...}           # the model's own section
//     friction: {...}
//     actuators: {...}
//     workspace: {...}
//
// Every loader throws backdrive::ConfigError naming the file (yaml or URDF), the
// element and what was expected. Loading happens once, outside the loop.

#include "backdrive/config/error.hpp"
#include "backdrive/robots/cartesian_belt.hpp"
#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/manus_vertical.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/robots/screw_module.hpp"

#include <filesystem>
#include <string>
#include <variant>
#include <vector>

namespace backdrive::robots {

/// What the `robot:` section says about the file, without building a model.
struct RobotInfo {
  std::string name;                 // robot.name
  std::string type;                 // robot.type
  std::filesystem::path yaml_file;  // as given
  std::filesystem::path urdf_file;  // resolved; empty for composites
  /// Every file loading the model reads besides this yaml, resolved: the URDF;
  /// for a composite its part files and theirs (a log carries them: backdrive-replay rerun).
  std::vector<std::filesystem::path> files;
};

RobotInfo read_robot_info(const std::filesystem::path& yaml_file);

FiveBar load_five_bar(const std::filesystem::path& yaml_file);
ScrewModule load_screw_module(const std::filesystem::path& yaml_file);
CartesianBelt load_cartesian_belt(const std::filesystem::path& yaml_file);
ManusVertical load_manus_vertical(const std::filesystem::path& yaml_file);
/// The 6-D test body (robot.type rigid_handle): typed loading only; load_robot refuses it (not in AnyRobot).
RigidHandle load_rigid_handle(const std::filesystem::path& yaml_file);

using AnyRobot = std::variant<FiveBar, ScrewModule, CartesianBelt, ManusVertical>;

/// Load whichever model robot.type names.
AnyRobot load_robot(const std::filesystem::path& yaml_file);

/// Typed loading: load_model<FiveBar>(file) etc.; a yaml of another type is a
/// ConfigError on robot.type.
template <class M>
M load_model(const std::filesystem::path& yaml_file);
template <>
inline FiveBar load_model<FiveBar>(const std::filesystem::path& f) {
  return load_five_bar(f);
}
template <>
inline ScrewModule load_model<ScrewModule>(const std::filesystem::path& f) {
  return load_screw_module(f);
}
template <>
inline CartesianBelt load_model<CartesianBelt>(const std::filesystem::path& f) {
  return load_cartesian_belt(f);
}
template <>
inline ManusVertical load_model<ManusVertical>(const std::filesystem::path& f) {
  return load_manus_vertical(f);
}
template <>
inline RigidHandle load_model<RigidHandle>(const std::filesystem::path& f) {
  return load_rigid_handle(f);
}

/// Resolve `--robot NAME` to NAME.yaml: a path with a '/' or ending in .yaml is
/// taken as given; otherwise the first of dirs holding NAME.yaml. Throws
/// ConfigError (element "robot") listing the folders searched.
std::filesystem::path find_robot_yaml(const std::string& name_or_path,
                                      const std::vector<std::filesystem::path>& dirs);

}  // namespace backdrive::robots
