// backdrive-run: the 1 kHz control executable.
//
//   backdrive-run --config robots/manus.yaml [--hal sim|socketcan [--can-interface IFACE]] [--controller NAME]
//                 [--task NAME] [--duration S] [--fast] [--seed N] [--log FILE]
//                 [--lcm-url URL] [--channel-prefix P] [--json]
//                 [--accept-commands [--command-url URL]]
//   backdrive-run --task therapy --patient FILE [--games N] [--report FILE.png|.svg] ...
//
// Without options: the demo. The simulated MIT-MANUS under Cartesian simple
// impedance control (000 eq. 3) follows the clock task's minimum-jerk reference
// while the simulated patient of the yaml's sim: section reaches for the same
// targets; the safety supervisor (controller.safety) is the loop's safety stage.
// The stages come from runtime::make_stages (runtime/system.hpp), the same
// wiring a lab's own program uses. Everything is loaded and checked before the loop starts: a bad
// config is refused with exit status 2 and a message naming file and element,
// before any torque is written. Exit status otherwise says how the run ended
// (docs/runtime.md): 0 completed, 3 overruns, 4 device error, 5 device
// deactivated, 6 safe mode, 128+N signal N (130 SIGINT, 143 SIGTERM).
//
// --task therapy runs one therapy session (docs/therapy.md): the clock game under
// the channel law (task.therapy.law) and the progressive algorithm, starting
// from the patient record's t_m and k (a new record is created when FILE does
// not exist). After every game the record is rewritten atomically (a crash
// loses at most the game in progress); at the end the session's report (PNG or
// SVG) and its CSV are written beside the record (or at --report). The run ends
// when the games are done (or at --duration, if given).
//
// Commands: by default nothing on the bus reaches the loop. --accept-commands
// opens PREFIX + BD_COMMAND (telemetry/commands.hpp, docs/telemetry.md) for
// pause, resume and stop, and prints the session token every command must
// carry; a stop is the supervisor's safe mode. Every command and every refused
// message is a BD_EVENT "command" in the log.

#include <Eigen/Geometry>  // cross() in hal/sim/environment.hpp for 3-axis robots

#include "backdrive/config/error.hpp"
#include "backdrive/controllers/laws.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/hal/canopen/canopen_device.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/hal/socketcan/socketcan_bus.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/patient_record.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/telemetry/commands.hpp"
#include "backdrive/telemetry/publisher.hpp"
#include "text_file.hpp"
#include "therapy_report.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <variant>

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

/// The laws that read the measured interaction force (ControlInput::force_world or force_world_raw):
/// force-feedback impedance and the natural admittance controller. The others run without an F/T sensor.
bool law_uses_force(const std::string& law) { return law == "force-feedback" || law == "nac"; }

constexpr const char* kVersion = "0.1.0";

struct CliOptions {
  std::string config;
  bool config_given = false;
  std::string hal = "sim";
  std::string can_interface;
  std::string controller;
  std::string task;
  double duration_s = 30.0;
  bool fast = false;
  std::optional<std::uint64_t> seed;
  std::string log;
  std::optional<std::string> lcm_url;
  std::optional<std::string> channel_prefix;
  bool json = false;
  bool no_realtime = false;
  bool duration_given = false;
  std::string patient;
  std::optional<int> games;
  std::string report;
  bool accept_commands = false;
  std::optional<std::string> command_url;
  std::string command_token_file;
};

/// The default config: robots/manus.yaml here, in the source tree, or installed.
fs::path default_config() {
  const fs::path rel = "robots/manus.yaml";
  for (const fs::path& p : {rel, fs::path(BACKDRIVE_SOURCE_DIR) / rel,
                            fs::path(BACKDRIVE_INSTALL_ROBOTS_DIR) / "manus.yaml"}) {
    if (fs::exists(p)) return p;
  }
  return rel;
}

double us(std::int64_t ns) { return 1e-3 * static_cast<double>(ns); }

