#pragma once
// The `controller:` section of a robot yaml, parsed once outside the loop.
//
//   controller:
//     name: simple              # which law backdrive-run uses by default
//     simple:                   # one map per law, its Params by field name
//       stiffness: [2000, 2000] # N/m, one entry per task axis
//       damping: [40, 40]
//
// Values are kept as named lists of doubles; each law's Params::from_config
// reads its fields and validates them (ConfigError names file, field, range).

#include "backdrive/config/error.hpp"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace backdrive::controllers {

struct LawConfig {
  std::map<std::string, std::vector<double>> values;  // field -> numbers
  std::map<std::string, std::string> strings;         // field -> text
};

struct ControllerConfig {
  std::string file;                          // for error messages
  std::string name = "simple";               // default law
  std::map<std::string, LawConfig> laws;     // law name -> its fields

  /// The fields of one law (empty when absent: the law's defaults apply).
  const LawConfig& law(const std::string& law_name) const;
};

/// Parse the `controller:` section of `yaml_file`. Absent section: defaults.
/// Throws ConfigError naming the file and the element on malformed input.
ControllerConfig load_controller_config(const std::filesystem::path& yaml_file);

/// Read field `field` of `law` as exactly `n` numbers (a scalar is broadcast).
/// Returns `fallback` when absent; throws ConfigError on a wrong count.
std::vector<double> read_numbers(const ControllerConfig& cfg, const std::string& law,
                                 const std::string& field, std::size_t n,
                                 const std::vector<double>& fallback);

}  // namespace backdrive::controllers
