// mic-passive (002 Fig. 9-10, the passive case): the minimal-intervention
// controller on 000's MIT-MANUS (robots/manus_000.yaml as shipped: its sim:
// section's sensing, one tick of command latency, a plant 5 % heavier than the
// model with less Coulomb friction and a Stribeck peak the model lacks; the
// loop's estimator; the controller.safety supervisor; the law's controller.mic
// map) carries a passive arm (hal::sim::PassiveArm: 2 kg, 1000 N/m / 20 N·s/m
// coupling, a 50 N/m / 5 N·s/m pull back to where it started) on one move of
// the clock task, P1 → P2 (14 cm), t_f − t₀ = 2 s.
//
// What is measured comes from the plant, not from the law:
//   - the hand's distance to the target, d_h, from the plant's true handle;
//   - the reference distance d_r, recomputed here from 002 eq. (13) with the
//     move's own start (the first tick the task presents the move, when the law
//     starts its reference) and d₀ the true distance then;
//   - the force the robot applies, the plant's motor torque (after the latency
//     and the current loop) through J⁻ᵀ at the true q, split along ψ_z (from
//     the true hand toward the target) and across it.
// Checks (issue 8): reached (d_h ≤ 5 mm at t_f + 1 s), perp_force_ratio (rms
// across over rms along, < 0.1, while the robot supports: d_h > 5 mm) and
// lag_ok (d_h ≥ d_r − 1 mm throughout: the controller never pulls the hand
// ahead of the reference).
//
// mic-perturbed (002 Fig. 7): a patient as fast as the reference, on the
// straight line, pushed across it early in the move (ActivePatient's push):
// restoring_correlation (|Pearson r| of the hand's displacement off the line
// and the motors' force across ψ_z, below 0.2: the controller does not pull
// the hand back to the line), with the back-wall channel as the control whose
// side walls do (r below −0.5), distance_tracking_rms_mm (d_h against eq. (13)'s
// d_r, below 10 mm) and reached.
//
// mic-active (002 Fig. 9-10, the active case): the same move with a patient
// faster than the reference (hal::sim::ActivePatient, 15 N, reaching P2 in
// 0.8 s after a 0.1 s onset, t_f − t₀ = 2 s): support_force_rms_N (the
// motors' force along ψ_z while the hand is ahead of the reference, d_h < d_r,
// below 0.5 N: the law leaves a patient who performs well alone) and
// reached_early (the hand within the clock's hit radius before t_f).

#include "experiments.hpp"

#include "backdrive/analysis/clock.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"
#include "backdrive/trajectory/min_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace backdrive::experiments {

