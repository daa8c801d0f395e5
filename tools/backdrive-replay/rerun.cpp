// backdrive-replay rerun LOG [--controller NAME] [--set KEY=VALUE ...] [--json] [--expect-exact]:
// rebuild the run's stages from the log's own configuration (BD_CONFIG: the
// robot file's text and every file it reads, the resolved options), with any
// overrides, and drive the one tick (runtime::Tick::step, the function the
// loop's threads call) with what each logged tick was given: the device's raw
// measurement as read, the schedule (slot, skipped slots, overruns) and the
// clock (time, measured period, stop ramp). The estimator, the task stage, the
// law, the passivity layer and the safety stage all run again; the torques
// written are compared with the logged ones. Unchanged, they are equal to the
// bit (max_abs_torque_diff 0); changed, the difference shows what another law
// or gain would have done on the same measurements. (The plant does not run:
// the measurements stay the logged ones, so a changed law's torques do not
// move the robot; the patient's and the plant's reaction is not re-simulated.)
#include "replay.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/config/yaml_section.hpp"
#include "backdrive/controllers/laws.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/runtime/tick.hpp"

#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <variant>

namespace backdrive::replay {

namespace {

struct RerunOptions {
  std::string log;
  std::string controller;
  std::vector<std::string> sets;
  bool json = false;
  bool expect_exact = false;
};

/// A temporary folder, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "backdrive-rerun-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw ReplayError("cannot create a temporary folder in " + fs::temp_directory_path().string());
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw ReplayError("cannot write " + p.string());
}

/// A device that hands the tick the logged measurement and read status, and keeps what the tick writes.
template <int Dof, int TaskDim>
class LoggedDevice final : public hal::Device<Dof, TaskDim> {
 public:
  using MeasurementT = hal::Measurement<Dof, TaskDim>;
  using CommandT = hal::Command<Dof>;
  explicit LoggedDevice(int latency_ticks) : latency_(latency_ticks) {}
  hal::Status configure() override { return hal::Status::kOk; }
  hal::Status activate() override { return hal::Status::kOk; }
  hal::Status deactivate() override { return hal::Status::kOk; }
  hal::Status read(MeasurementT& out) noexcept override {
    out = next_;
    return status_;
  }
  hal::Status write(const CommandT& cmd) noexcept override {
    written_ = cmd;
    return hal::Status::kOk;
  }
  bool active() const noexcept override { return true; }
  int command_latency_ticks() const noexcept override { return latency_; }

  void set(const MeasurementT& m, hal::Status s) noexcept {
    next_ = m;
    status_ = s;
  }
  const CommandT& written() const noexcept { return written_; }

