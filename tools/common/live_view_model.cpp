// The live view's model: a run's LCM messages -> what backdrive-view draws.
#include "live_view_model.hpp"

#include "backdrive/analysis/clock.hpp"
#include "backdrive/runtime/tasks.hpp"
#include "backdrive/telemetry/lcm_messages.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace backdrive::tools {

namespace {

template <class Msg>
bool decode(const std::uint8_t* data, std::size_t size, Msg& m) {
  return telemetry::decode_message(data, size, m);  // damage of any kind: false, never a throw
}

Vector2 xy(const std::vector<double>& v) {
  Vector2 p = Vector2::Zero();
  if (!v.empty() && std::isfinite(v[0])) p[0] = v[0];
  if (v.size() > 1 && std::isfinite(v[1])) p[1] = v[1];
  return p;
}

double norm(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

}  // namespace

LiveViewModel::LiveViewModel(std::string channel_prefix, double strip_seconds)
    : prefix_(std::move(channel_prefix)), strip_seconds_(strip_seconds) {}

void LiveViewModel::on_config(const std::string& config_text, const std::string& options_json) {
  const auto options = nlohmann::json::parse(options_json, nullptr, false);
  auto text = [&](const char* key) {
    if (!options.is_object() || !options.contains(key) || !options[key].is_string()) return std::string();
    return options[key].get<std::string>();
  };
  robot_ = text("robot");
  controller_ = text("controller");
  task_ = text("task");
  // The task section through the one reader of robot files (runtime::load_task_config);
  // it needs a file, so the logged text goes to a temporary one.
  char tmpl[] = "/tmp/backdrive-view-XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) return;
  close(fd);
  const std::filesystem::path file(tmpl);
  try {
    {
      std::ofstream out(file, std::ios::binary);
      out << config_text;
    }
    const runtime::TaskConfig tc = runtime::load_task_config(file);
    const analysis::ClockSpec& c = tc.clock;
    clock_task_ = task_ == "clock" || task_ == "therapy" || (task_.empty() && (tc.name == "clock" || tc.name == "therapy"));
    radius_ = c.radius;
    n_targets_ = c.targets;
    p2_direction_ = c.p2_direction;
    clockwise_ = c.order == analysis::ClockOrder::kClockwise;
    centre_given_ = c.centre_size > 0;
    if (centre_given_) centre_ = Vector2(c.centre[0], c.centre_size > 1 ? c.centre[1] : 0.0);
    have_config_ = true;
  } catch (const std::exception&) {
    have_config_ = true;  // a config the view cannot read for targets: the rest still shows
    clock_task_ = false;
  }
  std::error_code ec;
  std::filesystem::remove(file, ec);
  place_targets();
}

void LiveViewModel::place_targets() {
  targets_.clear();
  if (!have_config_ || !clock_task_ || !have_start_) return;  // the first state gives the task's axes (and P1 if not given)
  analysis::ClockSpec c;
  c.radius = radius_;
  c.targets = n_targets_;
  c.p2_direction = p2_direction_;
  c.order = clockwise_ ? analysis::ClockOrder::kClockwise : analysis::ClockOrder::kCounterclockwise;
  for (int i = 0; i <= n_targets_; ++i) {
    if (task_dim_ == 1) {
      const Vector<1> p = analysis::clock_point<1>(c, Vector<1>(centre_[0]), i);
      targets_.emplace_back(p[0], 0.0);
    } else {
      targets_.push_back(analysis::clock_point<2>(c, centre_, i));
    }
  }
}

bool LiveViewModel::on_message(const std::string& channel, const std::uint8_t* data, std::size_t size) {
  if (channel.size() <= prefix_.size() || channel.compare(0, prefix_.size(), prefix_) != 0) return false;
  const std::string base = channel.substr(prefix_.size());
  if (base == "BD_STATE") {
    backdrive_lcm::lcmt_robot_state m{};
    if (!decode(data, size, m)) return ++undecodable_, false;
    if (!std::isfinite(m.time_s)) return ++undecodable_, false;  // a time the charts cannot place
    ++states_;
    time_s_ = m.time_s;
    task_dim_ = m.num_task;
    hand_ = xy(m.x);
    reference_ = xy(m.x_ref);
    safe_mode_ = m.safe_mode;
    fault_bits_ = static_cast<std::uint32_t>(m.fault_bits);
    phase_ = m.phase;
    if (!have_start_) {
      have_start_ = true;
      path_lo_ = path_hi_ = hand_;
      if (!centre_given_) centre_ = hand_;  // the clock's P1 is the handle's start (ClockTask::reset)
      place_targets();
    }
    path_lo_ = path_lo_.cwiseMin(hand_);
    path_hi_ = path_hi_.cwiseMax(hand_);
    StripSample s;
    s.time_s = m.time_s;
    s.force_N = norm(m.force_world);
    s.stiffness = m.stiffness.empty() ? 0.0 : m.stiffness[0];
    s.support_N = norm(m.support_force);
    strip_.push_back(s);
    while (!strip_.empty() && (strip_.front().time_s < m.time_s - strip_seconds_ || strip_.size() > kMaxStrip)) {
      strip_.pop_front();  // a window of run time, and never more than kMaxStrip samples (a clock that went back)
    }
    return true;
  }
  if (base == "BD_EVENT") {
    backdrive_lcm::lcmt_event m{};
    if (!decode(data, size, m)) return ++undecodable_, false;
    if (m.type == 3) {  // target
      current_target_ = m.code;
      target_position_ = Vector2(m.value[0], task_dim_ == 1 ? 0.0 : m.value[1]);
    }
    if ((m.type != 8 && m.type != 3) || m.code == 5 || m.code == 6) {  // all but the targets and per-move task events
      char line[160];
      std::snprintf(line, sizeof line, "%8.3f s  %s: %s", m.time_s, m.name.c_str(), m.text.c_str());
      events_.emplace_back(line);
      while (events_.size() > 12) events_.pop_front();
    }
    return true;
  }
  if (base == "BD_GAME") {
    backdrive_lcm::lcmt_game m{};
    if (!decode(data, size, m)) return ++undecodable_, false;
    GameScores g;
    g.game = m.game;
    g.games = m.games;
    g.time_s = m.time_s;
    g.t_m_s = m.t_m_s;
    g.k_N_per_m = m.k_N_per_m;
    g.t_m_after_s = m.t_m_after_s;
    g.k_after_N_per_m = m.k_after_N_per_m;
    g.initiation = m.initiation;
    g.moving = m.moving;
    g.aiming = m.aiming;
    g.reaching = m.reaching;
    games_.push_back(g);
    if (games_.size() > kMaxGames) games_.erase(games_.begin());
    return true;
  }
  if (base == "BD_LOOP_STATS") {
    backdrive_lcm::lcmt_loop_stats m{};
    if (!decode(data, size, m)) return ++undecodable_, false;
    latency_max_us_ = m.wakeup_latency_max_us;
    latency_p999_us_ = m.wakeup_latency_p999_us;
    overruns_ = m.overruns;
    missed_ticks_ = m.missed_ticks;
    telemetry_dropped_ = m.telemetry_dropped;
    return true;
  }
  if (base == "BD_CONFIG") {
    backdrive_lcm::lcmt_config m{};
    if (!decode(data, size, m)) return ++undecodable_, false;
    on_config(m.config_text, m.options_json);
    return true;
  }
  return false;
}

void LiveViewModel::bounds(Vector2& lo, Vector2& hi) const noexcept {
  lo = path_lo_;
  hi = path_hi_;
  for (const Vector2& p : targets_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double span = std::max({hi[0] - lo[0], hi[1] - lo[1], 0.05});
  const Vector2 pad = Vector2::Constant(0.15 * span + 0.02);
  lo -= pad;
  hi += pad;
}

const GameScores* LiveViewModel::scores_to_show(double show_s) const noexcept {
  if (games_.empty()) return nullptr;
  const GameScores& g = games_.back();
  const bool milestone = g.game % 5 == 0 || (g.games > 0 && g.game == g.games);
  if (!milestone || time_s_ < g.time_s || time_s_ > g.time_s + show_s) return nullptr;
  return &g;
}

}  // namespace backdrive::tools