namespace {

using robots::FiveBar;
using MRig = Rig<FiveBar>;
using Clock = runtime::ClockTask<2, 2>;

constexpr double kMoveTime_s = 2.0;
constexpr double kAfter_s = 1.0;      // measured until t_f + 1 s
constexpr double kReach_m = 0.005;    // issue 8: within 5 mm of the target

struct MoveRun {
  double t0_s = std::numeric_limits<double>::quiet_NaN();
  double d0_m = 0.0;
  double final_distance_m = 0.0;
  double min_lag_m = std::numeric_limits<double>::infinity();  // min (d_h − d_r)
  double along_sq = 0.0, across_sq = 0.0;
  int support_ticks = 0;
  double max_force_N = 0.0;
  double ahead_along_sq = 0.0;  // the motors' force along ψ_z while d_h < d_r
  int ahead_ticks = 0;
  double reach_s = std::numeric_limits<double>::infinity();  // first d_h ≤ the hit radius, after t₀
  bool safe_mode = false;
  std::vector<double> t, d_hand, d_ref;
  std::vector<double> k_law;  // trace of ControlOutput::stiffness: eq. (17)'s K_x before this tick's update
  // across the straight line P1 -> P2 (signed along its normal n): the hand's
  // displacement from the line, and the motors' force across ψ_z projected on n
  std::vector<double> perp_disp, perp_force;
  double ratio() const { return along_sq > 0.0 ? std::sqrt(across_sq / along_sq) : 0.0; }
  double ahead_rms_N() const { return ahead_ticks > 0 ? std::sqrt(ahead_along_sq / ahead_ticks) : 0.0; }
};

analysis::ClockSpec one_move_spec(const MRig& rig) {
  analysis::ClockSpec spec = rig.file.task.clock;  // the file's centre, radius and targets (P1 → P2)
  spec.move_time_s = kMoveTime_s;
  spec.reach_timeout_s = 0.0;
  spec.dwell_time_s = 100.0;  // one move: the rest outlasts the run
  return spec;
}

MoveRun run_move(MRig& rig, std::unique_ptr<hal::sim::Environment<2>> env, const std::string& law = "mic") {
  const analysis::ClockSpec spec = one_move_spec(rig);
  Clock task(spec);
  const Vector2 centre = analysis::clock_centre<2>(spec);
  const Vector2 target = analysis::clock_point<2>(spec, centre, 1);
  const Vector2 line = (target - centre).normalized();
  const Vector2 normal(-line.y(), line.x());
  MRig::Run run;
  run.law = law;
  run.environment = std::move(env);
  run.start = rig.at(centre);
  run.seconds = kMoveTime_s + kAfter_s + 0.05;
  run.task = &task;
  MoveRun m;
  // The tick that runs starts where the plant was at the previous call; the first starts at P1.
  Vector2 prev_true = centre;
  const auto out = rig.run(run, [&](const MRig::View& v, const MRig::Device& d) {
    const Vector2 p_now = d.plant().handle().position;
    if (v.input.move.active) {
      // The tick that just ran started where the plant was at the previous call.
      const double t = v.input.time_s;
      const double d_h = (target - prev_true).norm();
      if (!std::isfinite(m.t0_s)) {
        m.t0_s = t;
        m.d0_m = d_h;
      }
      if (t <= m.t0_s + kMoveTime_s + kAfter_s) {
        const MinJerkProfile prof = min_jerk_profile((t - m.t0_s) / kMoveTime_s);
        const double d_r = m.d0_m * (1.0 - prof.s);  // 002 eq. (13)
        m.min_lag_m = std::min(m.min_lag_m, d_h - d_r);
        const Vector2 f_motor =
            controllers::endpoint_force(rig.model, d.plant().state().position, d.plant().motor_torque());
        m.max_force_N = std::max(m.max_force_N, f_motor.norm());
        if (d_h <= spec.hit_radius_m && !std::isfinite(m.reach_s)) m.reach_s = t - m.t0_s;
        const Vector2 psi_z = d_h > 0.0 ? Vector2((target - prev_true) / d_h) : line;
        m.perp_disp.push_back((prev_true - centre).dot(normal));
        m.perp_force.push_back((f_motor - f_motor.dot(psi_z) * psi_z).dot(normal));
        if (d_h > kReach_m) {
          const double along = f_motor.dot(psi_z);
          m.along_sq += along * along;
          m.across_sq += (f_motor - along * psi_z).squaredNorm();
          ++m.support_ticks;
          if (d_h < d_r) {
            m.ahead_along_sq += along * along;
            ++m.ahead_ticks;
          }
        }
        m.t.push_back(t - m.t0_s);
        m.d_hand.push_back(d_h);
        m.d_ref.push_back(d_r);
        m.k_law.push_back(v.output.stiffness.sum());
        m.final_distance_m = (p_now - target).norm();  // at the tick's end: t_f + 1 s on the last
      }
    }
    prev_true = p_now;
  });
  m.safe_mode = out.safe_mode;
  return m;
}

/// The rig's conditions, the move and the file's controller.mic map in r.conditions; the map.
controllers::MinimalIntervention<FiveBar>::Params add_conditions(Result& r, const MRig& rig) {
  r.conditions = rig.conditions();
  const auto law = controllers::MinimalIntervention<FiveBar>::Params::from_config(rig.file.controller);
  json task;
  task["task"] = "clock, one move P1 -> P2 (the file's task.clock geometry)";
  task["move_time_s"] = kMoveTime_s;
  r.conditions["task"] = task;
  json c;
  c["reference"] = law.reference == controllers::mic::ReferenceForm::kFeedForward ? "feedforward" : "feedback";
  c["damping_along"] = law.damping.along;
  c["damping_across"] = law.damping.across;
  c["damping_ahead"] = law.damping.ahead;
  c["damping_ratio"] = law.damping_ratio;
  c["stiffness_initial"] = law.stiffness.initial;
  c["stiffness_gain"] = law.stiffness.gain;
  c["stiffness_decay"] = law.stiffness.decay;
  c["stiffness_epsilon_m"] = law.stiffness.epsilon;
  c["stiffness_max"] = law.stiffness.max;
  r.conditions["law"] = c;
  return law;
}

}  // namespace