 private:
  int latency_;
  MeasurementT next_{};
  hal::Status status_ = hal::Status::kOk;
  CommandT written_{};
};

template <int N>
void fill(Vector<N>& dst, const std::vector<double>& src) {
  for (int i = 0; i < N; ++i) dst[i] = src[static_cast<std::size_t>(i)];
}

struct Rebuilt {
  TempDir dir;
  fs::path yaml;
  runtime::RobotFile file;
  std::string law;
  std::string logged_law;
  int latency_ticks = 1;
};

/// The robot file and its files from BD_CONFIG into a temporary folder, with the overrides applied.
void rebuild(const Session& s, const RerunOptions& o, Rebuilt& r) {
  if (!s.config) throw ReplayError(o.log + ": the log has no BD_CONFIG (the configuration): rerun cannot rebuild the run");
  const auto& c = *s.config;
  if (c.config_text.empty()) throw ReplayError(o.log + ": BD_CONFIG has no config_text (the robot file's text)");
  for (const char* k : {"controller", "task", "command_latency_ticks"}) {
    if (!s.options.contains(k)) throw ReplayError(o.log + ": BD_CONFIG's options_json lacks '" + k + "'");
  }
  if (c.file_names.size() != c.file_texts.size()) throw ReplayError(o.log + ": BD_CONFIG's file lists differ in length");
  const std::string name = fs::path(c.config_file).filename().string().empty() ? "robot.yaml"
                                                                               : fs::path(c.config_file).filename().string();
  r.yaml = r.dir.path() / name;
  YAML::Node doc = config::parse_yaml_document(c.config_text, o.log + " (BD_CONFIG config_text)");
  for (const auto& kv : o.sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) throw ReplayError("--set '" + kv + "': expected KEY=VALUE (controller.simple.stiffness=[200, 200])");
    config::set_value(doc, kv.substr(0, eq), kv.substr(eq + 1), "--set " + kv);
  }
  if (o.sets.empty()) {
    write_file(r.yaml, c.config_text);  // as logged, byte for byte
  } else {
    YAML::Emitter e;
    e << doc;
    write_file(r.yaml, std::string(e.c_str()) + "\n");
  }
  for (std::size_t i = 0; i < c.file_names.size(); ++i) {
    const fs::path rel = fs::path(c.file_names[i]).lexically_normal();
    if (rel.empty() || rel.is_absolute() || *rel.begin() == "..") {
      throw ReplayError(o.log + ": BD_CONFIG names the file '" + c.file_names[i] +
                        "' outside the robot file's folder; rerun rebuilds only files beside it");
    }
    write_file(r.dir.path() / rel, c.file_texts[i]);
  }
  r.file = runtime::load_robot_file(r.yaml);
  r.logged_law = s.options["controller"].get<std::string>();
  r.law = o.controller.empty() ? r.logged_law : o.controller;
  if (!controllers::visit_law(r.law, [](auto) {})) {
    throw ReplayError("--controller: unknown controller '" + r.law + "' (known: " + controllers::law_name_list() + ")");
  }
  r.file.task.name = s.options["task"].get<std::string>();
  r.file.task.validate();
  r.latency_ticks = s.options["command_latency_ticks"].get<int>();
  if (s.options.contains("max_consecutive_overruns")) {
    r.file.loop.max_consecutive_overruns = s.options["max_consecutive_overruns"].get<int>();
  }
  // The estimator's filters as the run had them (the options record them; a
  // --set on loop.* changes them, as it should).
  if (o.sets.empty() && s.options.contains("velocity_filter") && s.options.contains("force_filter")) {
    const double v = s.options["velocity_filter"]["cutoff_hz"].get<double>();
    const double f = s.options["force_filter"]["cutoff_hz"].get<double>();
    if (v != r.file.loop.velocity_cutoff_hz || f != r.file.loop.force_cutoff_hz) {
      throw ReplayError(o.log + ": the logged filters (" + std::to_string(v) + ", " + std::to_string(f) +
                        " Hz) differ from the logged robot file's loop section");
    }
  }
}

struct Comparison {
  std::int64_t ticks = 0;
  double max_abs_torque_diff = 0.0;             // written (after safety) vs logged tau_commanded
  double max_abs_controller_torque_diff = 0.0;  // the law's vs logged tau_controller
  double rms_torque_diff = 0.0;
  std::int64_t ticks_different = 0;
  std::int64_t first_different_tick = -1;
  std::int64_t safe_mode_ticks_logged = 0;
  std::int64_t safe_mode_ticks_rerun = 0;
  std::uint32_t fault_bits_rerun = 0;
  std::uint32_t fault_bits_logged = 0;
  double loop_time_s = 0.0;
  std::int64_t undecodable = 0;  // BD_STATE messages that did not decode (left out)
};

