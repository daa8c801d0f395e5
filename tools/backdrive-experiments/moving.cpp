// moving-target (002 §4, Fig. 11): the minimal-intervention controller with a
// target that moves along a spline through via points, on 000's MIT-MANUS
// (robots/manus_000.yaml as shipped: its sensing, one tick of command latency,
// the plant that differs from the model, the supervisor, the law's
// controller.mic map).
//
// The path (runtime::PathTask): from 7 cm left of the clock's centre P1 over
// an arch 6 cm high to 7 cm right of it (Catmull-Rom through the three
// points), the target moving along it in 3 s on a minimum-jerk time law. The
// patient (mic-active's capable patient, hal::sim::ActivePatient, 15 N, in
// step with the target: 3 s, pulling toward its intent with 100 N/m) reaches
// for the path's END on its own straight line: its own path, not the arch.
//   - small d_r (2 mm everywhere): the reference sphere travels with the
//     target and the controller holds the hand to the path. path_rms_mm_small_dr:
//     RMS of the hand's distance to the path (the plant's handle, over the 3 s),
//     below 5 mm; reached_end_mm: and it did travel it (within 5 mm of the
//     end 0.5 s after the target arrived).
//   - large d_r (40 mm on straight stretches, less where the path curves):
//     the patient keeps more of its own path. path_rms_mm_large_dr: larger
//     (at least twice the small one's).
//   - via points (the same three points as successive reaching targets): the
//     law blends its force at each switch. max_force_rate_N_per_s: the largest
//     rate of change of the motors' force at the handle within 50 ms after a
//     switch, below 1000 N/s; the same run with the blend off
//     (switch_blend_s 0) is shown beside it.

#include "experiments.hpp"

#include "backdrive/analysis/clock.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/runtime/path_task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace backdrive::experiments {

namespace {

using robots::FiveBar;
using MRig = Rig<FiveBar>;
using Path = runtime::PathTask<2, 2>;

constexpr double kDuration_s = 3.0;
constexpr double kSmallLead_m = 0.002;
constexpr double kLargeLead_m = 0.04;
constexpr double kRateWindow_s = 0.05;
constexpr double kMaxRate_N_per_s = 1000.0;
constexpr double kPatientStiffness = 100.0;  // N/m toward its own line (mic-active's patient: 300)

Path::Params path_params(const MRig& rig, bool continuous, double lead_max, double lead_min) {
  const Vector2 c = analysis::clock_centre<2>(rig.file.task.clock);
  Path::Params p;
  p.via = {c + Vector2(-0.07, 0.0), c + Vector2(0.0, 0.06), c + Vector2(0.07, 0.0)};
  p.duration_s = kDuration_s;
  p.continuous = continuous;
  p.lead_max_m = lead_max;
  p.lead_min_m = lead_min;
  p.curvature_radius_m = 0.1;
  return p;
}

struct PathRun {
  double path_rms_m = 0.0;
  double max_path_m = 0.0;
  double max_rate_after_switch = 0.0;  // [N/s]
  double max_rate_elsewhere = 0.0;     // [N/s]
  double min_lead_m = std::numeric_limits<double>::infinity(), max_lead_m = 0.0;
  double final_distance_m = 0.0;
  bool safe_mode = false;
};

/// mic-active's capable patient (15 N), taking as long as the target: its own straight line to the end, in
/// step with the path, pulled toward with `stiffness` [N/m].
hal::sim::ActivePatient<2>::Params own_path_patient(double stiffness = kPatientStiffness) {
  auto pp = capable_patient();
  pp.onset_delay_s = 0.0;
  pp.movement_duration_s = kDuration_s;
  pp.stiffness = stiffness;
  return pp;
}

PathRun run_path(MRig& rig, const Path::Params& pp, std::unique_ptr<hal::sim::Environment<2>> env,
                 const std::vector<std::pair<std::string, std::string>>& set = {}) {
  Path task(pp);
  MRig::Run run;
  run.law = "mic";
  run.set = set;
  run.environment = std::move(env);
  run.start = rig.at(pp.via.front());
  run.seconds = kDuration_s + 0.5;
  run.task = &task;
  PathRun r;
  double sq = 0.0;
  int n = 0;
  Vector2 f_prev = Vector2::Zero();
  bool primed = false;
  const double dt = 1.0 / rig.file.loop.rate_hz;
  std::vector<double> switches;
  for (std::size_t i = 2; i < pp.via.size(); ++i) switches.push_back(task.switch_time(i));
  const auto out = rig.run(run, [&](const MRig::View& v, const MRig::Device& d) {
    const double t = v.input.time_s;
    const Vector2 x = d.plant().handle().position;
    if (t <= kDuration_s) {
      const double e = task.distance_to_path(x);
      sq += e * e;
      ++n;
      r.max_path_m = std::max(r.max_path_m, e);
      if (v.input.move.moving_target) {
        r.min_lead_m = std::min(r.min_lead_m, v.input.move.lead_distance_m);
        r.max_lead_m = std::max(r.max_lead_m, v.input.move.lead_distance_m);
      }
    }
    const Vector2 f = controllers::endpoint_force(rig.model, d.plant().state().position, d.plant().motor_torque());
    if (primed) {
      const double rate = (f - f_prev).norm() / dt;
      bool near_switch = false;
      for (double s : switches) near_switch = near_switch || (t >= s && t < s + kRateWindow_s);
      if (near_switch) r.max_rate_after_switch = std::max(r.max_rate_after_switch, rate);
      else r.max_rate_elsewhere = std::max(r.max_rate_elsewhere, rate);
    }
    f_prev = f;
    primed = true;
    r.final_distance_m = (x - pp.via.back()).norm();
  });
  r.path_rms_m = n > 0 ? std::sqrt(sq / n) : std::numeric_limits<double>::quiet_NaN();
  r.safe_mode = out.safe_mode;
  return r;
}

}  // namespace

