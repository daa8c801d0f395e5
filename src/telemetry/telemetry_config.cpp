// The `telemetry:` section of a robot yaml.
#include "backdrive/telemetry/telemetry_config.hpp"

#include "config/yaml_section.hpp"

#include "backdrive/config/error.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>

namespace backdrive::telemetry {

PublisherOptions load_telemetry_options(const std::filesystem::path& yaml_file) {
  PublisherOptions o;
  const std::string file = yaml_file.string();
  const YAML::Node root = config::load_yaml_document(yaml_file);
  const YAML::Node t = root["telemetry"];
  if (!t) return o;
  if (!t.IsMap()) throw ConfigError(file, "telemetry", "expected a map");
  for (const auto& kv : t) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = "telemetry." + key;
    if (!kv.second.IsScalar() && !kv.second.IsNull()) throw ConfigError(file, where, "expected a single value");
    const std::string v = kv.second.IsNull() ? std::string() : kv.second.Scalar();
    if (key == "channel_prefix") {
      for (char c : v) {
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '/' || c == '.')) {
          throw ConfigError(file, where, "letters, digits and _-/. only, got '" + v + "'");
        }
      }
      o.channel_prefix = v;
    } else if (key == "lcm_url") {
      if (!v.empty()) o.lcm_url = v;
    } else if (key == "publish") {
      try {
        o.publish_to_bus = kv.second.as<bool>();
      } catch (const YAML::Exception&) {
        throw ConfigError(file, where, "expected true or false");
      }
    } else if (key == "ring_capacity") {
      long n = 0;
      try {
        n = kv.second.as<long>();
      } catch (const YAML::Exception&) {
        throw ConfigError(file, where, "expected a whole number");
      }
      if (n < 64 || n > (1L << 20)) throw ConfigError(file, where, "must be in [64, 1048576], got " + v);
      o.ring_capacity = static_cast<std::size_t>(n);
    } else {
      throw ConfigError(file, where, "unknown key (known: channel_prefix, lcm_url, publish, ring_capacity)");
    }
  }
  return o;
}

}  // namespace backdrive::telemetry
