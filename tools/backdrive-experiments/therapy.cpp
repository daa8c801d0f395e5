// fig5: six weeks of therapy (000 Fig. 5; Krebs et al. 2003). Two simulated
// patients on 000's MIT-MANUS (robots/manus_000.yaml) play 18 sessions of 20
// games of the clock task in the back-wall channel under the performance-based
// progressive algorithm: one recovers from session to session, one does not.
// Each session is one run of the shipped executable,
//
//   backdrive-run --config PATIENT.yaml --task therapy --patient PATIENT.json --fast --json --seed N
//
// so the session goes through the same tick, safety stage, patient record and
// report a clinic's does; the two patients' sessions run in parallel
// processes. The end-of-session t_m and k come from the patient record that
// backdrive-run wrote (what the robot will start the next session with).

#include "backdrive/config/yaml_section.hpp"
#include "backdrive/runtime/patient_record.hpp"
#include "experiments.hpp"
#include "text_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <numeric>
#include <spawn.h>
#include <sstream>
#include <stdexcept>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace backdrive::experiments {

namespace fs = std::filesystem;

namespace {

constexpr int kSessions = 18;   // 6 weeks, 3 a week (000 Fig. 5)
constexpr int kGames = 20;      // games per session (000 section III)
constexpr double kFirstTm = 3.75, kFirstK = 215.0;  // 000 Fig. 5, read off the first session
constexpr double kLastTm = 2.25, kLastK = 155.0;    // 000 Fig. 5, after six weeks

/// A simulated patient's set-up (sim.environment, docs/sim.md).
struct PatientSetup {
  std::string name;
  double movement_duration_s;   // the patient's own minimum-jerk movement time, first session
  double drift_m;               // peak perpendicular deviation of the patient's intent, first session
  double recovery_rate;         // share of the way to the recovered values per session
  double recovered_duration_s;
  double recovered_drift_m;
};

// Set up so that the first session ends near 000 Fig. 5's values: a patient
// whose own movement takes 4.1 s settles the wall's t_m near 3.75 s (the wall
// starts when the patient initiates, behind the hand), and one whose intent
// drifts 16.7 mm off the line settles k near 215 N/m (where 2.65·rms(y) =
// 8e-5·k). Recovery: 10 % of the way per session to a 2.3 s movement with a
// 9.5 mm drift (83 % of the way by the 18th session).
const PatientSetup kRecovering{"recovering", 4.1, 0.0167, 0.10, 2.3, 0.0095};
const PatientSetup kSteady{"steady", 4.1, 0.0167, 0.0, 4.1, 0.0167};

/// The robot file of one patient: manus_000.yaml with its sim patient and the
/// therapy game (telemetry stays off the bus: nothing leaves the process).
void write_patient_robot(const fs::path& robots_dir, const fs::path& dir, const PatientSetup& p) {
  const fs::path src = robots_dir / "manus_000.yaml";
  YAML::Node doc = config::load_yaml_document(src);
  char env[512];
  std::snprintf(env, sizeof env,
                "{type: patient, strength_N: 15, onset_delay_s: 0.3, movement_duration_s: %.6g, drift_m: %.6g, "
                "tremor_amplitude_N: 0.3, tremor_frequency_hz: 6, stiffness: 300, damping: 20, "
                "recovery: {rate: %.6g, movement_duration_s: %.6g, drift_m: %.6g}}",
                p.movement_duration_s, p.drift_m, p.recovery_rate, p.recovered_duration_s, p.recovered_drift_m);
  const std::string label = "fig5 (" + p.name + ")";
  config::set_value(doc, "sim.environment", env, label);
  config::set_value(doc, "telemetry.publish", "false", label);
  config::set_value(doc, "task.therapy.games", std::to_string(kGames), label);
  YAML::Emitter e;
  e << doc;
  std::ofstream(dir / (p.name + ".yaml")) << e.c_str() << "\n";
  fs::copy_file(robots_dir / "manus_000.urdf", dir / "manus_000.urdf", fs::copy_options::overwrite_existing);
}

/// backdrive-run beside this executable (the build's bin/ or the installed one).
fs::path backdrive_run_path() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path beside = self.parent_path() / "backdrive-run";
  if (!ec && fs::exists(beside)) return beside;
  throw std::runtime_error("fig5: backdrive-run not found beside " + self.string());
}