Result run_mic_passive(const Options& o) {
  Result r;
  r.experiment = "mic-passive";
  MRig rig(o.robots_dir / "manus_000.yaml", o.seed);
  add_conditions(r, rig);
  hal::sim::PassiveArm<2>::Params arm;  // 2 kg, 1000 N/m and 20 N·s/m coupling, 50 N/m and 5 N·s/m tone
  r.conditions["patient"] = patient_conditions(arm);

  const MoveRun m = run_move(rig, std::make_unique<hal::sim::PassiveArm<2>>(arm));
  r.notes.push_back(fmt("the move: P1 -> P2, d0 = %.3f m, t_f - t0 = %.1f s, from %.3f s", m.d0_m, kMoveTime_s,
                        m.t0_s));
  r.notes.push_back(fmt("at t_f + %.0f s the hand is %.2f mm from P2; min (d_h - d_r) over the run %.2f mm",
                        kAfter_s, 1e3 * m.final_distance_m, 1e3 * m.min_lag_m));
  r.notes.push_back(fmt("the motors' force: largest %.1f N; across psi_z over along it, rms %.3f (%.0f ticks farther "
                        "than 5 mm)",
                        m.max_force_N, m.ratio(), m.support_ticks));
  if (o.plot) {
    Plot p;
    p.title = "minimal-intervention controller, passive arm (002 Fig. 9-10)";
    p.xlabel = "t - t0 [s]";
    p.ylabel = "distance to the target [m]";
    p.series.push_back({"reference d_r (002 eq. 13)", m.t, m.d_ref, "#888888", 1.5, "6,4"});
    p.series.push_back({"hand d_h (the plant)", m.t, m.d_hand, "#000000", 1.5, ""});
    r.plot = p;
  }
  r.checks.push_back(at_most("reached", m.final_distance_m, kReach_m,
                             "issue 8: the passive arm within 5 mm of the target by t_f + 1 s (the plant's true "
                             "handle) [m]"));
  r.checks.push_back(at_most("perp_force_ratio", m.ratio(), 0.1,
                             "002 eq. (15): the support acts along psi_z (toward the target); rms of the motors' "
                             "force across psi_z over rms along it while the hand is farther than 5 mm"));
  r.checks.push_back(at_least("lag_ok", m.min_lag_m, -0.001,
                              "002 Fig. 2: the hand is brought to the sphere of radius d_r, not ahead of it; min "
                              "(d_h - d_r) over the move and 1 s after, d_r from eq. (13) [m], at least -1 mm"));
  r.checks.push_back(no_safe_stop(int(m.safe_mode)));
  return r;
}

