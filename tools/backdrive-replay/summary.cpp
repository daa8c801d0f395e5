// backdrive-replay summary LOG [--json] [--reach-radius M]: the session in words.
// A move starts at each target event of the task stage (BD_EVENT "target") and
// lasts to the next one; it is "started" when the hand moved reach_radius
// towards the target and "reached" when the hand came within reach_radius of
// it; its time is the target event to the first reach.
#include "replay.hpp"

#include "backdrive/faults.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace backdrive::replay {

SessionSummary summarize(const Session& s, double reach_radius_m) {
  SessionSummary out;
  out.reach_radius_m = reach_radius_m;
  std::vector<const lcmt::lcmt_event*> targets;
  for (const auto& e : s.events) {
    if (e.type == 3) targets.push_back(&e);
    if (e.type == 5) out.fault_bits |= static_cast<std::uint32_t>(e.code);
    if (e.type == 2) out.ended = e.text;
  }
  if (!s.states.empty()) out.duration_s = s.states.back().time_s - s.states.front().time_s;
  std::size_t k = 0;  // the state index
  double move_time_sum = 0.0;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    const double t0 = targets[t]->time_s;
    const double t1 = t + 1 < targets.size() ? targets[t + 1]->time_s : 1e300;
    while (k < s.states.size() && s.states[k].time_s < t0) ++k;
    if (k >= s.states.size()) break;
    const auto& first = s.states[k];
    const int n = std::min<int>(first.num_task, 3);
    auto dist = [&](const lcmt::lcmt_robot_state& st) {
      double d2 = 0.0;
      for (int i = 0; i < n; ++i) {
        const double d = st.x[static_cast<std::size_t>(i)] - targets[t]->value[i];
        d2 += d * d;
      }
      return std::sqrt(d2);
    };
    const double d0 = dist(first);
    if (d0 <= reach_radius_m) continue;  // already there: not a move (a hold, the first target at the start)
    ++out.moves;
    bool started = false;
    bool reached = false;
    for (std::size_t j = k; j < s.states.size() && s.states[j].time_s < t1; ++j) {
      const double d = dist(s.states[j]);
      if (!started && d0 - d >= reach_radius_m) started = true;
      if (d <= reach_radius_m) {
        reached = true;
        move_time_sum += s.states[j].time_s - t0;
        break;
      }
    }
    out.moves_started += started ? 1 : 0;
    out.targets_reached += reached ? 1 : 0;
  }
  out.mean_move_time_s = out.targets_reached > 0 ? move_time_sum / static_cast<double>(out.targets_reached) : 0.0;
  for (const auto& st : s.states) {
    double f2 = 0.0;
    for (const double f : st.force_world) f2 += f * f;
    out.peak_force_N = std::max(out.peak_force_N, std::sqrt(f2));
    out.fault_bits |= static_cast<std::uint32_t>(st.fault_bits);
    if (st.safe_mode) out.safe_mode = true;
  }
  return out;
}

json summary_json(const SessionSummary& m) {
  json faults = json::array();
  for (const auto& f : kFaultTable) {
    if ((m.fault_bits & f.bit) != 0U) faults.push_back(f.name);
  }
  return {{"duration_s", m.duration_s},          {"moves", m.moves},
          {"moves_started", m.moves_started},    {"targets_reached", m.targets_reached},
          {"mean_move_time_s", m.mean_move_time_s}, {"peak_force_N", m.peak_force_N},
          {"faults", faults},                    {"safe_mode", m.safe_mode},
          {"ended", m.ended},                    {"reach_radius_m", m.reach_radius_m}};
}

std::string summary_text(const SessionSummary& m) {
  char b[512];
  std::string faults;
  for (const auto& f : kFaultTable) {
    if ((m.fault_bits & f.bit) != 0U) faults += (faults.empty() ? "" : ", ") + std::string(f.name);
  }
  std::snprintf(b, sizeof b,
                "%.1f s of session: %d moves, the patient started %d and reached %d targets (within %.0f mm); "
                "mean move time %.2f s; peak force on the handle %.1f N; faults: %s%s; ended: %s",
                m.duration_s, m.moves, m.moves_started, m.targets_reached, 1e3 * m.reach_radius_m, m.mean_move_time_s,
                m.peak_force_N, faults.empty() ? "none" : faults.c_str(), m.safe_mode ? " (safe stop)" : "",
                m.ended.empty() ? "(no stop event: killed?)" : m.ended.c_str());
  return b;
}

void add_summary(CLI::App& app) {
  auto log = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  auto radius = std::make_shared<double>(0.01);
  auto* cmd = app.add_subcommand("summary", "the session in words: moves started, targets reached, mean move time, peak force, faults");
  cmd->add_option("LOG", *log, "LCM log")->required();
  cmd->add_option("--reach-radius", *radius, "m: a target counts as reached within this distance")->capture_default_str();
  cmd->add_flag("--json", *as_json, "one JSON object on stdout");
  cmd->callback([log, as_json, radius] {
    if (!(*radius > 0.0)) throw ReplayError("--reach-radius must be > 0 m");
    const Session s = read_session(*log);
    if (s.states.empty()) throw ReplayError(*log + ": the log has no BD_STATE of this version of backdrive");
    const SessionSummary m = summarize(s, *radius);
    if (*as_json) {
      std::printf("%s\n", summary_json(m).dump().c_str());
    } else {
      std::printf("%s\n", summary_text(m).c_str());
    }
    warn_damage(*log, s.damage);
  });
}

}  // namespace backdrive::replay