template <RobotModel M>
Comparison run_again(const M& model, const Rebuilt& r, telemetry::LogReader& reader, const std::string& log) {
  constexpr int kDof = M::kDof;
  constexpr int kTask = M::kTaskDim;
  using Device = LoggedDevice<kDof, kTask>;
  Device device(r.latency_ticks);
  auto stages = runtime::make_stages(model, r.file, r.law, device.command_latency_ticks());
  runtime::Tick<M> tick(model, runtime::EstimatorOptions{r.file.loop.velocity_cutoff_hz, r.file.loop.force_cutoff_hz});
  tick.set_stages(stages.task.get(), stages.law.get(), stages.safety.get());
  tick.reset();
  Comparison c;
  double sum_sq = 0.0;
  typename Device::MeasurementT m;
  TickTiming timing;
  timing.max_consecutive_overruns = r.file.loop.max_consecutive_overruns;
  runtime::TickClock clock;
  // One message decoded in place per tick (its arrays keep their storage): no allocation per tick.
  lcmt::lcmt_robot_state st;
  telemetry::LogEvent ev;
  double first_time_s = 0.0;
  double last_time_s = 0.0;
  double last_period_s = 0.0;
  while (reader.next(ev)) {
    if (message_type(ev.data) != MessageType::kState) continue;
    if (!telemetry::decode_message(ev.data, st)) {
      ++c.undecodable;
      continue;
    }
    if (c.ticks == 0) first_time_s = st.time_s;
    last_time_s = st.time_s;
    last_period_s = st.period_s;
    const auto& raw = st.measurement;
    if (st.num_joints != kDof || st.num_task != kTask || raw.num_joints != kDof || raw.num_task != kTask ||
        raw.num_rotation != kTask * kTask) {
      throw ReplayError(log + ": tick " + std::to_string(st.tick) + " has " + std::to_string(st.num_joints) + " joints and " +
                        std::to_string(st.num_task) + " task axes; the logged robot '" + r.file.info.name + "' has " +
                        std::to_string(kDof) + " and " + std::to_string(kTask));
    }
    fill(m.joint_position, raw.joint_position);
    fill(m.joint_velocity, raw.joint_velocity);
    m.has_joint_velocity = raw.has_joint_velocity;
    fill(m.motor_torque, raw.motor_torque);
    fill(m.force_sensor, raw.force_sensor);
    for (int i = 0; i < kTask; ++i) {
      for (int j = 0; j < kTask; ++j) m.rotation_world_sensor(i, j) = raw.rotation_world_sensor[static_cast<std::size_t>(i * kTask + j)];
    }
    m.has_force = raw.has_force;
    fill(m.handle_position, raw.handle_position);
    m.has_handle_position = raw.has_handle_position;
    m.estop_pressed = raw.estop_pressed;
    m.device_time_ns = raw.device_time_ns;
    if (raw.read_status < 0 || raw.read_status > 2) throw ReplayError(log + ": tick " + std::to_string(st.tick) + " has an unknown read status");
    device.set(m, static_cast<hal::Status>(raw.read_status));
    timing.slot = st.tick;
    timing.skipped_slots = st.skipped_slots;
    timing.previous_overrun = st.previous_overrun;
    timing.consecutive_overruns = st.consecutive_overruns;
    // An operator's stop: the supervisor latches kFaultOperatorStop on the very
    // tick the loop handed it over, and every state from then on carries it.
    timing.operator_stop = (static_cast<std::uint32_t>(st.fault_bits) & kFaultOperatorStop) != 0U;
    clock.time_s = st.time_s;
    clock.period_s = st.period_s;
    clock.utime = st.utime;
    clock.torque_scale = st.torque_scale;
    clock.phase = st.phase;
    const runtime::TickReport rep = tick.step(device, timing, clock);
    double diff = 0.0;
    for (int i = 0; i < kDof; ++i) {
      const double d = std::abs(device.written().joint_torque[i] - st.tau_commanded[static_cast<std::size_t>(i)]);
      diff = std::max(diff, d);
      sum_sq += d * d;
      c.max_abs_controller_torque_diff = std::max(
          c.max_abs_controller_torque_diff, std::abs(tick.controller_torque()[i] - st.tau_controller[static_cast<std::size_t>(i)]));
    }
    if (diff > 0.0 || std::isnan(diff)) {
      ++c.ticks_different;
      if (c.first_different_tick < 0) c.first_different_tick = st.tick;
    }
    c.max_abs_torque_diff = std::isnan(diff) ? diff : std::max(c.max_abs_torque_diff, diff);
    c.safe_mode_ticks_logged += st.safe_mode ? 1 : 0;
    c.safe_mode_ticks_rerun += rep.safe_mode ? 1 : 0;
    c.fault_bits_rerun |= rep.fault_bits;
    c.fault_bits_logged |= static_cast<std::uint32_t>(st.fault_bits);
    ++c.ticks;
  }
  c.rms_torque_diff = c.ticks > 0 ? std::sqrt(sum_sq / static_cast<double>(c.ticks * kDof)) : 0.0;
  if (c.ticks > 0) c.loop_time_s = last_time_s - first_time_s + last_period_s;
  return c;
}

json faults_json(std::uint32_t bits) {
  json a = json::array();
  for (const auto& f : kFaultTable) {
    if ((bits & f.bit) != 0U) a.push_back(f.name);
  }
  return a;
}

