// Non-template parts of the real-time loop: exit reasons, option validation and
// the `loop:` section of a robot yaml.
#include "backdrive/config/error.hpp"

#include "backdrive/config/yaml_section.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/loop_options.hpp"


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
  using config::number_text;
  if (!std::isfinite(rate_hz) || rate_hz < 1.0 || rate_hz > 20000.0)
    bad("rate_hz", "must be in [1, 20000] Hz, got " + number_text(rate_hz));
  if (!std::isfinite(duration_s) || duration_s < 0.0)
    bad("duration_s", "must be >= 0 s (0: until stopped), got " + number_text(duration_s));
  if (max_consecutive_overruns < 1)
    bad("max_consecutive_overruns", "must be >= 1, got " + std::to_string(max_consecutive_overruns));
  if (!std::isfinite(ramp_down_s) || ramp_down_s < 0.0 || ramp_down_s > 10.0)
    bad("ramp_down_s", "must be in [0, 10] s, got " + number_text(ramp_down_s));
  if (!std::isfinite(velocity_cutoff_hz) || velocity_cutoff_hz < 0.0 || velocity_cutoff_hz > rate_hz / 2.0)
    bad("velocity_cutoff_hz", "must be in [0, rate_hz/2] (0: no low-pass), got " + number_text(velocity_cutoff_hz));
  if (!std::isfinite(force_cutoff_hz) || force_cutoff_hz < 0.0 || force_cutoff_hz > rate_hz / 2.0)
    bad("force_cutoff_hz", "must be in [0, rate_hz/2] (0: no low-pass), got " + number_text(force_cutoff_hz));
  if (!std::isfinite(stats_period_s) || stats_period_s <= 0.0)
    bad("stats_period_s", "must be > 0 s, got " + number_text(stats_period_s));
  if (realtime.priority < 1 || realtime.priority > 99)
    bad("realtime.priority", "SCHED_FIFO priority must be in [1, 99], got " + std::to_string(realtime.priority));
  if (realtime.cpu < kNoAffinity || realtime.cpu >= 1024)
    bad("realtime.cpu", "must be a CPU number, -1 (the last CPU) or -2 (no pinning), got " +
                            std::to_string(realtime.cpu));
}

LoopOptions load_loop_options(const std::filesystem::path& yaml_file, LoopOptions o) {
  const std::string file = yaml_file.string();
  const config::YamlSection root = config::load_yaml_file(yaml_file);
  if (!root.has("loop")) return o;
  const config::YamlSection loop = root.section("loop");
  loop.allow_only({"rate_hz", "max_consecutive_overruns", "ramp_down_s", "velocity_cutoff_hz", "force_cutoff_hz",
                   "stats_period_s", "realtime"});
  // Ranges are checked once, by validate() below (which prints them).
  constexpr double kAny = 1e300;
  o.rate_hz = loop.number_or("rate_hz", o.rate_hz, -kAny, kAny);
  o.max_consecutive_overruns =
      static_cast<int>(loop.integer_or("max_consecutive_overruns", o.max_consecutive_overruns, -1000000, 1000000));
  o.ramp_down_s = loop.number_or("ramp_down_s", o.ramp_down_s, -kAny, kAny);
  o.velocity_cutoff_hz = loop.number_or("velocity_cutoff_hz", o.velocity_cutoff_hz, -kAny, kAny);
  o.force_cutoff_hz = loop.number_or("force_cutoff_hz", o.force_cutoff_hz, -kAny, kAny);
  o.stats_period_s = loop.number_or("stats_period_s", o.stats_period_s, -kAny, kAny);
  if (loop.has("realtime")) {
    const config::YamlSection rt = loop.section("realtime");
    rt.allow_only({"enable", "priority", "cpu", "lock_memory", "cpu_dma_latency_us"});
    o.realtime.enable = rt.boolean_or("enable", o.realtime.enable);
    o.realtime.priority = static_cast<int>(rt.integer_or("priority", o.realtime.priority, -1000000, 1000000));
    o.realtime.cpu = static_cast<int>(rt.integer_or("cpu", o.realtime.cpu, -1000000, 1000000));
    o.realtime.lock_memory = rt.boolean_or("lock_memory", o.realtime.lock_memory);
    o.realtime.cpu_dma_latency_us =
        static_cast<int>(rt.integer_or("cpu_dma_latency_us", o.realtime.cpu_dma_latency_us, -1, 1000000));
  }
  o.validate(file);
  return o;
}

}  // namespace backdrive::runtime