/// Runs argv with stdout to `out`; its exit status.
int run_process(const std::vector<std::string>& argv, const fs::path& out) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, (out.string() + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("fig5: cannot start " + argv[0] + ": " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Course {
  std::vector<double> t_m, k;  // end of each session (the record's values for the next one)
  int safe_mode_sessions = 0;
  std::string error;
};

Course run_course(const fs::path& dir, const PatientSetup& p, std::uint64_t seed) {
  Course c;
  const fs::path record = dir / (p.name + ".json");
  const fs::path exe = backdrive_run_path();
  for (int s = 1; s <= kSessions; ++s) {
    const fs::path out = dir / (p.name + "-" + std::to_string(s) + ".out");
    const int rc = run_process({exe.string(), "--config", (dir / (p.name + ".yaml")).string(), "--task", "therapy",
                                "--patient", record.string(), "--fast", "--json", "--seed",
                                std::to_string(seed * 1000 + static_cast<std::uint64_t>(s))},
                               out);
    if (rc == 6) ++c.safe_mode_sessions;
    if (rc != 0 && rc != 6) {
      c.error = p.name + " session " + std::to_string(s) + ": backdrive-run exit " + std::to_string(rc) + ": " +
                tools::read_text_file(out.string() + ".err");
      return c;
    }
    const runtime::PatientRecord r = runtime::load_patient_record(record);
    c.t_m.push_back(r.t_m_s);
    c.k.push_back(r.k_N_per_m);
  }
  return c;
}

/// Ranks with ties averaged.
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0U);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
    for (std::size_t m = i; m <= j; ++m) r[idx[m]] = 0.5 * static_cast<double>(i + j) + 1.0;
    i = j + 1;
  }
  return r;
}

/// Spearman's rank correlation of v with 1, 2, ..., n.
double spearman_with_index(const std::vector<double>& v) {
  std::vector<double> ri(v.size());
  std::iota(ri.begin(), ri.end(), 1.0);
  return pearson(ranks(v), ri);
}

double max_relative_change(const std::vector<double>& v) {
  double worst = 0.0;
  for (const double x : v) worst = std::max(worst, std::abs(x - v.front()) / std::abs(v.front()));
  return worst;
}

}  // namespace

