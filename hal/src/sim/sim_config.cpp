#include "backdrive/hal/sim/sim_config.hpp"

#include "config/yaml_section.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <set>

namespace backdrive::hal::sim {

namespace {

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw ConfigError(file_, where, problem);
  }

  double number(const YAML::Node& n, const std::string& where) const {
    if (!n.IsScalar()) fail(where, "expected a number");
    double d = 0.0;
    if (!YAML::convert<double>::decode(n, d) || std::isnan(d)) {
      fail(where, "expected a number, got '" + n.Scalar() + "'");
    }
    return d;
  }
  double number_in(const YAML::Node& n, const std::string& where, double lo, double hi, bool lo_open = false) const {
    const double d = number(n, where);
    if ((lo_open ? !(d > lo) : !(d >= lo)) || !(d <= hi)) {
      fail(where, "expected a number " + std::string(lo_open ? "> " : ">= ") + fmt(lo) +
                      (std::isinf(hi) ? std::string() : " and <= " + fmt(hi)) + ", got " + n.Scalar());
    }
    return d;
  }
  int integer_in(const YAML::Node& n, const std::string& where, long long lo, long long hi) const {
    if (!n.IsScalar()) fail(where, "expected an integer");
    long long v = 0;
    if (!YAML::convert<long long>::decode(n, v)) fail(where, "expected an integer, got '" + n.Scalar() + "'");
    if (v < lo || v > hi) {
      fail(where, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + n.Scalar());
    }
    return static_cast<int>(v);
  }
  bool boolean(const YAML::Node& n, const std::string& where) const {
    bool b = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b)) fail(where, "expected true or false");
    return b;
  }
  std::string word(const YAML::Node& n, const std::string& where) const {
    if (!n.IsScalar()) fail(where, "expected a word");
    return n.Scalar();
  }
  /// A scalar or a list of numbers, each >= lo.
  std::vector<double> numbers(const YAML::Node& n, const std::string& where, double lo = -HUGE_VAL) const {
    std::vector<double> out;
    if (n.IsScalar()) {
      out.push_back(number(n, where));
    } else if (n.IsSequence()) {
      if (n.size() == 0) fail(where, "expected a non-empty list of numbers");
      for (std::size_t i = 0; i < n.size(); ++i) {
        if (!n[i].IsScalar()) fail(where, "expected a list of numbers");
        out.push_back(number(n[i], where + "[" + std::to_string(i) + "]"));
      }
    } else {
      fail(where, "expected a number or a list of numbers");
    }
    for (double d : out) {
      if (!(d >= lo)) fail(where, "expected numbers >= " + fmt(lo));
    }
    return out;
  }
  void require_map(const YAML::Node& n, const std::string& where) const {
    if (!n.IsMap()) fail(where, "expected a map");
  }
  /// Calls f(key, value) for each entry; unknown keys are refused.
  void each(const YAML::Node& map, const std::string& where, const std::set<std::string>& known,
            const std::function<void(const std::string&, const YAML::Node&, const std::string&)>& f) const {
    require_map(map, where);
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      const std::string at = where + "." + key;
      if (!known.empty() && known.count(key) == 0) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        fail(at, "unknown key (known: " + list + ")");
      }
      f(key, kv.second, at);
    }
  }

  static std::string fmt(double d) {
    std::string s = std::to_string(d);
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }

 private:
  std::string file_;
};

void parse_environment(const Parser& p, const YAML::Node& n, EnvironmentConfig& env) {
  const std::string where = "sim.environment";
  p.require_map(n, where);
  if (n["type"]) env.type = p.word(n["type"], where + ".type");
  bool known_type = false;
  for (const auto& t : environment_type_names()) known_type = known_type || t == env.type;
  if (!known_type) {
    std::string list;
    for (const auto& t : environment_type_names()) list += (list.empty() ? "" : ", ") + t;
    p.fail(where + ".type", "unknown environment '" + env.type + "' (known: " + list + ")");
  }
  p.each(n, where, {}, [&](const std::string& key, const YAML::Node& v, const std::string& at) {
    if (key == "type") return;
    if (key == "waypoints") {
      if (!v.IsSequence() || v.size() == 0) p.fail(at, "expected a list of [t, x, ...] rows");
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string row = at + "[" + std::to_string(i) + "]";
        if (!v[i].IsSequence()) p.fail(row, "expected a list [t, x, ...]");
        env.waypoints.push_back(p.numbers(v[i], row));
      }
      return;
    }
    if (v.IsMap()) {
      p.each(v, at, {}, [&](const std::string& k2, const YAML::Node& v2, const std::string& at2) {
        env.values[key + "." + k2] = p.numbers(v2, at2);
      });
      return;
    }
    env.values[key] = p.numbers(v, at);
  });
}

