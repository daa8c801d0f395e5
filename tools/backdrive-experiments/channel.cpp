// channel (000 section III, eq. 8-10, Fig. 4): the back-wall minimum-jerk
// channel on 000's MIT-MANUS (robots/manus_000.yaml as shipped: its sim:
// section's sensing, one tick of command latency, a plant 5 % heavier than the
// model with less Coulomb friction and a Stribeck peak the model lacks; the
// loop's estimator; the controller.safety supervisor; the law's
// controller.channel map), with the clock task presenting one move, P1 → P2
// (14 cm towards the motor axis), that waits for the patient to initiate
// (40 % of the minimum-jerk peak speed, or 1 s) and then runs its
// minimum-jerk wall over t_m = 2 s. Two patients:
//
//   passive: hal::sim::PassiveArm (2 kg, 1000 N/m / 20 N·s/m coupling, a 50 N/m
//     / 5 N·s/m pull back to where it started: a flaccid arm with some tone);
//     no voluntary force, so the move starts on the initiation timeout and the
//     wall carries the hand: passive_lag_m, the largest x_wall − x (how far
//     behind the wall the hand is) from the wall's start to 1 s after it
//     arrives, and where the hand ends;
//   capable: hal::sim::ActivePatient reaching P2 in 0.8 s after a 0.1 s onset
//     (the wall takes 2 s): it initiates the move, leads the wall and reaches
//     the target before the wall does; while it is between the wall and the
//     target (x_wall ≤ x ≤ l_m, the plant's true position) the axial force the
//     robot commands, the tick's written torque through J⁻ᵀ at the estimated q,
//     is ~0, and so is the axial force of the plant's motors (their torque
//     through J⁻ᵀ at the true q, after the latency and the current loop).
//     What the hand feels there (the reaction of its force on the handle) is
//     the robot's inertia and friction, reported as a note.
//
// Time alignment: the observer runs after each tick with the plant advanced
// to the tick's end, i.e. the start of the next tick; the hand's true position
// is kept from one call to the next so that it is compared with the wall of
// the tick that starts at that instant.

#include "experiments.hpp"

#include "backdrive/analysis/clock.hpp"
#include "backdrive/controllers/channel.hpp"
#include "backdrive/controllers/law_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace backdrive::experiments {