Result run_fig5(const Options& o) {
  Result r;
  r.experiment = "fig5";
  char tmpl[] = "/tmp/backdrive-fig5-XXXXXX";
  if (mkdtemp(tmpl) == nullptr) throw std::runtime_error(std::string("fig5: mkdtemp: ") + std::strerror(errno));
  const fs::path dir = tmpl;
  write_patient_robot(o.robots_dir, dir, kRecovering);
  write_patient_robot(o.robots_dir, dir, kSteady);

  const std::int64_t t0 = runtime::monotonic_ns();
  Course recovering, steady;
  {
    std::thread a([&] {
      try {
        recovering = run_course(dir, kRecovering, o.seed);
      } catch (const std::exception& e) {
        recovering.error = e.what();
      }
    });
    try {
      steady = run_course(dir, kSteady, o.seed + 1);
    } catch (const std::exception& e) {
      steady.error = e.what();
    }
    a.join();
  }
  const double wall_s = 1e-9 * static_cast<double>(runtime::monotonic_ns() - t0);
  for (const Course* c : {&recovering, &steady}) {
    if (!c->error.empty()) throw std::runtime_error("fig5: " + c->error + " (files in " + dir.string() + ")");
  }

  const hal::sim::SimConfig sim = hal::sim::load_sim_config(dir / "recovering.yaml");
  r.conditions = {
      {"robot_file", (o.robots_dir / "manus_000.yaml").string()},
      {"runs", "each session one backdrive-run --task therapy --fast process (the shipped tick, channel law, "
               "safety supervisor on, patient record); the two patients in parallel processes"},
      {"sessions", kSessions},
      {"games_per_session", kGames},
      {"command_latency_ticks", sim.latency_ticks},
      {"plant_mass_scale", sim.plant.mass_scale},
      {"plant_friction_scale", sim.plant.friction_scale},
      {"ft_noise_std_N", sim.ft_sensor.noise_std_N},
      {"patient", "ActivePatient: strength 15 N, onset 0.3 s, hand-arm coupling 300 N/m and 20 N*s/m, "
                  "tremor 0.3 N at 6 Hz; first session: movement 4.1 s, drift 16.7 mm"},
      {"recovery", "recovering: 10 % of the way per session to movement 2.3 s, drift 9.5 mm; steady: none"},
      {"start", "a new record: t_m 3.75 s, k 215 N/m (task.therapy defaults)"},
      {"wall_time_s", wall_s},
      {"files", dir.string()},
  };
  std::ostringstream table;
  table << "session  t_m recovering/steady [s]  k recovering/steady [N/m]";
  for (int i = 0; i < kSessions; ++i) {
    char line[160];
    std::snprintf(line, sizeof line, "\n%7d  %8.3f %8.3f        %8.1f %8.1f", i + 1, recovering.t_m[i], steady.t_m[i],
                  recovering.k[i], steady.k[i]);
    table << line;
  }
  r.notes.push_back(table.str());
  char speed[128];
  std::snprintf(speed, sizeof speed, "%d sessions of %d games for two patients in %.0f s of wall time", kSessions,
                kGames, wall_s);
  r.notes.push_back(speed);

  const std::string fig5 = "000 Fig. 5 (read off the figure)";
  r.checks.push_back(at_most("tm_trend", spearman_with_index(recovering.t_m), -0.8,
                             "Spearman correlation of the end-of-session t_m with the session number: the robot "
                             "helps less as the patient improves (issue 9)"));
  r.checks.push_back(at_most("k_trend", spearman_with_index(recovering.k), -0.8,
                             "Spearman correlation of the end-of-session k with the session number (issue 9)"));
  r.checks.push_back(within("tm_first_s", recovering.t_m.front(), kFirstTm, 0.1 * kFirstTm,
                            fig5 + ": ~3.75 s after the first session; 10 % (the patient is set up for it)"));
  r.checks.push_back(within("k_first_N_per_m", recovering.k.front(), kFirstK, 0.1 * kFirstK,
                            fig5 + ": ~215 N/m after the first session; 10 %"));
  r.checks.push_back(within("tm_last_s", recovering.t_m.back(), kLastTm, 0.2 * kLastTm,
                            fig5 + ": ~2.25 s after six weeks; 20 % (issue 9)"));
  r.checks.push_back(within("k_last_N_per_m", recovering.k.back(), kLastK, 0.2 * kLastK,
                            fig5 + ": ~155 N/m after six weeks; 20 % (issue 9)"));
  r.checks.push_back(at_most("control_drift", std::max(max_relative_change(steady.t_m), max_relative_change(steady.k)),
                             0.10,
                             "a patient who does not recover: the end-of-session t_m and k change by less than 10 % "
                             "over the 18 sessions (issue 9)"));
  r.checks.push_back(no_safe_stop(recovering.safe_mode_sessions + steady.safe_mode_sessions));

  Plot p;
  p.title = "fig5: end-of-session move time t_m (000 Fig. 5)";
  p.xlabel = "session";
  p.ylabel = "t_m [s]";
  Series a{"recovering", {}, recovering.t_m, "#1f77b4", 1.5, ""};
  Series b{"steady", {}, steady.t_m, "#ff7f0e", 1.5, ""};
  for (int i = 1; i <= kSessions; ++i) {
    a.x.push_back(i);
    b.x.push_back(i);
  }
  p.series = {a, b};
  r.plot = p;
  return r;
}

}  // namespace backdrive::experiments
