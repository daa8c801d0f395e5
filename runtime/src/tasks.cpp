// The `task:` section of a robot yaml.
#include "backdrive/runtime/tasks.hpp"

#include "backdrive/analysis/analysis_config.hpp"
#include "backdrive/config/error.hpp"
#include "backdrive/config/yaml_section.hpp"

#include <algorithm>

namespace backdrive::runtime {

std::vector<std::string> task_names() { return {"clock", "hold", "excite", "therapy"}; }

void ExciteSpec::validate() const {
  const auto fail = [this](const std::string& key, const std::string& problem) {
    throw ConfigError(file, "task.excite." + key, problem);
  };
  if (amplitude_m.empty() || amplitude_m.size() > static_cast<std::size_t>(kMaxAxes)) {
    fail("amplitude_m", "expected 1 to " + std::to_string(kMaxAxes) + " numbers (m, one per task axis)");
  }
  for (const double a : amplitude_m) {
    if (!(a >= 0.0 && a <= 1.0)) fail("amplitude_m", "expected amplitudes in [0, 1] m");
  }
  if (!(f_min_hz > 0.0 && f_max_hz >= f_min_hz && f_max_hz <= 100.0)) {
    fail("frequency_hz", "expected [f_min, f_max] with 0 < f_min <= f_max <= 100 Hz");
  }
  if (sines < 1 || sines > kMaxSines) fail("sines", "expected 1 to " + std::to_string(kMaxSines) + " sines per axis");
  if (!(duration_s > 0.0 && duration_s <= 600.0)) fail("duration_s", "expected 0 < duration_s <= 600 s");
  if (!(fade_s >= 0.0 && 2.0 * fade_s <= duration_s)) fail("fade_s", "expected 0 <= fade_s <= duration_s / 2");
  if (!(max_velocity > 0.0 && max_velocity <= 10.0)) fail("max_velocity", "expected 0 < max_velocity <= 10 m/s");
}

void TaskConfig::validate() const {
  bool known = false;
  for (const auto& n : task_names()) known = known || n == name;
  if (!known) {
    std::string list;
    for (const auto& n : task_names()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError(file, "task.name", "unknown task '" + name + "' (known: " + list + ")");
  }
  if (name == "excite") excite.validate();
  if (name == "therapy") therapy.validate();
}

void TherapySpec::validate() const {
  const auto fail = [this](const std::string& key, const std::string& problem) {
    throw ConfigError(file, "task.therapy." + key, problem);
  };
  if (games < 1 || games > kMaxGames) fail("games", "expected 1 to " + std::to_string(kMaxGames) + " games");
  progressive.validate(file);
  if (!(move_time_s >= progressive.t_min_s && move_time_s <= progressive.t_max_s)) {
    fail("move_time_s", "expected a move time within progressive [t_min_s, t_max_s]");
  }
  if (!(aim_stiffness >= progressive.k_min && aim_stiffness <= progressive.k_max)) {
    fail("aim_stiffness", "expected a stiffness within progressive [k_min, k_max] N/m");
  }
}

namespace {

ExciteSpec read_excite_spec(const config::YamlSection& e, const std::string& file) {
  e.allow_only({"amplitude_m", "frequency_hz", "sines", "phases", "seed", "fade_s", "duration_s", "max_velocity"});
  ExciteSpec x;
  x.file = file;
  x.amplitude_m = e.number_list_or("amplitude_m", x.amplitude_m, 0.0, 1.0);
  if (x.amplitude_m.empty() || x.amplitude_m.size() > static_cast<std::size_t>(ExciteSpec::kMaxAxes)) {
    e.fail("amplitude_m", "expected 1 to " + std::to_string(ExciteSpec::kMaxAxes) + " numbers (m, one per task axis)");
  }
  const auto band = e.numbers_or("frequency_hz", {x.f_min_hz, x.f_max_hz}, 1e-3, 100.0);
  if (!(band[1] >= band[0])) e.fail("frequency_hz", "expected [f_min, f_max] with f_min <= f_max");
  x.f_min_hz = band[0];
  x.f_max_hz = band[1];
  x.sines = static_cast<int>(e.integer_or("sines", x.sines, 1, ExciteSpec::kMaxSines));
  x.random_phases = e.choice_or("phases", "schroeder", {"schroeder", "random"}) == "random";
  x.seed = static_cast<std::uint64_t>(e.integer_or("seed", static_cast<long long>(x.seed), 0, 1LL << 62));
  x.duration_s = e.number_or("duration_s", x.duration_s, 1e-3, 600.0);
  x.fade_s = e.number_or("fade_s", std::min(x.fade_s, 0.5 * x.duration_s), 0.0, 300.0);
  if (!(2.0 * x.fade_s <= x.duration_s)) e.fail("fade_s", "expected at most half of duration_s");
  x.max_velocity = e.number_or("max_velocity", x.max_velocity, 1e-3, 10.0);
  x.validate();
  return x;
}

TherapySpec read_therapy_spec(const config::YamlSection& t, const std::string& file) {
  t.allow_only({"games", "move_time_s", "aim_stiffness", "progressive", "law"});
  TherapySpec x;
  x.file = file;
  x.law = t.word_or("law", x.law);
  x.games = static_cast<int>(t.integer_or("games", x.games, 1, TherapySpec::kMaxGames));
  x.move_time_s = t.number_or("move_time_s", x.move_time_s, 0.05, 60.0);
  x.aim_stiffness = t.number_or("aim_stiffness", x.aim_stiffness, 0.0, 1e5);
  const config::YamlSection p = t.section_or_empty("progressive");
  p.allow_only({"t_min_s", "t_max_s", "k_min", "k_max", "dead_band"});
  auto& pr = x.progressive;
  pr.t_min_s = p.number_or("t_min_s", pr.t_min_s, 0.05, 60.0);
  pr.t_max_s = p.number_or("t_max_s", pr.t_max_s, 0.05, 60.0);
  pr.k_min = p.number_or("k_min", pr.k_min, 0.0, 1e5);
  pr.k_max = p.number_or("k_max", pr.k_max, 0.0, 1e5);
  pr.dead_band = p.number_or("dead_band", pr.dead_band, 0.0, 10.0);
  x.validate();
  return x;
}

}  // namespace

TaskConfig load_task_config(const std::filesystem::path& yaml_file) {
  TaskConfig cfg;
  cfg.file = yaml_file.string();
  const config::YamlSection task = config::load_yaml_file(yaml_file).section_or_empty("task");
  task.allow_only({"name", "clock", "excite", "therapy"});
  cfg.name = task.choice_or("name", cfg.name, task_names());
  cfg.clock = analysis::read_clock_spec(task.section_or_empty("clock"));
  cfg.excite = read_excite_spec(task.section_or_empty("excite"), cfg.file);
  cfg.therapy = read_therapy_spec(task.section_or_empty("therapy"), cfg.file);
  return cfg;
}

}  // namespace backdrive::runtime