json histogram_json(const backdrive::runtime::DurationHistogram& h) {
  return json{{"max", us(h.max_ns())}, {"p999", us(h.quantile_ns(0.999))}, {"p99", us(h.quantile_ns(0.99))},
              {"p50", us(h.quantile_ns(0.5))}, {"mean", 1e-3 * h.mean_ns()}, {"count", h.count()}};
}

json fault_names(std::uint32_t bits) {
  json names = json::array();
  for (const auto& f : backdrive::kFaultTable) {
    if ((bits & f.bit) != 0U) names.push_back(f.name);
  }
  return names;
}

/// Everything loaded and checked before any device is touched.
struct Setup {
  fs::path config;
  backdrive::runtime::RobotFile file;
  backdrive::hal::canopen::CanHalConfig can;  // --hal socketcan
  std::string controller_name;
  // --task therapy
  fs::path patient;
  backdrive::runtime::PatientRecord record;
  fs::path report;
};

/// The therapy session's bookkeeping around the loop: the session entry in the
/// record, every game's entry written as it ends (a thread that drains the task's
/// ring, off the real-time thread), the loop stopped when the games are done.
template <int Dof, int TaskDim>
class TherapySession {
 public:
  using Task = backdrive::runtime::TherapyTask<Dof, TaskDim>;
  TherapySession(Setup& s, Task& task, const std::string& log) : s_(s), task_(task) {
    using namespace backdrive::runtime;
    SessionEntry e;
    e.index = static_cast<int>(s_.record.sessions.size()) + 1;
    e.started_utc = utc_timestamp(std::chrono::system_clock::now());
    e.log_file = log;
    s_.record.sessions.push_back(e);
    save_patient_record(s_.patient, s_.record);  // the session is on record before the first torque
  }
  int index() const { return s_.record.sessions.back().index; }