Result run_mic_active(const Options& o) {
  Result r;
  r.experiment = "mic-active";
  MRig rig(o.robots_dir / "manus_000.yaml", o.seed);
  add_conditions(r, rig);
  const hal::sim::ActivePatient<2>::Params pp = capable_patient();  // channel's
  r.conditions["patient"] = patient_conditions(pp);
  auto patient = std::make_unique<hal::sim::ActivePatient<2>>(pp);
  patient->reset(o.seed);
  const MoveRun m = run_move(rig, std::move(patient));
  r.notes.push_back(fmt("the move: P1 -> P2, d0 = %.3f m, t_f - t0 = %.1f s, from %.3f s", m.d0_m, kMoveTime_s,
                        m.t0_s));
  r.notes.push_back(fmt("the patient reached P2 (within the hit radius) %.3f s after t0; ahead of the reference for "
                        "%.0f ticks, the motors' force along psi_z there rms %.4f N",
                        m.reach_s, m.ahead_ticks, m.ahead_rms_N()));
  r.notes.push_back(fmt("the motors' force: largest %.1f N; at t_f + 1 s the hand is %.2f mm from P2", m.max_force_N,
                        1e3 * m.final_distance_m));
  if (o.plot) {
    Plot p;
    p.title = "minimal-intervention controller, active patient (002 Fig. 9-10)";
    p.xlabel = "t - t0 [s]";
    p.ylabel = "distance to the target [m]";
    p.series.push_back({"reference d_r (002 eq. 13)", m.t, m.d_ref, "#888888", 1.5, "6,4"});
    p.series.push_back({"hand d_h (the plant)", m.t, m.d_hand, "#000000", 1.5, ""});
    r.plot = p;
  }
  r.checks.push_back(at_most("support_force_rms_N", m.ahead_ticks > 0 ? m.ahead_rms_N() : 1e9, 0.5,
                             "002 eq. (15): no support while the hand is ahead of the reference; rms of the motors' "
                             "force along psi_z (after the latency and the current loop, through J^-T at the true q) "
                             "while d_h < d_r [N] (no tick ahead: fails)"));
  r.checks.push_back(at_most("reached_early", m.reach_s, kMoveTime_s,
                             "002 Fig. 9-10: a patient faster than the reference reaches the target before t_f; the "
                             "first time the true hand is within the clock's hit radius, after t0 [s]"));
  r.checks.push_back(no_safe_stop(int(m.safe_mode)));
  return r;
}

namespace {

/// mic-perturbed's patient: as fast as the reference (2 s after a 0.1 s onset),
/// on the straight line (no drift), pushed across it 0.3 s after the onset:
/// 10 N peak, 0.25 s (docs/controllers/minimal_intervention.md: why not later).
hal::sim::ActivePatient<2>::Params pushed_patient() {
  hal::sim::ActivePatient<2>::Params pp = capable_patient();
  pp.movement_duration_s = kMoveTime_s;
  pp.drift_m = 0.0;
  pp.push_N = 10.0;
  pp.push_delay_s = 0.3;
  pp.push_duration_s = 0.25;
  return pp;
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return a.empty() ? 0.0 : std::sqrt(s / static_cast<double>(a.size()));
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (const double x : v) m = std::max(m, std::fabs(x));
  return m;
}

}  // namespace

Result run_mic_perturbed(const Options& o) {
  Result r;
  r.experiment = "mic-perturbed";
  MRig rig(o.robots_dir / "manus_000.yaml", o.seed);
  add_conditions(r, rig);
  const hal::sim::ActivePatient<2>::Params pp = pushed_patient();
  r.conditions["patient"] = patient_conditions(pp);
  r.conditions["control"] = "the same patient and push under the back-wall channel (controller.channel), whose side "
                            "walls do pull the hand back to the line";
  const auto run_with = [&](const std::string& law) {
    auto patient = std::make_unique<hal::sim::ActivePatient<2>>(pp);
    patient->reset(o.seed);
    return run_move(rig, std::move(patient), law);
  };
  const MoveRun m = run_with("mic");
  const MoveRun c = run_with("channel");
  const double r_mic = pearson(m.perp_disp, m.perp_force), r_channel = pearson(c.perp_disp, c.perp_force);
  const double track_mm = 1e3 * rms_difference(m.d_hand, m.d_ref);
  r.notes.push_back(fmt("the push moved the hand up to %.1f mm off the line P1 -> P2 (%.1f mm under the channel)",
                        1e3 * max_abs(m.perp_disp), 1e3 * max_abs(c.perp_disp)));
  r.notes.push_back(fmt("correlation of that displacement with the motors' force across psi_z: %.3f (mic), %.3f "
                        "(channel, the control)",
                        r_mic, r_channel));
  r.notes.push_back(fmt("d_h - d_r rms %.2f mm over the move and 1 s after; at t_f + 1 s the hand is %.2f mm from P2",
                        track_mm, 1e3 * m.final_distance_m));
  if (o.plot) {
    Plot p;
    p.title = "minimal-intervention controller, a push across the path (002 Fig. 7)";
    p.xlabel = "t - t0 [s]";
    p.ylabel = "m";
    p.series.push_back({"reference d_r (002 eq. 13)", m.t, m.d_ref, "#888888", 1.5, "6,4"});
    p.series.push_back({"hand d_h (the plant)", m.t, m.d_hand, "#000000", 1.5, ""});
    p.series.push_back({"hand off the line (mic)", m.t, m.perp_disp, "#c00000", 1.5, ""});
    p.series.push_back({"hand off the line (channel)", c.t, c.perp_disp, "#0060c0", 1.5, "3,3"});
    r.plot = p;
  }
  r.checks.push_back(at_most("restoring_correlation", std::fabs(r_mic), 0.2,
                             "002 Fig. 7: the controller does not pull the hand back to the line; |Pearson r| of the "
                             "hand's displacement off the line and the motors' force across psi_z (the plant), t0 to "
                             "t_f + 1 s"));
  r.checks.push_back(at_most("control_restoring_correlation", r_channel, -0.5,
                             "the measure discriminates: under the channel's side walls the same push gives a "
                             "restoring force (r strongly negative)"));
  r.checks.push_back(at_most("distance_tracking_rms_mm", track_mm, 10.0,
                             "issue 8: the hand's distance to the target (the plant) against eq. (13)'s reference, "
                             "rms over the move and 1 s after [mm]"));
  r.checks.push_back(at_most("reached", m.final_distance_m, kReach_m,
                             "issue 8: within 5 mm of the target by t_f + 1 s (the plant's true handle) [m]"));
  r.checks.push_back(no_safe_stop(int(m.safe_mode) + int(c.safe_mode)));
  return r;
}