FaultEvent parse_fault(const Parser& p, const YAML::Node& n, const std::string& where) {
  FaultEvent e;
  bool has_kind = false, has_start = false, has_end = false;
  p.each(n, where, {"kind", "t_start", "t_end", "duration", "joint", "axis", "value"},
         [&](const std::string& key, const YAML::Node& v, const std::string& at) {
           if (key == "kind") {
             const auto k = parse_fault_kind(p.word(v, at));
             if (!k) p.fail(at, "unknown fault kind '" + v.Scalar() + "' (known: " + fault_kind_names() + ")");
             e.kind = *k;
             has_kind = true;
           } else if (key == "t_start") {
             e.t_start = p.number_in(v, at, 0.0, HUGE_VAL);
             has_start = true;
           } else if (key == "t_end") {
             e.t_end = p.number_in(v, at, 0.0, HUGE_VAL);
             has_end = true;
           } else if (key == "duration") {
             e.t_end = p.number_in(v, at, 0.0, HUGE_VAL);  // resolved below
             has_end = true;
           } else if (key == "joint" || key == "axis") {
             e.joint = p.integer_in(v, at, -1, 63);
           } else if (key == "value") {
             e.value = p.number(v, at);
           }
         });
  if (!has_kind) p.fail(where + ".kind", "missing (known: " + fault_kind_names() + ")");
  if (!has_start) p.fail(where + ".t_start", "missing (seconds since start)");
  if (n["duration"]) {
    if (n["t_end"]) p.fail(where + ".duration", "give either t_end or duration, not both");
    e.t_end = e.t_start + e.t_end;
  }
  if (has_end && e.t_end < e.t_start) p.fail(where + ".t_end", "expected t_end >= t_start");
  if (!has_end) e.t_end = e.t_start;  // one tick
  if ((e.kind == FaultKind::kEncoderStuck || e.kind == FaultKind::kForceSpike) && !n["value"]) {
    p.fail(where + ".value", std::string("required for ") + fault_kind_name(e.kind));
  }
  return e;
}

