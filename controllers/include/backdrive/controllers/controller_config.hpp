#pragma once
// The `controller:` section of a robot yaml, read once outside the loop.
//
//   controller:
//     name: simple              # which law backdrive-run uses by default
//     simple:                   # one map per law, its Params by field name
//       stiffness: [2000, 2000] # N/m, one entry per task axis (one number: all axes)
//       damping: [40, 40]
//       gravity_compensation: true
//     admittance: {...}         # the low-level admittance structure beneath the law (off by default)
//     passivity: {...}          # the passivity layer around every law
//     safety: {...}             # the safety supervisor's overrides of the model's limits
//
// Each law's Params::from_config reads its map through config::YamlSection
// (unknown fields refused, booleans true/false) and validates the ranges; a
// ConfigError names the file and the element ("controller.simple.stiffness").

#include "backdrive/config/error.hpp"
#include "backdrive/config/yaml_section.hpp"

#include <filesystem>
#include <string>

namespace backdrive::controllers {

/// The source name used in errors for parameters set in code rather than read from a file.
inline constexpr const char* kParamsInCode = "(parameters set in code)";

struct ControllerConfig {
  std::string file = kParamsInCode;  // the yaml file, for error messages
  std::string name = "simple";       // default law
  YAML::Node section{YAML::NodeType::Map};  // the `controller:` map

  /// The map of one law or layer (an empty section when absent: the defaults apply).
  config::YamlSection law(const std::string& law_name) const;
  /// Override controller.<law>.<field> with a YAML value ("3000", "[1, 2]", "true").
  /// The section is copied first, so other copies of this config are unaffected.
  void set(const std::string& law_name, const std::string& field, const std::string& yaml_value);
  void set(const std::string& law_name, const std::string& field, double value);
};

/// The `controller:` section of `yaml_file` (absent: defaults). Throws ConfigError.
ControllerConfig load_controller_config(const std::filesystem::path& yaml_file);
/// The same from a parsed document.
ControllerConfig read_controller_config(const config::YamlSection& root);

}  // namespace backdrive::controllers
