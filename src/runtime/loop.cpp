// Non-template parts of the real-time loop: exit reasons, option validation and
// the `loop:` section of a robot yaml.
#include "backdrive/config/error.hpp"

#include "config/yaml_section.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/loop_options.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <csignal>
#include <string>

namespace backdrive::runtime {

const char* to_string(ExitReason r) noexcept {
  switch (r) {
    case ExitReason::kCompleted: return "completed";
    case ExitReason::kStopRequested: return "stop_requested";
    case ExitReason::kSignal: return "signal";
    case ExitReason::kOverruns: return "overruns";
    case ExitReason::kSafeMode: return "safe_mode";
    case ExitReason::kDeviceError: return "device_error";
    case ExitReason::kDeviceDeactivated: return "device_deactivated";
  }
  return "unknown";
}

int exit_status(ExitReason r, int signal_number) noexcept {
  switch (r) {
    case ExitReason::kCompleted:
    case ExitReason::kStopRequested: return 0;
    case ExitReason::kSignal: return 128 + (signal_number > 0 ? signal_number : SIGINT);
    case ExitReason::kOverruns: return 3;
    case ExitReason::kDeviceError: return 4;
    case ExitReason::kDeviceDeactivated: return 5;
    case ExitReason::kSafeMode: return 6;
  }
  return 1;
}

std::int64_t LoopOptions::period_ns() const noexcept {
  return rate_hz > 0.0 ? std::llround(1e9 / rate_hz) : 1'000'000;
}

void LoopOptions::validate(const std::string& file) const {
  auto bad = [&](const char* field, const std::string& problem) {
    throw ConfigError(file, std::string("loop.") + field, problem);
  };
  if (!std::isfinite(rate_hz) || rate_hz < 1.0 || rate_hz > 20000.0)
    bad("rate_hz", "must be in [1, 20000] Hz, got " + std::to_string(rate_hz));
  if (!std::isfinite(duration_s) || duration_s < 0.0)
    bad("duration_s", "must be >= 0 s (0: until stopped), got " + std::to_string(duration_s));
  if (max_consecutive_overruns < 1)
    bad("max_consecutive_overruns", "must be >= 1, got " + std::to_string(max_consecutive_overruns));
  if (!std::isfinite(ramp_down_s) || ramp_down_s < 0.0 || ramp_down_s > 10.0)
    bad("ramp_down_s", "must be in [0, 10] s, got " + std::to_string(ramp_down_s));
  if (!std::isfinite(velocity_cutoff_hz) || velocity_cutoff_hz < 0.0 || velocity_cutoff_hz > rate_hz / 2.0)
    bad("velocity_cutoff_hz", "must be in [0, rate_hz/2] (0: no low-pass), got " + std::to_string(velocity_cutoff_hz));
  if (!std::isfinite(force_cutoff_hz) || force_cutoff_hz < 0.0 || force_cutoff_hz > rate_hz / 2.0)
    bad("force_cutoff_hz", "must be in [0, rate_hz/2] (0: no low-pass), got " + std::to_string(force_cutoff_hz));
  if (!std::isfinite(stats_period_s) || stats_period_s <= 0.0)
    bad("stats_period_s", "must be > 0 s, got " + std::to_string(stats_period_s));
  if (realtime.priority < 1 || realtime.priority > 99)
    bad("realtime.priority", "SCHED_FIFO priority must be in [1, 99], got " + std::to_string(realtime.priority));
  if (realtime.cpu < kNoAffinity || realtime.cpu >= 1024)
    bad("realtime.cpu", "must be a CPU number, -1 (the last CPU) or -2 (no pinning), got " +
                            std::to_string(realtime.cpu));
}

namespace {
template <class T>
T read_scalar(const YAML::Node& node, const std::string& file, const std::string& where) {
  if (!node.IsScalar()) throw ConfigError(file, where, "expected a single value");
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(file, where, "cannot read '" + node.Scalar() + "' as " +
                                       (std::is_same_v<T, bool> ? "true/false" : "a number"));
  }
}
}  // namespace

LoopOptions load_loop_options(const std::filesystem::path& yaml_file, LoopOptions o) {
  const std::string file = yaml_file.string();
  const YAML::Node root = config::load_yaml_document(yaml_file);
  const YAML::Node loop = root["loop"];
  if (!loop) return o;
  if (!loop.IsMap()) throw ConfigError(file, "loop", "expected a map");
  for (const auto& kv : loop) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = "loop." + key;
    const YAML::Node& v = kv.second;
    if (key == "rate_hz") o.rate_hz = read_scalar<double>(v, file, where);
    else if (key == "max_consecutive_overruns") o.max_consecutive_overruns = read_scalar<int>(v, file, where);
    else if (key == "ramp_down_s") o.ramp_down_s = read_scalar<double>(v, file, where);
    else if (key == "velocity_cutoff_hz") o.velocity_cutoff_hz = read_scalar<double>(v, file, where);
    else if (key == "force_cutoff_hz") o.force_cutoff_hz = read_scalar<double>(v, file, where);
    else if (key == "stats_period_s") o.stats_period_s = read_scalar<double>(v, file, where);
    else if (key == "realtime") {
      if (!v.IsMap()) throw ConfigError(file, where, "expected a map (enable, priority, cpu, lock_memory)");
      for (const auto& rk : v) {
        const std::string rkey = rk.first.as<std::string>();
        const std::string rwhere = where + "." + rkey;
        if (rkey == "enable") o.realtime.enable = read_scalar<bool>(rk.second, file, rwhere);
        else if (rkey == "priority") o.realtime.priority = read_scalar<int>(rk.second, file, rwhere);
        else if (rkey == "cpu") o.realtime.cpu = read_scalar<int>(rk.second, file, rwhere);
        else if (rkey == "lock_memory") o.realtime.lock_memory = read_scalar<bool>(rk.second, file, rwhere);
        else throw ConfigError(file, rwhere, "unknown key (known: enable, priority, cpu, lock_memory)");
      }
    } else {
      throw ConfigError(file, where,
                        "unknown key (known: rate_hz, max_consecutive_overruns, ramp_down_s, "
                        "velocity_cutoff_hz, force_cutoff_hz, stats_period_s, realtime)");
    }
  }
  o.validate(file);
  return o;
}

}  // namespace backdrive::runtime