namespace {

/// Eq. (17)'s K_x rate against the one the law shows, over ticks [a, b) of a run: the
/// prediction starts from the law's K at tick a and steps eq. (17) with the plant's
/// true lag d_h − d_r of each later tick (the law's output at tick k shows K_x(t_k),
/// which holds tick k's lag).
struct RateComparison {
  double measured = 0.0, predicted = 0.0;  // K(b) − K(a) [N/m]
  double ratio() const { return predicted != 0.0 ? measured / predicted : 0.0; }
};

RateComparison compare_rise(const MoveRun& m, std::size_t a, std::size_t b,
                            const controllers::mic::AdaptiveStiffnessParams& p, double dt) {
  RateComparison c;
  if (b <= a + 1 || b > m.k_law.size()) return c;
  double k = m.k_law[a];
  for (std::size_t i = a + 1; i < b; ++i) k = controllers::mic::adapt_stiffness(k, m.d_hand[i] - m.d_ref[i], dt, p);
  c.measured = m.k_law[b - 1] - m.k_law[a];
  c.predicted = k - m.k_law[a];
  return c;
}

/// The longest stretch of ticks with a condition, as [first, last + 1).
template <class Pred>
std::pair<std::size_t, std::size_t> longest_run(std::size_t n, Pred&& pred) {
  std::pair<std::size_t, std::size_t> best{0, 0};
  std::size_t start = 0;
  bool in = false;
  for (std::size_t i = 0; i <= n; ++i) {
    const bool ok = i < n && pred(i);
    if (ok && !in) start = i;
    if (!ok && in && i - start > best.second - best.first) best = {start, i};
    in = ok;
  }
  return best;
}

}  // namespace