  /// Runs `run` (the loop) while a thread writes each game and stops the loop at the end.
  template <class Run, class Stop>
  auto run(Run&& run_loop, Stop&& stop) {
    std::atomic<bool> over{false};
    std::string error;
    std::thread writer([&] {
      try {
        while (!over.load()) {
          drain();
          if (task_.done()) stop();
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      } catch (const std::exception& ex) {
        error = ex.what();
        stop();
      }
    });
    auto result = run_loop();
    over.store(true);
    writer.join();
    if (!error.empty()) throw std::runtime_error("the patient record could not be written: " + error);
    drain();
    auto& session = s_.record.sessions.back();
    session.ended_utc = backdrive::runtime::utc_timestamp(std::chrono::system_clock::now());
    session.complete = static_cast<int>(session.games.size()) >= task_.spec().games;
    backdrive::runtime::save_patient_record(s_.patient, s_.record);
    return result;
  }

 private:
  void drain() {
    backdrive::runtime::GameReport g;
    bool any = false;
    while (task_.games().try_pop(g)) {
      const auto& r = g.result;
      backdrive::runtime::GameEntry e;
      e.game = r.game;
      e.time_s = g.time_s;
      e.t_m_s = r.t_m_before;
      e.k_N_per_m = r.k_before;
      e.t_m_after_s = r.t_m_after;
      e.k_after_N_per_m = r.k_after;
      e.moves = r.moves;
      e.speed_score = r.mean_speed;
      e.deviation_score = r.mean_deviation;
      e.speed_level = r.speed_level;
      e.deviation_level = r.deviation_level;
      e.updated = r.updated;
      e.initiation = r.initiated;
      e.moving = r.moving_to_target;
      e.aiming = r.aiming;
      e.reaching = r.reaching;
      s_.record.sessions.back().games.push_back(e);
      s_.record.t_m_s = r.t_m_after;  // the next session starts where this game left it
      s_.record.k_N_per_m = r.k_after;
      any = true;
    }
    if (any) backdrive::runtime::save_patient_record(s_.patient, s_.record);
  }

  Setup& s_;
  Task& task_;
};

template <backdrive::RobotModel M, class DeviceT>
int run_on(const M& model, Setup& s, const CliOptions& cli, DeviceT& device_ref, std::int64_t wall0) {
  using namespace backdrive;
  DeviceT* device = &device_ref;
  auto stages = runtime::make_stages(model, s.file, s.controller_name, device->command_latency_ticks());
  runtime::ControlLoop<M> loop(model, s.file.loop);
  stages.attach(loop);  // the task stage and the safety supervisor (controller.safety)
  const auto& sim = s.file.sim;
  const auto& lo = s.file.loop;
  auto& tel = s.file.telemetry;

  json options = {
      {"robot", s.file.info.name},
      {"robot_type", s.file.info.type},
      {"config", s.config.string()},
      {"hal", cli.hal},
      {"controller", s.controller_name},
      {"task", s.file.task.name},
      {"duration_s", lo.duration_s},
      {"clock", lo.clock == runtime::ClockMode::kFast ? "fast" : "real_time"},
      {"seed", sim.seed},
      {"rate_hz", lo.rate_hz},
      {"max_consecutive_overruns", lo.max_consecutive_overruns},
      {"ramp_down_s", lo.ramp_down_s},
      {"velocity_filter", {{"kind", "backward difference + first-order low-pass"}, {"cutoff_hz", lo.velocity_cutoff_hz}}},
      {"force_filter", {{"kind", "first-order low-pass"}, {"cutoff_hz", lo.force_cutoff_hz}}},
      {"command_latency_ticks", device->command_latency_ticks()},
      {"channel_prefix", tel.channel_prefix},
      {"lcm_url", tel.publish_to_bus ? (tel.lcm_url ? *tel.lcm_url : "(LCM default)") : "(none)"},
  };  // (the log's own file name is left out: the same run logged under two names gives identical files)
  // A URL given on the command line or in the yaml must work (else exit 2); LCM's
  // default bus may be unavailable (no multicast route): then one warning line
  // and telemetry goes to the log only.
  std::unique_ptr<telemetry::Publisher> publisher_ptr;
  try {
    publisher_ptr = std::make_unique<telemetry::Publisher>(tel);
  } catch (const std::runtime_error& e) {
    if (tel.lcm_url || !tel.publish_to_bus) throw;
    std::fprintf(stderr, "backdrive-run: warning: %s; no LCM bus, telemetry goes to --log only\n", e.what());
    tel.publish_to_bus = false;
    publisher_ptr = std::make_unique<telemetry::Publisher>(tel);
    options["lcm_url"] = "(none: LCM default unavailable)";
  }
  telemetry::Publisher& publisher = *publisher_ptr;
  telemetry::ConfigMessage cm;
  cm.utime = lo.clock == runtime::ClockMode::kFast ? 0 : (runtime::monotonic_ns() + runtime::realtime_offset_ns()) / 1000;
  cm.version = kVersion;
  cm.config_file = s.config.string();
  cm.config_text = tools::read_text_file(s.config);
  cm.options_json = options.dump();
  const fs::path yaml_dir = fs::absolute(s.config).parent_path();
  for (const fs::path& f : s.file.info.files) {
    cm.file_names.push_back(fs::absolute(f).lexically_relative(yaml_dir).generic_string());
    cm.file_texts.push_back(tools::read_text_file(f));
  }
  publisher.publish_config(cm);
  publisher.start();
  // No bus and no log (telemetry.publish: false without --log, as fig5's sessions
  // run): the tick has nowhere to send, so its telemetry stage stays off rather
  // than filling a ring nobody reads (the records cost a 1.3 kB copy per tick).
  if (publisher.has_sink()) loop.set_telemetry(&publisher.ring());
  // The command channel, only when asked for (--accept-commands).
  std::unique_ptr<telemetry::CommandListener> commands;
  if (cli.accept_commands) {
    telemetry::CommandListenerOptions co;
    co.lcm_url = cli.command_url ? cli.command_url : tel.lcm_url;
    co.channel_prefix = tel.channel_prefix;
    co.policy.token = cli.command_token_file.empty() ? telemetry::make_command_token()
                                                     : telemetry::read_command_token_file(cli.command_token_file);
    commands = std::make_unique<telemetry::CommandListener>(co);
    loop.set_commands(&commands->accepted(), &commands->rejected());
    std::printf("backdrive-run: taking pause, resume and stop on %s (%s); session token %s\n",
                commands->channel().c_str(), co.lcm_url ? co.lcm_url->c_str() : "LCM default", commands->token().c_str());
    std::fflush(stdout);
  }

  if (!cli.json) {
    char duration[32];
    if (lo.duration_s > 0) {
      std::snprintf(duration, sizeof(duration), "%g s", lo.duration_s);
    } else {
      std::snprintf(duration, sizeof(duration), "%s", s.file.task.name == "therapy" ? "until the games are done" : "until Ctrl-C");
    }
    std::printf("backdrive-run: %s (%s), controller %s, task %s, %s clock, %s\n", s.file.info.name.c_str(),
                s.file.info.type.c_str(), s.controller_name.c_str(), s.file.task.name.c_str(),
                lo.clock == runtime::ClockMode::kFast ? "fast" : "real-time", duration);
    std::fflush(stdout);
  }

  std::optional<TherapySession<M::kDof, M::kTaskDim>> therapy;
  auto* therapy_task = dynamic_cast<runtime::TherapyTask<M::kDof, M::kTaskDim>*>(stages.task.get());
  if (therapy_task != nullptr) {
    therapy_task->set_start(s.record.t_m_s, s.record.k_N_per_m);
    therapy.emplace(s, *therapy_task, cli.log);
    if (!cli.json) {
      std::printf("therapy: patient %s, session %d, %d games, starting at t_m %.3f s, k %.1f N/m (record %s)\n",
                  s.record.patient_id.c_str(), therapy->index(), s.file.task.therapy.games, s.record.t_m_s,
                  s.record.k_N_per_m, s.patient.string().c_str());
      std::fflush(stdout);
    }
  }
  const runtime::LoopResult result =
      therapy ? therapy->run([&] { return loop.run(*device, *stages.law); }, [&] { loop.request_stop(); })
              : loop.run(*device, *stages.law);
  if (commands) commands->stop();
  publisher.stop();
  const double wall_s = static_cast<double>(runtime::monotonic_ns() - wall0) * 1e-9;
  const std::string device_text = device->status_text();
  if (!device_text.empty()) std::fprintf(stderr, "backdrive-run: device (--hal %s): %s\n", cli.hal.c_str(), device_text.c_str());

  const auto& st = loop.statistics();
  const bool fast = lo.clock == runtime::ClockMode::kFast;
  json out = {
      {"ticks", st.ticks},
      {"missed_ticks", st.missed_ticks},
      {"max_missed_in_a_row", st.max_missed_in_a_row},
      {"scheduled_slots", st.ticks + st.missed_ticks},
      {"overruns", st.overruns},
      {"max_consecutive_overruns", st.max_consecutive_overruns},
      {"wakeup_latency_us", histogram_json(st.wakeup_latency)},
      {"compute_us", histogram_json(st.compute)},
      {"period_us", {{"min", us(st.period.min_ns())}, {"max", us(st.period.max_ns())}, {"mean", 1e-3 * st.period.mean_ns()}}},
      {"plant_us", histogram_json(st.plant)},
      {"telemetry_dropped", st.telemetry_dropped},
      {"telemetry_messages", publisher.messages_published()},
      {"log_errors", publisher.log_errors()},
      {"faults", st.fault_bits},
      {"fault_names", fault_names(st.fault_bits)},
      {"fault_ticks", st.fault_ticks},
      {"first_fault_tick", st.first_fault_slot},
      {"exit_reason", runtime::to_string(result.reason)},
      {"exit_status", result.exit_status()},
      {"clock", fast ? "fast" : "real_time"},
      {"loop_time_s", st.loop_time_s},
      {"wall_time_s", wall_s},
      {"speedup", wall_s > 0.0 ? st.loop_time_s / wall_s : 0.0},
      {"realtime", {{"requested", st.realtime.requested}, {"sched_fifo", st.realtime.fifo},
                    {"priority", st.realtime.priority}, {"cpu", st.realtime.cpu},
                    {"memory_locked", st.realtime.memory_locked},
                    {"cpu_dma_latency_us", st.realtime.cpu_dma_latency_us}, {"refused", st.realtime.problems}}},
      {"robot", s.file.info.name},
      {"controller", s.controller_name},
      {"task", s.file.task.name},
      {"seed", sim.seed},
      {"log", cli.log},
      {"hal", cli.hal},
      {"device_status", device_text},
  };
  if (commands) {
    out["commands"] = {{"channel", commands->channel()}, {"received", commands->received()},
                       {"taken", st.commands_accepted}, {"refused_logged", st.commands_rejected},
                       {"refusals_not_logged", commands->rejections_dropped() + commands->rejected().size()},
                       {"taken_dropped", commands->accepted_dropped()}};
  }
  if constexpr (requires { device->frames_received(); }) {  // --hal socketcan: the bus as the device saw it
    const auto& c = device->bus().counters();
    out["can"] = {{"frames_received", device->frames_received()}, {"foreign_frames", device->foreign_frames()},
                  {"send_failures", device->send_failures()},
                  {"sent", c.sent}, {"received", c.received}, {"tx_dropped", c.tx_dropped},
                  {"rx_dropped", c.rx_dropped}, {"error_frames", c.error_frames},
                  {"bus_load_worst_case", device->bus_load().worst_case_fraction}};
    if (const auto* ft = device->ft_sensor()) {
      out["can"]["ft_sensor"] = {{"frames", ft->frames()}, {"lost_frames", ft->lost_frames()},
                                 {"duplicate_frames", ft->duplicate_frames()}, {"malformed_frames", ft->malformed_frames()}};
    }
  }
  if (therapy) {
    const int index = therapy->index();
    fs::path report = s.report;
    if (report.empty()) {
      report = s.patient.parent_path() / (s.patient.stem().string() + "-session-" + std::to_string(index) + ".png");
    }
    fs::path csv = report;
    csv.replace_extension(".csv");
    tools::write_session_csv(s.record, index, csv);
    tools::write_session_report(s.record, index, report);
    const auto& session = s.record.sessions.back();
    out["therapy"] = {{"patient", s.record.patient_id}, {"record", s.patient.string()}, {"session", index},
                      {"games", session.games.size()}, {"complete", session.complete},
                      {"t_m_s", s.record.t_m_s}, {"k_N_per_m", s.record.k_N_per_m},
                      {"report", report.string()}, {"csv", csv.string()}};
    if (!cli.json) {
      std::printf("therapy: %zu games played; next session starts at t_m %.3f s, k %.1f N/m\nreport: %s\ncsv: %s\n",
                  session.games.size(), s.record.t_m_s, s.record.k_N_per_m, report.string().c_str(),
                  csv.string().c_str());
    }
  }
  if (cli.json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("ended: %s after %lld ticks (%.3f s loop time, %.3f s wall, x%.1f)\n", runtime::to_string(result.reason),
                static_cast<long long>(st.ticks), st.loop_time_s, wall_s, wall_s > 0 ? st.loop_time_s / wall_s : 0.0);
    if (!fast) {
      std::printf("wakeup latency: max %.1f us, p99.9 %.1f us; compute: max %.1f us, p99.9 %.1f us\n",
                  us(st.wakeup_latency.max_ns()), us(st.wakeup_latency.quantile_ns(0.999)), us(st.compute.max_ns()),
                  us(st.compute.quantile_ns(0.999)));
      std::printf("overruns %lld, missed ticks %lld, telemetry dropped %lld\n", static_cast<long long>(st.overruns),
                  static_cast<long long>(st.missed_ticks), static_cast<long long>(st.telemetry_dropped));
    } else {
      std::printf("compute: max %.1f us, p99.9 %.1f us; plant: mean %.1f us\n", us(st.compute.max_ns()),
                  us(st.compute.quantile_ns(0.999)), 1e-3 * st.plant.mean_ns());
    }
    if (st.fault_bits != 0U) std::printf("faults: %s\n", fault_names(st.fault_bits).dump().c_str());
    if (!cli.log.empty()) std::printf("log: %s\n", cli.log.c_str());
  }
  std::fflush(stdout);
  return result.exit_status();
}

/// The device --hal names, built and checked before any torque, then the run on it.
template <backdrive::RobotModel M>
int run_robot(const M& model, Setup& s, const CliOptions& cli) {
  using namespace backdrive;
  const std::int64_t wall0 = runtime::monotonic_ns();
  if (cli.hal == "socketcan") {
    const std::string iface = cli.can_interface.empty() ? s.can.can_interface : cli.can_interface;
    // The kernel passes only what the drives send (EMCY, TPDO1/2, SDO answers, heartbeat), the F/T
    // sensor's frames and error frames.
    hal::can::SocketCanOptions bus_options;
    for (const auto& d : s.can.drives) {
      const auto n = static_cast<canid_t>(d.node);
      for (const canid_t base : {0x080U, 0x180U, 0x280U, 0x580U, 0x700U}) {
        bus_options.filters.push_back({base + n, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
      }
    }
    if (s.can.ft_sensor.present) {
      bus_options.filters.push_back({s.can.ft_sensor.force_id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
      if (s.can.ft_sensor.torque_id >= 0) {
        bus_options.filters.push_back(
            {static_cast<canid_t>(s.can.ft_sensor.torque_id), CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
      }
    }
    hal::can::SocketCanBus bus(iface, bus_options);  // throws CanOpenError with what to do
    hal::canopen::MonotonicCanClock clock;
    hal::canopen::CanopenDevice<M::kDof, M::kTaskDim> device(bus, s.can, 1.0 / s.file.loop.rate_hz, clock);
    if (!cli.json) {
      const auto& l = device.bus_load();
      std::printf("backdrive-run: CAN %s: %zu drives%s, bus load %.0f %% of each cycle worst case (%.0f %% without "
                  "stuffing; max_bus_load %.0f %%)\n",
                  iface.c_str(), s.can.drives.size(), s.can.ft_sensor.present ? " and the F/T sensor" : "",
                  100.0 * l.worst_case_fraction, 100.0 * l.nominal_s * s.file.loop.rate_hz, 100.0 * s.can.max_bus_load);
      std::fflush(stdout);
    }
    return run_on(model, s, cli, device, wall0);
  }
  auto device = hal::sim::make_sim_device(model, s.file.sim);
  return run_on(model, s, cli, *device, wall0);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace backdrive;
  CLI::App app{"backdrive-run: the 1 kHz impedance-control loop on a simulated (or real) rehabilitation robot.\n"
               "Without options: the demo (simulated MIT-MANUS, simple impedance, simulated patient, clock task)."};
  CliOptions cli;
  auto* config_opt = app.add_option("--config", cli.config, "robot yaml (default: robots/manus.yaml)");
  app.add_option("--hal", cli.hal,
                 "device: sim (the simulated plant of the yaml's sim: section) or socketcan (CANopen drives on a "
                 "SocketCAN interface, the yaml's hal: section; docs/can.md)")
      ->capture_default_str();
  app.add_option("--can-interface", cli.can_interface, "--hal socketcan: the interface (default: hal.can_interface)");
  app.add_option("--controller", cli.controller,
                 "interaction law (default: the yaml's controller.name; known: " + controllers::law_name_list() + ")");
  app.add_option("--task", cli.task,
                 "task layer: clock | hold | excite | therapy (default: the yaml's task.name; excite: task.excite; "
                 "therapy: task.therapy, with --patient)");
  auto* duration_opt = app.add_option("--duration", cli.duration_s,
                                      "seconds of loop time; 0: until Ctrl-C (therapy: until the games are done)")
                           ->capture_default_str();
  app.add_flag("--fast", cli.fast, "simulated time, as fast as possible, deterministic (no sleeping)");
  app.add_option("--seed", cli.seed, "seed of every random process (overrides sim.seed)");
  app.add_option("--log", cli.log, "write an LCM event log (lcm-logplayer plays it)");
  app.add_option("--lcm-url", cli.lcm_url, "LCM provider URL (default: LCM's own default; tests use memq://)");
  app.add_option("--channel-prefix", cli.channel_prefix, "prefix of the channel names BD_STATE, BD_LOOP_STATS, BD_EVENT, BD_CONFIG");
  app.add_flag("--accept-commands", cli.accept_commands,
               "take pause, resume and stop from PREFIX+BD_COMMAND (off by default; prints the session token "
               "commands must carry; docs/telemetry.md)");
  app.add_option("--command-url", cli.command_url,
                 "--accept-commands: the LCM URL commands come from (default: the telemetry's, --lcm-url)");
  app.add_option("--command-token-file", cli.command_token_file,
                 "--accept-commands: read the session token (32 lowercase hex digits) from FILE instead of drawing one");
  app.add_flag("--json", cli.json, "print the run's statistics as one JSON object, the last line of stdout");
  app.add_flag("--no-realtime", cli.no_realtime, "do not ask for SCHED_FIFO, mlockall and CPU affinity");
  app.add_option("--patient", cli.patient,
                 "--task therapy: the patient record (JSON; created when absent; docs/therapy.md)");
  app.add_option("--games", cli.games, "--task therapy: games in the session (default: task.therapy.games)")
      ->check(CLI::Range(1, runtime::TherapySpec::kMaxGames));
  app.add_option("--report", cli.report,
                 "--task therapy: the session report, .png or .svg (default: beside the record), and its .csv");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }
  cli.config_given = config_opt->count() > 0;
  cli.duration_given = duration_opt->count() > 0;

  Setup s;
  try {
    s.config = cli.config_given ? fs::path(cli.config) : default_config();
    if (!fs::exists(s.config)) throw ConfigError(s.config.string(), "(file)", "does not exist");
    if (!fs::is_regular_file(s.config)) throw ConfigError(s.config.string(), "(file)", "is not a regular file");
    if (cli.hal != "sim" && cli.hal != "socketcan") {
      throw ConfigError("(command line)", "--hal", "unknown HAL '" + cli.hal + "' (known: sim, socketcan)");
    }
    if (cli.hal != "socketcan" && !cli.can_interface.empty()) {
      throw ConfigError("(command line)", "--can-interface", "belongs to --hal socketcan");
    }
    if (cli.hal == "socketcan") {
      if (cli.fast) throw ConfigError("(command line)", "--fast", "a real bus runs in real time: --hal socketcan takes no --fast");
      s.can = hal::canopen::load_can_hal_config(s.config);
      if (!s.can.present) {
        throw ConfigError(s.config.string(), "hal", "missing: --hal socketcan needs the drives' node ids and scaling (docs/can.md)");
      }
    }
    if (!(cli.duration_s >= 0.0)) {
      throw ConfigError("(command line)", "--duration", "must be >= 0 s (0: until Ctrl-C)");
    }
    s.file = runtime::load_robot_file(s.config);
    const robots::AnyRobot robot = robots::load_robot(s.config);
    s.controller_name = cli.controller.empty() ? s.file.controller.name : cli.controller;
    if (!controllers::visit_law(s.controller_name, [](auto) {})) {
      throw ConfigError("(command line)", "--controller",
                        "unknown controller '" + s.controller_name + "' (known: " + controllers::law_name_list() + ")");
    }
    if (cli.seed) s.file.sim.seed = *cli.seed;
    s.file.loop.duration_s = cli.duration_s;
    s.file.loop.clock = cli.fast ? runtime::ClockMode::kFast : runtime::ClockMode::kRealTime;
    if (cli.no_realtime) s.file.loop.realtime.enable = false;
    s.file.loop.validate(s.config.string());
    if (!cli.task.empty()) {
      s.file.task.name = cli.task;
      s.file.task.file = "(command line) --task";
      s.file.task.validate();
    }
    if (s.file.task.name == "therapy") {
      if (cli.patient.empty()) throw ConfigError("(command line)", "--patient", "--task therapy needs a patient record");
      if (cli.games) s.file.task.therapy.games = *cli.games;
      s.file.task.therapy.validate();
      if (cli.controller.empty()) s.controller_name = s.file.task.therapy.law;
      if (!cli.duration_given) s.file.loop.duration_s = 0.0;  // until the games are done
      s.patient = cli.patient;
      if (!cli.report.empty()) {
        s.report = cli.report;
        const std::string ext = s.report.extension().string();
        if (ext != ".png" && ext != ".svg") throw ConfigError("(command line)", "--report", "expected a .png or .svg file");
      }
      if (runtime::patient_record_exists(s.patient)) {
        s.record = runtime::load_patient_record(s.patient);  // a corrupt record is refused (exit 2), never reset
      } else {
        s.record = runtime::create_patient_record(s.patient, s.patient.stem().string(), s.file.task.therapy.move_time_s,
                                                  s.file.task.therapy.aim_stiffness);
      }
      // The simulated patient knows how many sessions it has had (its recovery, docs/sim.md).
      if (s.file.sim.environment.type == "patient") {
        s.file.sim.environment.values["recovery.session"] = {static_cast<double>(s.record.sessions.size() + 1)};
      }
    } else if (!cli.patient.empty() || cli.games || !cli.report.empty()) {
      throw ConfigError("(command line)", "--patient", "--patient, --games and --report belong to --task therapy");
    }
    if (!controllers::visit_law(s.controller_name, [](auto) {})) {
      throw ConfigError("(command line)", "--controller",
                        "unknown controller '" + s.controller_name + "' (known: " + controllers::law_name_list() + ")");
    }
    if (cli.hal == "socketcan" && !s.can.ft_sensor.present && law_uses_force(s.controller_name)) {
      throw ConfigError(s.config.string(), "hal.ft_sensor",
                        "missing: the law '" + s.controller_name +
                            "' uses the handle's measured force, and over CAN that needs the F/T sensor's "
                            "hal.ft_sensor section (docs/can.md, F/T sensor on CAN); or run a law without it (simple, "
                            "joint, channel, mic)");
    }
    if ((cli.command_url || !cli.command_token_file.empty()) && !cli.accept_commands) {
      throw ConfigError("(command line)", cli.command_url ? "--command-url" : "--command-token-file",
                        "belongs to --accept-commands (commands are off by default)");
    }
    if (cli.lcm_url) s.file.telemetry.lcm_url = *cli.lcm_url;
    if (cli.channel_prefix) s.file.telemetry.channel_prefix = *cli.channel_prefix;
    s.file.telemetry.log_path = cli.log;
    return std::visit([&](const auto& model) { return run_robot(model, s, cli); }, robot);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "backdrive-run: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "backdrive-run: error: %s: %s\n", s.config.string().c_str(), e.what());
    return kExitBadInput;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "backdrive-run: error: %s\n", e.what());
    return kExitBadInput;
  }
}
