// weight-support (002 eq. 18-21): the minimal-intervention controller's
// adaptive arm-weight support on MIT-MANUS with the vertical module
// (robots/manus_vertical.yaml as shipped: its sim: section's sensing, one tick
// of command latency, a plant 5 % heavier than the model with less friction
// and a Stribeck peak the model lacks, so the law's gravity compensation of
// the robot itself is short by 5 %; the loop's estimator; the controller.safety
// supervisor; the law's controller.mic map with weight_support: true).
//
// The patient (hal::sim::ActivePatient<3>, mic-active's capable patient in
// 3-D, stronger and slower for the heavier handle: 30 N, 1.5 s) plays the file's clock task, P1 -> P2 -> P1 -> P3 ..., each move
// t_m = 2 s and a 0.5 s rest, in the horizontal plane of the clock's centre.
// Its arm weighs W = 30 N at the handle and it carries only c of it; the plant
// applies (1 - c)·W downward at the handle.
//   - weak: c = 0.6 throughout. support_fraction: the robot's upward force on
//     the arm, as a share of W, settles at the missing 0.4 (within ±0.04) over
//     repeated reaches.
//   - recovering: c = 0.6 at the first move and the gap to carrying it all
//     shrinks by 30 % with every move. support_decays: the support falls
//     toward zero.
// What is measured comes from the plant, not from the law: the robot's upward
// force on the arm is minus the vertical force the patient's hand applies to
// the handle (the plant's environment force; its mean over a move, in which the
// handle starts and ends at rest, is what the robot carries of the arm's weight
// whatever the law thinks the robot itself weighs). The law's own F_g (the z
// part of BD_STATE's support_force) is shown beside it.

#include "experiments.hpp"

#include "backdrive/controllers/law_support.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace backdrive::experiments {

namespace {

using robots::ManusVertical;
using WRig = Rig<ManusVertical>;
using Clock = runtime::ClockTask<3, 3>;
using Patient = hal::sim::ActivePatient<3>;

constexpr double kMoveTime_s = 2.0;
constexpr double kRest_s = 0.5;
constexpr int kMoves = 16;            // 2 games of the 8-target clock
constexpr int kSettled = 4;           // the support over the last 4 moves
constexpr double kArmWeight_N = 30.0;
constexpr double kCarried = 0.6;      // issue 8: a patient who carries 60 % of the arm's weight
constexpr double kRecovery = 0.3;     // the recovering patient: 30 % of the gap closed per move

struct PerMove {
  std::vector<double> robot_share;    // mean upward force of the robot on the arm / W, per move (the plant)
  std::vector<double> missing_share;  // 1 − c_k of the patient during the move (the patient's truth)
  std::vector<double> law_share;      // the z part of the law's support_force at the move's end / W
  double max_force_N = 0.0;
  bool safe_mode = false;
  double settled_robot() const { return tail_mean(robot_share); }
  double settled_missing() const { return tail_mean(missing_share); }
  static double tail_mean(const std::vector<double>& v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    const std::size_t n = std::min<std::size_t>(kSettled, v.size());
    double s = 0.0;
    for (std::size_t i = v.size() - n; i < v.size(); ++i) s += v[i];
    return s / static_cast<double>(n);
  }
};

/// mic-active's capable patient in 3-D, but stronger and slower (30 N, 1.5 s after a
/// 0.1 s onset): the handle here carries the 7.7 kg module, about 12 kg, which
/// 15 N in 0.8 s would throw past the target.
Patient::Params weak_patient(double recovery) {
  Patient::Params pp = capable_patient<3>();
  pp.strength_N = 30.0;
  pp.movement_duration_s = 1.5;
  pp.arm_weight_N = kArmWeight_N;
  pp.carried_fraction = kCarried;
  pp.recovery_per_move = recovery;
  return pp;
}

PerMove run_reaches(WRig& rig, const Patient::Params& pp, std::uint64_t seed) {
  analysis::ClockSpec spec = rig.file.task.clock;  // the file's centre, radius and targets
  spec.move_time_s = kMoveTime_s;
  spec.dwell_time_s = kRest_s;
  spec.reach_timeout_s = 0.0;
  Clock task(spec);
  task.set_max_moves(kMoves);
  const Vector3 centre = analysis::clock_centre<3>(spec);
  auto patient = std::make_unique<Patient>(pp);
  patient->reset(seed);
  WRig::Run run;
  run.law = "mic";
  run.environment = std::move(patient);
  run.start = rig.at(centre);
  run.seconds = (kMoves + 1) * (kMoveTime_s + kRest_s) + 0.5;  // the moves, and one more move's time to spare
  run.task = &task;
  PerMove m;
  std::int64_t number = -2;
  double sum_up = 0.0, sum_missing = 0.0, last_law = 0.0;
  int ticks = 0;
  const auto close_move = [&] {
    if (number >= 0 && ticks > 0) {
      m.robot_share.push_back(sum_up / ticks / kArmWeight_N);
      m.missing_share.push_back(sum_missing / ticks / kArmWeight_N);
      m.law_share.push_back(last_law / kArmWeight_N);
    }
    sum_up = sum_missing = 0.0;
    ticks = 0;
  };
  const auto out = rig.run(run, [&](const WRig::View& v, const WRig::Device& d) {
    const std::int64_t now = task.move().number;
    if (now != number) {
      close_move();
      number = now;
    }
    if (number < 0 || task.stopped()) return;
    const auto& env = static_cast<const Patient&>(d.environment());
    sum_up += -d.plant().last_force_env_world()[2];  // the robot's upward force on the arm (the plant)
    sum_missing += env.unsupported_weight_N();
    last_law = v.output.support_force[2];
    ++ticks;
    const Vector3 f_motor =
        controllers::endpoint_force(rig.model, d.plant().state().position, d.plant().motor_torque());
    m.max_force_N = std::max(m.max_force_N, f_motor.norm());
  });
  close_move();
  m.safe_mode = out.safe_mode;
  return m;
}

json law_conditions(const WRig& rig) {
  const auto law = controllers::MinimalIntervention<ManusVertical>::Params::from_config(rig.file.controller);
  json c;
  c["weight_support"] = law.weight.enabled;
  c["weight_stiffness"] = law.weight.stiffness;
  c["weight_damping"] = law.weight.damping;
  c["weight_gain"] = law.weight.gain;
  c["weight_decay"] = law.weight.decay;
  c["weight_max_N"] = law.weight.max;
  c["stiffness_gain"] = law.stiffness.gain;
  c["stiffness_decay"] = law.stiffness.decay;
  return c;
}

std::vector<double> move_numbers(std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = static_cast<double>(i + 1);
  return x;
}

}  // namespace

