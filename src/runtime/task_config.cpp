// The `task:` section of a robot yaml.
#include "backdrive/config/error.hpp"

#include "config/yaml_section.hpp"
#include "backdrive/runtime/clock_task.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

namespace backdrive::runtime {

std::vector<std::string> task_names() { return {"clock", "hold"}; }

void TaskConfig::validate() const {
  bool known = false;
  std::string list;
  for (const auto& n : task_names()) {
    known = known || n == name;
    list += (list.empty() ? "" : ", ") + n;
  }
  if (!known) throw ConfigError(file, "task.name", "unknown task '" + name + "' (known: " + list + ")");
  if (!std::isfinite(radius_m) || radius_m < 0.0 || radius_m > 1.0)
    throw ConfigError(file, "task.clock.radius", "must be in [0, 1] m, got " + std::to_string(radius_m));
  if (targets < 1 || targets > 64)
    throw ConfigError(file, "task.clock.targets", "must be in [1, 64], got " + std::to_string(targets));
  if (!std::isfinite(move_time_s) || move_time_s < 0.05 || move_time_s > 60.0)
    throw ConfigError(file, "task.clock.move_time_s", "must be in [0.05, 60] s, got " + std::to_string(move_time_s));
  if (!std::isfinite(dwell_time_s) || dwell_time_s < 0.0 || dwell_time_s > 60.0)
    throw ConfigError(file, "task.clock.dwell_time_s", "must be in [0, 60] s, got " + std::to_string(dwell_time_s));
  for (double c : centre) {
    if (!std::isfinite(c)) throw ConfigError(file, "task.clock.centre", "must be finite numbers");
  }
}

TaskConfig load_task_config(const std::filesystem::path& yaml_file) {
  TaskConfig cfg;
  cfg.file = yaml_file.string();
  const YAML::Node root = config::load_yaml_document(yaml_file);
  const YAML::Node task = root["task"];
  if (!task) return cfg;
  if (!task.IsMap()) throw ConfigError(cfg.file, "task", "expected a map");
  auto number = [&](const YAML::Node& n, const std::string& where) {
    try {
      if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "not a scalar");
      return n.as<double>();
    } catch (const YAML::Exception&) {
      throw ConfigError(cfg.file, where, "expected a number");
    }
  };
  for (const auto& kv : task) {
    const std::string key = kv.first.as<std::string>();
    if (key == "name") {
      if (!kv.second.IsScalar()) throw ConfigError(cfg.file, "task.name", "expected a task name");
      cfg.name = kv.second.as<std::string>();
    } else if (key == "clock") {
      if (!kv.second.IsMap()) throw ConfigError(cfg.file, "task.clock", "expected a map");
      for (const auto& f : kv.second) {
        const std::string fk = f.first.as<std::string>();
        const std::string where = "task.clock." + fk;
        if (fk == "centre" || fk == "center") {
          if (!f.second.IsSequence()) throw ConfigError(cfg.file, where, "expected a list of numbers (m, world frame)");
          cfg.centre.clear();
          for (const auto& n : f.second) cfg.centre.push_back(number(n, where));
        } else if (fk == "radius") {
          cfg.radius_m = number(f.second, where);
        } else if (fk == "targets") {
          const double t = number(f.second, where);
          if (t != std::floor(t)) throw ConfigError(cfg.file, where, "expected a whole number");
          cfg.targets = static_cast<int>(t);
        } else if (fk == "move_time_s") {
          cfg.move_time_s = number(f.second, where);
        } else if (fk == "dwell_time_s") {
          cfg.dwell_time_s = number(f.second, where);
        } else {
          throw ConfigError(cfg.file, where, "unknown key (known: centre, radius, targets, move_time_s, dwell_time_s)");
        }
      }
    } else {
      throw ConfigError(cfg.file, "task." + key, "unknown key (known: name, clock)");
    }
  }
  cfg.validate();
  return cfg;
}

}  // namespace backdrive::runtime