void rerun(const RerunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  telemetry::LogReader reader(o.log);
  Session s;  // the configuration (the log's first event) only: the ticks are streamed
  s.config = find_config(o.log);
  if (s.config) {
    s.options = json::parse(s.config->options_json, nullptr, false);
    if (s.options.is_discarded() || !s.options.is_object()) s.options = json::object();
  }
  const auto t_read = std::chrono::steady_clock::now();
  Rebuilt r;
  rebuild(s, o, r);
  const robots::AnyRobot robot = robots::load_robot(r.yaml);
  Comparison c;
  std::visit([&](const auto& model) { c = run_again(model, r, reader, o.log); }, robot);
  s.damage = reader.damage();
  warn_damage(o.log, s.damage);
  if (c.ticks == 0) {
    throw ReplayError(o.log + ": the log has no BD_STATE of this version of backdrive (with the tick's raw measurement: "
                              "lcmt_robot_state.measurement); rerun needs one per tick");
  }
  const auto t1 = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(t1 - t0).count();
  const double wall_ticks = std::chrono::duration<double>(t1 - t_read).count();
  const bool exact = c.max_abs_torque_diff == 0.0 && c.max_abs_controller_torque_diff == 0.0;
  json out = {{"log", o.log},
              {"robot", r.file.info.name},
              {"controller", r.law},
              {"logged_controller", r.logged_law},
              {"task", r.file.task.name},
              {"overrides", o.sets},
              {"ticks", c.ticks},
              {"max_abs_torque_diff", c.max_abs_torque_diff},
              {"max_abs_controller_torque_diff", c.max_abs_controller_torque_diff},
              {"rms_torque_diff", c.rms_torque_diff},
              {"ticks_different", c.ticks_different},
              {"first_different_tick", c.first_different_tick},
              {"exact", exact},
              {"safe_mode_ticks_logged", c.safe_mode_ticks_logged},
              {"safe_mode_ticks_rerun", c.safe_mode_ticks_rerun},
              {"faults_logged", faults_json(c.fault_bits_logged)},
              {"faults_rerun", faults_json(c.fault_bits_rerun)},
              {"loop_time_s", c.loop_time_s},
              {"wall_time_s", wall},
              {"speedup", wall > 0.0 ? c.loop_time_s / wall : 0.0},
              {"rebuild_and_tick_wall_time_s", wall_ticks},
              {"undecodable", c.undecodable},
              {"damage", damage_json(s.damage)}};
  if (o.json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("rerun of %s: %s under %s%s, %lld ticks (%.3f s of loop time) in %.3f s wall (x%.0f)\n", o.log.c_str(),
                r.file.info.name.c_str(), r.law.c_str(), r.law == r.logged_law ? " (as logged)" : (" (logged: " + r.logged_law + ")").c_str(),
                static_cast<long long>(c.ticks), c.loop_time_s, wall, wall > 0 ? c.loop_time_s / wall : 0.0);
    std::printf("max |torque - logged|: %.6g (commanded, after safety), %.6g (the law's); rms %.6g; %lld ticks differ%s\n",
                c.max_abs_torque_diff, c.max_abs_controller_torque_diff, c.rms_torque_diff,
                static_cast<long long>(c.ticks_different), exact ? ": the same to the bit" : "");
    if (c.first_different_tick >= 0) std::printf("first different tick: %lld\n", static_cast<long long>(c.first_different_tick));
    std::printf("safe-mode ticks: logged %lld, rerun %lld\n", static_cast<long long>(c.safe_mode_ticks_logged),
                static_cast<long long>(c.safe_mode_ticks_rerun));
  }
  if (o.expect_exact && !exact) g_exit_status = 1;
}

}  // namespace

void add_rerun(CLI::App& app) {
  auto o = std::make_shared<RerunOptions>();
  auto* cmd = app.add_subcommand(
      "rerun", "run the same tick again on the logged measurements (the logged configuration, or another law or gain) "
               "and compare its torques with the logged ones");
  cmd->add_option("LOG", o->log, "LCM log of a backdrive run (BD_CONFIG and BD_STATE)")->required();
  cmd->add_option("--controller", o->controller, "another law (known: " + controllers::law_name_list() + ")");
  cmd->add_option("--set", o->sets, "KEY=VALUE override of the logged robot file, e.g. controller.simple.stiffness=[200,200]");
  cmd->add_flag("--json", o->json, "one JSON object on stdout");
  cmd->add_flag("--expect-exact", o->expect_exact, "exit 1 unless the torques equal the logged ones to the bit");
  cmd->callback([o] { rerun(*o); });
}

}  // namespace backdrive::replay