Result run_weight_support(const Options& o) {
  Result r;
  r.experiment = "weight-support";
  WRig rig(o.robots_dir / "manus_vertical.yaml", o.seed);
  r.conditions = rig.conditions();
  r.conditions["law"] = law_conditions(rig);
  json task;
  task["task"] = "clock (the file's task.clock geometry, horizontal), 16 moves";
  task["move_time_s"] = kMoveTime_s;
  task["rest_s"] = kRest_s;
  r.conditions["task"] = task;
  const Patient::Params weak = weak_patient(0.0), recovering = weak_patient(kRecovery);
  r.conditions["weak_patient"] = patient_conditions<3>(weak);
  r.conditions["recovering_patient"] = patient_conditions<3>(recovering);

  const PerMove w = run_reaches(rig, weak, o.seed);
  const PerMove rec = run_reaches(rig, recovering, o.seed);
  if (w.robot_share.size() < kSettled || rec.robot_share.size() < kSettled) {
    r.notes.push_back("a run finished fewer moves than the settling window");
    r.checks.push_back(at_least("moves", double(std::min(w.robot_share.size(), rec.robot_share.size())),
                                kSettled, "moves measured"));
    return r;
  }
  const double peak_rec = *std::max_element(rec.robot_share.begin(), rec.robot_share.end());
  r.notes.push_back(fmt("weak patient (carries %.0f %% of W = %.0f N): the robot carries, per move, ", 100 * kCarried,
                        kArmWeight_N) +
                    fmt("%.3f (move 1), %.3f (move 4), %.3f (last 4 moves) of W", w.robot_share.front(),
                        w.robot_share[3], w.settled_robot()));
  r.notes.push_back(fmt("the z part of the law's support_force (F_g and the axial support's, as applied) at the moves' "
                        "end: %.3f of W over the last 4 moves (it also carries the %.0f %% of the robot's own weight "
                        "its model lacks); the motors' force peaked at %.1f N",
                        PerMove::tail_mean(w.law_share), 100.0 * (rig.params.plant.mass_scale - 1.0), w.max_force_N));
  r.notes.push_back(fmt("recovering patient: missing share %.3f at move 1, %.4f at the last; the robot carried %.3f ",
                        rec.missing_share.front(), rec.missing_share.back(), peak_rec) +
                    fmt("at most, %.4f over the last 4 moves", rec.settled_robot()));
  if (o.plot) {
    Plot p;
    p.title = "adaptive arm-weight support (002 eq. 18-21), MIT-MANUS with the vertical module";
    p.xlabel = "move";
    p.ylabel = "share of the arm's weight";
    const auto x = move_numbers(w.robot_share.size());
    const auto xr = move_numbers(rec.robot_share.size());
    p.series.push_back({"weak: missing (1 - c)", x, w.missing_share, "#888888", 1.5, "6,4"});
    p.series.push_back({"weak: carried by the robot (the plant)", x, w.robot_share, "#000000", 1.5, ""});
    p.series.push_back({"recovering: missing (1 - c_k)", xr, rec.missing_share, "#d08080", 1.5, "6,4"});
    p.series.push_back({"recovering: carried by the robot", xr, rec.robot_share, "#c00000", 1.5, ""});
    r.plot = p;
  }
  r.checks.push_back(within("support_fraction", w.settled_robot(), w.settled_missing(), 0.04,
                            "002 eq. (18)-(21): the support settles at the share of the arm's weight the patient "
                            "cannot carry (1 - 0.6); the robot's mean upward force on the arm over each of the last "
                            "4 moves, from the plant, over W"));
  r.checks.push_back(at_least("support_rises_first", peak_rec, 0.5 * rec.missing_share.front(),
                              "the recovering patient's support first rises to what it misses: the robot's largest "
                              "per-move share, at least half the share the patient misses in its first move"));
  r.checks.push_back(at_most("support_decays", rec.settled_robot(), 0.1 * peak_rec,
                             "002 eq. (21): eta_g lowers the support as the patient recovers; the robot's share over "
                             "the last 4 moves, at most a tenth of its largest per-move share"));
  r.checks.push_back(no_safe_stop(int(w.safe_mode) + int(rec.safe_mode)));
  return r;
}

}  // namespace backdrive::experiments
