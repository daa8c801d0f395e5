#include "backdrive/controllers/controller_config.hpp"

#include "config/yaml_section.hpp"

#include <yaml-cpp/yaml.h>

namespace backdrive::controllers {

namespace {
const LawConfig kEmptyLaw{};
}

const LawConfig& ControllerConfig::law(const std::string& law_name) const {
  auto it = laws.find(law_name);
  return it == laws.end() ? kEmptyLaw : it->second;
}

ControllerConfig load_controller_config(const std::filesystem::path& yaml_file) {
  ControllerConfig cfg;
  cfg.file = yaml_file.string();
  const YAML::Node root = config::load_yaml_document(yaml_file);
  const YAML::Node section = root["controller"];
  if (!section) return cfg;
  if (!section.IsMap()) throw ConfigError(cfg.file, "controller", "expected a map");
  for (const auto& kv : section) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& value = kv.second;
    if (key == "name") {
      if (!value.IsScalar()) throw ConfigError(cfg.file, "controller.name", "expected a law name");
      cfg.name = value.as<std::string>();
      continue;
    }
    if (!value.IsMap()) throw ConfigError(cfg.file, "controller." + key, "expected a map of parameters");
    LawConfig law;
    for (const auto& field : value) {
      const std::string fname = field.first.as<std::string>();
      const std::string where = "controller." + key + "." + fname;
      const YAML::Node& v = field.second;
      auto as_number = [&](const YAML::Node& n) {
        try {
          return n.as<double>();
        } catch (const YAML::Exception&) {
          throw ConfigError(cfg.file, where, "expected a number, got '" + n.Scalar() + "'");
        }
      };
      if (v.IsSequence()) {
        std::vector<double> numbers;
        for (const auto& n : v) {
          if (!n.IsScalar()) throw ConfigError(cfg.file, where, "expected a list of numbers");
          numbers.push_back(as_number(n));
        }
        law.values[fname] = std::move(numbers);
      } else if (v.IsScalar()) {
        double d = 0.0;
        if (YAML::convert<double>::decode(v, d)) {
          law.values[fname] = {d};
        } else {
          law.strings[fname] = v.Scalar();
        }
      } else {
        throw ConfigError(cfg.file, where, "expected a number, a list of numbers or a word");
      }
    }
    cfg.laws[key] = std::move(law);
  }
  return cfg;
}

std::vector<double> read_numbers(const ControllerConfig& cfg, const std::string& law,
                                 const std::string& field, std::size_t n,
                                 const std::vector<double>& fallback) {
  const LawConfig& l = cfg.law(law);
  auto it = l.values.find(field);
  if (it == l.values.end()) return fallback;
  const auto& v = it->second;
  if (v.size() == 1 && n > 1) return std::vector<double>(n, v[0]);
  if (v.size() != n) {
    throw ConfigError(cfg.file, "controller." + law + "." + field,
                      "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
  }
  return v;
}

}  // namespace backdrive::controllers