SimConfig parse_root(const YAML::Node& root, const std::string& file) {
  SimConfig cfg;
  cfg.file = file;
  const Parser p(file);
  if (!root || root.IsNull()) return cfg;
  if (!root.IsMap()) p.fail("(document)", "expected a map of sections");
  const YAML::Node s = root["sim"];
  if (!s || s.IsNull()) return cfg;
  cfg.present = true;
  const double inf = HUGE_VAL;
  p.each(s, "sim",
         {"seed", "internal_rate_hz", "current_loop_time_constant_s", "latency_ticks", "measurement_delay_ticks",
          "initial_joint_position", "initial_handle_position", "plant", "encoder", "ft_sensor", "environment",
          "faults"},
         [&](const std::string& key, const YAML::Node& v, const std::string& at) {
           if (key == "seed") {
             if (!v.IsScalar()) p.fail(at, "expected a non-negative integer");
             std::uint64_t seed = 0;
             if (!YAML::convert<std::uint64_t>::decode(v, seed) || (!v.Scalar().empty() && v.Scalar()[0] == '-')) {
               p.fail(at, "expected a non-negative integer, got '" + v.Scalar() + "'");
             }
             cfg.seed = seed;
           } else if (key == "internal_rate_hz") {
             cfg.internal_rate_hz = p.number_in(v, at, 10000.0, 1e7);
           } else if (key == "current_loop_time_constant_s") {
             cfg.current_loop_time_constant_s = p.number_in(v, at, 0.0, 1.0);
           } else if (key == "latency_ticks") {
             cfg.latency_ticks = p.integer_in(v, at, 0, 32);
           } else if (key == "measurement_delay_ticks") {
             cfg.measurement_delay_ticks = p.integer_in(v, at, 0, 32);
           } else if (key == "initial_joint_position") {
             cfg.initial_joint_position = p.numbers(v, at);
           } else if (key == "initial_handle_position") {
             cfg.initial_handle_position = p.numbers(v, at);
           } else if (key == "plant") {
             p.each(v, at,
                    {"mass_scale", "gravity_scale", "friction_scale", "coulomb_velocity_scale", "extra_viscous",
                     "extra_coulomb", "tau_max", "joint_stop_stiffness", "joint_stop_damping"},
                    [&](const std::string& k, const YAML::Node& w, const std::string& a) {
                      if (k == "mass_scale") cfg.plant.mass_scale = p.number_in(w, a, 0.0, inf, true);
                      if (k == "gravity_scale") cfg.plant.gravity_scale = p.number_in(w, a, 0.0, inf);
                      if (k == "friction_scale") cfg.plant.friction_scale = p.number_in(w, a, 0.0, inf);
                      if (k == "coulomb_velocity_scale") {
                        cfg.plant.coulomb_velocity_scale = p.number_in(w, a, 0.0, inf, true);
                      }
                      if (k == "extra_viscous") cfg.plant.extra_viscous = p.numbers(w, a, 0.0);
                      if (k == "extra_coulomb") cfg.plant.extra_coulomb = p.numbers(w, a, 0.0);
                      if (k == "tau_max") cfg.plant.tau_max = p.numbers(w, a, 0.0);
                      if (k == "joint_stop_stiffness") cfg.plant.joint_stop_stiffness = p.numbers(w, a, 0.0);
                      if (k == "joint_stop_damping") cfg.plant.joint_stop_damping = p.numbers(w, a, 0.0);
                    });
           } else if (key == "encoder") {
             p.each(v, at, {"counts_per_rev", "counts_per_metre", "measure_velocity", "velocity_noise_std"},
                    [&](const std::string& k, const YAML::Node& w, const std::string& a) {
                      if (k == "counts_per_rev") cfg.encoder.counts_per_rev = p.numbers(w, a, 0.0);
                      if (k == "counts_per_metre") cfg.encoder.counts_per_metre = p.numbers(w, a, 0.0);
                      if (k == "measure_velocity") cfg.encoder.measure_velocity = p.boolean(w, a);
                      if (k == "velocity_noise_std") cfg.encoder.velocity_noise_std = p.numbers(w, a, 0.0);
                    });
           } else if (key == "ft_sensor") {
             p.each(v, at, {"enabled", "noise_std_N", "bias_N", "bandwidth_hz", "saturation_N", "yaw_deg"},
                    [&](const std::string& k, const YAML::Node& w, const std::string& a) {
                      if (k == "enabled") cfg.ft_sensor.enabled = p.boolean(w, a);
                      if (k == "noise_std_N") cfg.ft_sensor.noise_std_N = p.number_in(w, a, 0.0, inf);
                      if (k == "bias_N") cfg.ft_sensor.bias_N = p.numbers(w, a);
                      if (k == "bandwidth_hz") cfg.ft_sensor.bandwidth_hz = p.number_in(w, a, 0.0, inf);
                      if (k == "saturation_N") cfg.ft_sensor.saturation_N = p.number_in(w, a, 0.0, inf, true);
                      if (k == "yaw_deg") cfg.ft_sensor.yaw_deg = p.number(w, a);
                    });
           } else if (key == "environment") {
             parse_environment(p, v, cfg.environment);
           } else if (key == "faults") {
             if (v.IsNull()) return;
             if (!v.IsSequence()) p.fail(at, "expected a list of {kind, t_start, t_end, joint, value}");
             for (std::size_t i = 0; i < v.size(); ++i) {
               cfg.faults.push_back(parse_fault(p, v[i], at + "[" + std::to_string(i) + "]"));
             }
           }
         });
  if (!cfg.initial_joint_position.empty() && !cfg.initial_handle_position.empty()) {
    p.fail("sim.initial_handle_position", "give either initial_joint_position or initial_handle_position, not both");
  }
  return cfg;
}

}  // namespace

std::vector<std::string> environment_type_names() {
  return {"none", "wall", "passive_arm", "patient", "scripted_hand"};
}

SimConfig parse_sim_config(const std::string& yaml_text, const std::string& label) {
  const YAML::Node root = config::parse_yaml_document(yaml_text, label);
  try {
    return parse_root(root, label);
  } catch (const YAML::Exception& e) {
    throw ConfigError(label, "sim", "malformed: " + e.msg);
  }
}

SimConfig load_sim_config(const std::filesystem::path& yaml_file) {
  const std::string file = yaml_file.string();
  const YAML::Node root = config::load_yaml_document(yaml_file);
  try {
    return parse_root(root, file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "sim", "malformed: " + e.msg);
  }
}

}  // namespace backdrive::hal::sim