namespace {

using robots::FiveBar;
using CRig = Rig<FiveBar>;
using Clock = runtime::ClockTask<2, 2>;
using Phase = Clock::Phase;

constexpr double kMoveTime_s = 2.0;
constexpr double kInitiationFraction = 0.4;
constexpr double kInitiationTimeout_s = 1.0;
constexpr double kHoldAfter_s = 1.0;  // measured after the wall arrives

struct MoveRun {
  // the slot frame
  Vector2 from = Vector2::Zero(), to = Vector2::Zero(), u = Vector2::Zero();
  double l_m = 0.0;
  // the task's record
  bool initiated = false, timed_out = false, reached = false;
  double wall_start_s = 0.0, reach_s = std::numeric_limits<double>::quiet_NaN();
  // measured
  double max_lag_m = 0.0;        // max x_wall − x once the wall moves
  double final_distance_m = 0.0; // |p − to| at the run's end
  double max_perp_m = 0.0;       // max |e|
  double commanded_sq = 0.0, motor_sq = 0.0, felt_sq = 0.0;
  int between_ticks = 0;
  double max_support_N = 0.0;    // the wall's push (ControlOutput::support_force), max
  bool safe_mode = false;
  std::uint32_t faults = 0;
  std::vector<double> t, x_hand, x_wall;  // for the plot
  double rms_commanded() const { return between_ticks > 0 ? std::sqrt(commanded_sq / between_ticks) : 0.0; }
  double rms_motor() const { return between_ticks > 0 ? std::sqrt(motor_sq / between_ticks) : 0.0; }
  double rms_felt() const { return between_ticks > 0 ? std::sqrt(felt_sq / between_ticks) : 0.0; }
};

analysis::ClockSpec one_move_spec(const CRig& rig) {
  analysis::ClockSpec spec = rig.file.task.clock;  // the file's centre, radius and targets (P1 → P2)
  spec.move_time_s = kMoveTime_s;
  spec.initiation_speed_fraction = kInitiationFraction;
  spec.initiation_timeout_s = kInitiationTimeout_s;
  spec.reach_timeout_s = 0.0;
  spec.dwell_time_s = 100.0;  // one move: the rest outlasts the run
  return spec;
}

MoveRun run_move(CRig& rig, std::unique_ptr<hal::sim::Environment<2>> env, double seconds) {
  const analysis::ClockSpec spec = one_move_spec(rig);
  Clock task(spec);
  const Vector2 centre = analysis::clock_centre<2>(spec);
  CRig::Run run;
  run.law = "channel";
  run.environment = std::move(env);
  run.start = rig.at(centre);
  run.seconds = seconds;
  run.task = &task;
  MoveRun m;
  m.from = centre;
  m.to = analysis::clock_point<2>(spec, centre, 1);
  m.l_m = (m.to - m.from).norm();
  m.u = (m.to - m.from) / m.l_m;
  bool have_prev = false;
  Vector2 prev_true = Vector2::Zero();
  double wall_end_s = std::numeric_limits<double>::infinity();
  const auto out = rig.run(run, [&](const CRig::View& v, const CRig::Device& d) {
    const Vector2 p_now = d.plant().handle().position;
    if (have_prev) {
      // The tick that just ran started where the plant was at the previous call.
      const Vector2 rel = prev_true - m.from;
      const double x = rel.dot(m.u);
      const double e = (rel - x * m.u).norm();
      const double x_wall = (v.input.x_ref - m.from).dot(m.u);
      const auto& mv = task.move();
      const bool wall_started = mv.phase != Phase::kWaiting;
      if (wall_started) {
        wall_end_s = mv.wall_start_s + mv.move_time_s;
        if (v.input.time_s <= wall_end_s + kHoldAfter_s) m.max_lag_m = std::max(m.max_lag_m, x_wall - x);
      }
      m.max_perp_m = std::max(m.max_perp_m, e);
      m.max_support_N = std::max(m.max_support_N, v.output.support_force.norm());
      if (x >= x_wall && x <= m.l_m) {
        // the law's torque as written, through J⁻ᵀ at the q the law saw
        const double f_cmd = controllers::endpoint_force(rig.model, v.input.joint.position, v.command.joint_torque)
                                 .dot(m.u);
        // the motors' torque on the plant (latency, current loop), through J⁻ᵀ at the true q
        const double f_motor =
            controllers::endpoint_force(rig.model, d.plant().state().position, d.plant().motor_torque()).dot(m.u);
        // the hand feels the reaction of the force it applies to the handle
        const double f_felt = -d.plant().last_force_env_world().dot(m.u);
        m.commanded_sq += f_cmd * f_cmd;
        m.motor_sq += f_motor * f_motor;
        m.felt_sq += f_felt * f_felt;
        ++m.between_ticks;
      }
      m.t.push_back(v.input.time_s);
      m.x_hand.push_back(x);
      m.x_wall.push_back(x_wall);
    }
    prev_true = p_now;
    have_prev = true;
    m.final_distance_m = (p_now - m.to).norm();
  });
  const auto& mv = task.move();
  m.initiated = mv.initiated;
  m.timed_out = mv.timed_out;
  m.reached = mv.reached;
  m.wall_start_s = mv.wall_start_s;
  if (mv.reached) m.reach_s = mv.reach_s;
  m.safe_mode = out.safe_mode;
  m.faults = out.fault_bits;
  return m;
}

}  // namespace