Result run_moving_target(const Options& o) {
  Result r;
  r.experiment = "moving-target";
  MRig rig(o.robots_dir / "manus_000.yaml", o.seed);
  r.conditions = rig.conditions();
  json task;
  task["path"] = "Catmull-Rom through P1 + (-7, 0), (0, 6), (7, 0) cm; the target moves along it in 3 s (minimum jerk)";
  task["lead"] = "d_r = d_min + (d_max - d_min) / (1 + R_c kappa), R_c = 0.1 m";
  task["small_lead_m"] = kSmallLead_m;
  task["large_lead_m"] = kLargeLead_m;
  r.conditions["task"] = task;
  r.conditions["patient"] = patient_conditions(own_path_patient());
  r.conditions["via_patient"] = patient_conditions(hal::sim::PassiveArm<2>::Params{});
  r.conditions["patient_target"] = "the path's end (continuous) or each via point in turn (discrete): its own path";

  auto patient = [&](double stiffness) {
    auto e = std::make_unique<hal::sim::ActivePatient<2>>(own_path_patient(stiffness));
    e->reset(o.seed);
    return e;
  };
  const PathRun small = run_path(rig, path_params(rig, true, kSmallLead_m, kSmallLead_m), patient(kPatientStiffness));
  const PathRun large =
      run_path(rig, path_params(rig, true, kLargeLead_m, 0.25 * kLargeLead_m), patient(kPatientStiffness));
  // For context (not checked): a patient pulling three times as hard toward its own line, and a passive arm.
  const PathRun small_strong = run_path(rig, path_params(rig, true, kSmallLead_m, kSmallLead_m), patient(300.0));
  const PathRun small_passive = run_path(rig, path_params(rig, true, kSmallLead_m, kSmallLead_m),
                                         std::make_unique<hal::sim::PassiveArm<2>>(hal::sim::PassiveArm<2>::Params{}));
  hal::sim::PassiveArm<2>::Params arm;  // mic-passive's arm: carried through the via points, lagging
  const PathRun via = run_path(rig, path_params(rig, false, 0.0, 0.0), std::make_unique<hal::sim::PassiveArm<2>>(arm));
  const PathRun via_step = run_path(rig, path_params(rig, false, 0.0, 0.0),
                                    std::make_unique<hal::sim::PassiveArm<2>>(arm), {{"mic.switch_blend_s", "0"}});
  r.notes.push_back(fmt("path length %.3f m; small d_r: RMS %.2f mm, largest %.2f mm from the path",
                        Path(path_params(rig, true, 0.0, 0.0)).length(), 1e3 * small.path_rms_m,
                        1e3 * small.max_path_m));
  r.notes.push_back(fmt("small d_r: 0.5 s after the target arrived the hand is %.1f mm from the end; the motors' "
                        "force changed at up to %.0f N/s",
                        1e3 * small.final_distance_m, small.max_rate_elsewhere));
  r.notes.push_back(fmt("large d_r (%.1f to %.1f mm along the path): RMS %.2f mm", 1e3 * large.min_lead_m,
                        1e3 * large.max_lead_m, 1e3 * large.path_rms_m) +
                    fmt(", largest %.2f mm; at the end the hand is %.1f mm from it", 1e3 * large.max_path_m,
                        1e3 * large.final_distance_m));
  r.notes.push_back(fmt("small d_r, for context (not checked): a patient pulling with 300 N/m toward its line "
                        "%.2f mm RMS; a passive arm %.2f mm",
                        1e3 * small_strong.path_rms_m, 1e3 * small_passive.path_rms_m));
  r.notes.push_back(fmt("via points: the motors' force changes at up to %.0f N/s within 50 ms of a switch (%.0f N/s "
                        "elsewhere); with the blend off %.0f N/s",
                        via.max_rate_after_switch, via.max_rate_elsewhere, via_step.max_rate_after_switch));
  r.checks.push_back(at_most("path_rms_mm_small_dr", 1e3 * small.path_rms_m, 5.0,
                             "issue 8 / 002 Fig. 11: with d_r near zero the hand follows the path (RMS distance of "
                             "the plant's handle to the path) [mm]"));
  r.checks.push_back(at_most("reached_end_mm", 1e3 * small.final_distance_m, 5.0,
                             "the hand did travel the path: with the small d_r it ends within 5 mm of the path's end "
                             "0.5 s after the target (the plant's handle) [mm]"));
  r.checks.push_back(at_least("path_rms_mm_large_dr", 1e3 * large.path_rms_m, 2.0 * 1e3 * small.path_rms_m,
                              "002 Fig. 11: a larger d_r leaves the patient more of its own path (at least twice "
                              "the small d_r's RMS) [mm]"));
  r.checks.push_back(at_most("max_force_rate_N_per_s", via.max_rate_after_switch, kMaxRate_N_per_s,
                             "002 §4: via points need the force smoothed at each switch; the largest rate of the "
                             "motors' force within 50 ms of a switch [N/s]"));
  r.checks.push_back(no_safe_stop(int(small.safe_mode) + int(large.safe_mode) + int(via.safe_mode)));
  return r;
}

}  // namespace backdrive::experiments