Result run_mic_adaptive_stiffness(const Options& o) {
  Result r;
  r.experiment = "mic-adaptive-stiffness";
  MRig rig(o.robots_dir / "manus_000.yaml", o.seed);
  const auto law = add_conditions(r, rig);
  const double dt = 1.0 / rig.file.loop.rate_hz;
  r.conditions["runs"] = "mic-passive's passive arm (behind: K_x rises) and mic-active's patient (ahead: K_x decays)";
  hal::sim::PassiveArm<2>::Params arm;
  r.conditions["passive_patient"] = patient_conditions(arm);
  r.conditions["capable_patient"] = patient_conditions(capable_patient());

  // 1. behind: the passive arm, from t0 until K_x nears its bound or the hand nears the target
  const MoveRun behind = run_move(rig, std::make_unique<hal::sim::PassiveArm<2>>(arm));
  const double margin = law.stiffness.epsilon + 0.001;  // the law's estimate may differ from the truth by a tick
  const auto rise = longest_run(behind.k_law.size(), [&](std::size_t i) {
    return behind.d_hand[i] - behind.d_ref[i] > margin && behind.k_law[i] < 0.9 * law.stiffness.max;
  });
  const RateComparison up = compare_rise(behind, rise.first, rise.second, law.stiffness, dt);

  // 2. ahead: the faster patient, while it is well inside the reference sphere
  auto patient = std::make_unique<hal::sim::ActivePatient<2>>(capable_patient());
  patient->reset(o.seed);
  const MoveRun ahead = run_move(rig, std::move(patient));
  const auto fall = longest_run(ahead.k_law.size(), [&](std::size_t i) {
    return ahead.d_ref[i] - ahead.d_hand[i] > 0.001 && ahead.k_law[i] > 0.0;
  });
  double decay_measured = 0.0, decay_predicted = 0.0, fall_s = 0.0;
  if (fall.second > fall.first + 1) {
    const double k_a = ahead.k_law[fall.first], k_b = ahead.k_law[fall.second - 1];
    fall_s = ahead.t[fall.second - 1] - ahead.t[fall.first];
    decay_measured = fall_s > 0.0 && k_a > 0.0 && k_b > 0.0 ? -std::log(k_b / k_a) / fall_s : 0.0;
    decay_predicted = -std::log(1.0 - law.stiffness.decay * dt) / dt;  // 002 eq. (17): (1 − η_p) per tick
  }
  const double decay_ratio = decay_predicted > 0.0 ? decay_measured / decay_predicted : 0.0;

  if (behind.k_law.empty() || ahead.k_law.empty()) {
    r.notes.push_back("a run presented no move: nothing to compare");
    r.checks.push_back(at_least("k_rises_when_behind", 0.0, 1.0, "a run presented no move"));
    return r;
  }
  r.notes.push_back(fmt("behind (passive arm): %.3f s to %.3f s after t0, K_x %.0f N/m ->", behind.t[rise.first],
                        behind.t[rise.second > 0 ? rise.second - 1 : 0], behind.k_law[rise.first]) +
                    fmt(" %.0f N/m; eq. (17) on the true lag predicts a rise of %.1f N/m, the law rose %.1f N/m",
                        behind.k_law[rise.second > 0 ? rise.second - 1 : 0], up.predicted, up.measured));
  r.notes.push_back(fmt("ahead (faster patient): %.3f s for %.3f s, K_x decays at %.4f 1/s", ahead.t[fall.first],
                        fall_s, decay_measured) +
                    fmt("; eq. (17) with eta_p = %.2g per tick predicts %.4f 1/s", law.stiffness.decay * dt,
                        decay_predicted));
  r.checks.push_back(at_least("k_rises_when_behind", up.measured, 1.0,
                              "002 eq. (17): K_x grows while the hand lags the reference by more than epsilon; the "
                              "law's rise over the stretch [N/m]"));
  r.checks.push_back(within("k_rise_rate_ratio", up.ratio(), 1.0, 0.1,
                            "issue 8: the law's rise over eq. (17)'s, stepped with the plant's true lag from the "
                            "law's K_x at the stretch's start (10 %)"));
  r.checks.push_back(at_least("k_decays_when_ahead", fall_s > 0.0 ? ahead.k_law[fall.first] -
                                                                       ahead.k_law[fall.second - 1]
                                                                 : 0.0,
                              1e-6,
                              "002 eq. (17): K_x decays by (1 - eta_p) per tick while the hand is ahead; the law's "
                              "fall over the stretch [N/m]"));
  r.checks.push_back(within("k_decay_rate_ratio", decay_ratio, 1.0, 0.1,
                            "issue 8: the law's decay rate -ln(K_b/K_a)/T over eq. (17)'s -ln(1 - eta_p)/dt (10 %)"));
  r.checks.push_back(no_safe_stop(int(behind.safe_mode) + int(ahead.safe_mode)));
  return r;
}

}  // namespace backdrive::experiments