Result run_channel(const Options& o) {
  Result r;
  r.experiment = "channel";
  const auto yaml = o.robots_dir / "manus_000.yaml";
  CRig rig(yaml, o.seed);
  r.conditions = rig.conditions();
  const auto law = controllers::BackWallChannel<FiveBar>::Params::from_config(rig.file.controller);
  const analysis::ClockSpec spec = one_move_spec(rig);
  json task;
  task["task"] = "clock, one move P1 -> P2 (the file's task.clock geometry)";
  task["move_time_s"] = spec.move_time_s;
  task["initiation_speed_fraction"] = spec.initiation_speed_fraction;
  task["initiation_timeout_s"] = spec.initiation_timeout_s;
  task["hit_radius_m"] = spec.hit_radius_m;
  r.conditions["task"] = task;
  json lawc;
  lawc["aim_stiffness"] = law.aim_stiffness;
  lawc["back_wall_stiffness"] = law.back_wall_stiffness;
  lawc["damping"] = law.damping;
  lawc["gravity_compensation"] = law.gravity_compensation;
  r.conditions["law"] = lawc;

  // 1. the passive patient
  hal::sim::PassiveArm<2>::Params arm;  // 2 kg, 1000 N/m and 20 N·s/m coupling, 50 N/m and 5 N·s/m tone
  r.conditions["passive_patient"] = patient_conditions(arm);
  const double passive_s = kInitiationTimeout_s + kMoveTime_s + kHoldAfter_s + 0.1;
  const MoveRun passive = run_move(rig, std::make_unique<hal::sim::PassiveArm<2>>(arm), passive_s);

  // 2. the capable patient
  const hal::sim::ActivePatient<2>::Params pp = capable_patient();
  r.conditions["capable_patient"] = patient_conditions(pp);
  const double capable_s = pp.onset_delay_s + kMoveTime_s + kHoldAfter_s + 0.5;
  auto patient = std::make_unique<hal::sim::ActivePatient<2>>(pp);
  patient->reset(o.seed);
  const MoveRun capable = run_move(rig, std::move(patient), capable_s);

  r.notes.push_back(fmt("controller.channel of manus_000.yaml: k = %.0f N/m, k_bw = %.0f N/m, b = %.0f N·s/m",
                        law.aim_stiffness, law.back_wall_stiffness, law.damping));
  r.notes.push_back(fmt("the move: P1 -> P2, l_m = %.3f m, t_m = %.1f s, initiation at %.0f %% of the peak speed",
                        passive.l_m, kMoveTime_s, 100.0 * kInitiationFraction));
  r.notes.push_back(std::string("passive arm: ") + (passive.timed_out ? "the initiation timed out" : "initiated") +
                    fmt("; the wall started at %.3f s; largest lag behind the wall %.2f mm", passive.wall_start_s,
                        1e3 * passive.max_lag_m));
  r.notes.push_back(fmt("passive arm: ends %.2f mm from P2; largest aim error %.2f mm; largest wall push %.1f N",
                        1e3 * passive.final_distance_m, 1e3 * passive.max_perp_m, passive.max_support_N));
  r.notes.push_back(fmt("capable patient: initiated %.0f, wall started at %.3f s, reached P2 %.3f s after it",
                        capable.initiated ? 1.0 : 0.0, capable.wall_start_s, capable.reach_s));
  r.notes.push_back(fmt("capable patient, between wall and target (%.0f ticks): axial force rms commanded %.4f N, "
                        "of the plant's motors %.4f N",
                        capable.between_ticks, capable.rms_commanded(), capable.rms_motor()));
  r.notes.push_back(fmt("capable patient, between wall and target: the axial force the hand felt (the robot's "
                        "inertia and friction, its own push's reaction) rms %.2f N; largest wall push %.2f N",
                        capable.rms_felt(), capable.max_support_N));
  if (o.plot) {
    Plot p;
    p.title = "back-wall channel on MIT-MANUS (000 eq. 8-10): axial position";
    p.xlabel = "t [s]";
    p.ylabel = "x along the target axis [m]";
    p.series.push_back({"wall, passive run", passive.t, passive.x_wall, "#888888", 1.5, "6,4"});
    p.series.push_back({"passive arm", passive.t, passive.x_hand, "#888888", 1.5, ""});
    p.series.push_back({"wall, capable run", capable.t, capable.x_wall, "#000000", 1.5, "6,4"});
    p.series.push_back({"capable patient", capable.t, capable.x_hand, "#000000", 1.5, ""});
    r.plot = p;
  }

  r.checks.push_back(at_most("passive_lag_m", passive.max_lag_m, 0.01,
                             "000 §III: the back wall carries a patient who cannot move (the robot assists along the "
                             "minimum-jerk profile); issue: the passive arm at most 1 cm behind the wall, from the "
                             "wall's start to 1 s after it arrives, on the plant's true position"));
  r.checks.push_back(at_most("passive_final_distance_m", passive.final_distance_m, spec.hit_radius_m,
                             "the passive arm ends within the clock task's hit radius (task.clock.hit_radius_m) of "
                             "the target, 1 s after the wall arrived"));
  r.checks.push_back(at_most("capable_reach_before_wall", capable.reached ? capable.reach_s : 1e9, spec.move_time_s,
                             "000 §III: 'the controller allows capable patients to reach the target unassisted'; "
                             "the reach (within the hit radius) comes before the wall arrives: reach time after the "
                             "wall's start [s] below t_m"));
  r.checks.push_back(at_most("capable_axial_force_between_N", capable.rms_commanded(), 0.5,
                             "000 eq. (10): F_c,y = 0 for y_mj <= y <= l_m; rms of the axial force the robot commands "
                             "(the written torque through J^-T) while the hand is between wall and target; 0.5 N "
                             "allows for ticks whose estimate (encoder, filter) puts the hand on the other side of a "
                             "boundary than the plant's truth"));
  r.checks.push_back(at_most("capable_motor_axial_force_between_N", capable.rms_motor(), 0.5,
                             "the same from the plant: the motors' torque (after the latency and the current loop) "
                             "through J^-T at the true q; 0.5 N"));
  r.checks.push_back(no_safe_stop(int(passive.safe_mode) + int(capable.safe_mode)));
  return r;
}

}  // namespace backdrive::experiments
