#include "backdrive/controllers/controller_config.hpp"

#include "backdrive/controllers/laws.hpp"

namespace backdrive::controllers {

config::YamlSection ControllerConfig::law(const std::string& law_name) const {
  const config::YamlSection s(file, section, "controller");
  return s.section_or_empty(law_name);
}

void ControllerConfig::set(const std::string& law_name, const std::string& field, const std::string& yaml_value) {
  // A deep copy that only this config holds. reset() rebinds the handle;
  // `section = copy` would assign into the node the other copies share.
  YAML::Node own = section.IsMap() ? YAML::Clone(section) : YAML::Node(YAML::NodeType::Map);
  config::set_value(own, law_name + "." + field, yaml_value, file);
  section.reset(own);
}

void ControllerConfig::set(const std::string& law_name, const std::string& field, double value) {
  set(law_name, field, config::number_text(value));
}

ControllerConfig read_controller_config(const config::YamlSection& root) {
  ControllerConfig cfg;
  cfg.file = root.file();
  const config::YamlSection s = root.section_or_empty("controller");
  std::vector<std::string> allowed = {"name", "passivity", "admittance", "safety"};
  for (const auto& n : law_names()) allowed.push_back(n);
  s.allow_only(allowed);
  std::vector<std::string> laws = law_names();
  cfg.name = s.choice_or("name", cfg.name, laws);
  for (const auto& key : s.keys()) {
    if (key != "name") s.section(key);  // every other entry is a map of parameters
  }
  cfg.section = YAML::Clone(s.node());
  return cfg;
}

ControllerConfig load_controller_config(const std::filesystem::path& yaml_file) {
  return read_controller_config(config::load_yaml_file(yaml_file));
}

}  // namespace backdrive::controllers
