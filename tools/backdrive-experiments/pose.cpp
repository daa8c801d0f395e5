// mic-pose (002 eq. 6-12, 15-17, the full-pose form): the minimal-intervention
// controller on a 6-D task, position and orientation, on the simulated rigid
// handle (robots/rigid_handle.yaml as shipped: its sim: section's sensing,
// one tick of command latency, a plant 5 % heavier with more friction than the
// model, Coulomb friction the model lacks; the loop's estimator; the
// controller.safety supervisor; the file's controller.mic map with its
// orientation channel). None of the three robots has orientation axes
// (docs/robots/rigid_handle.md).
//
// One move: from rest at the origin, turned 90° about x, to a target 13.6 cm
// away, turned a further 60° about an oblique world axis (none of the body's
// principal axes, so the body's own dynamics pull the turn off φ_z and a
// frame mix-up in the law would show), t_f − t₀ = 1.5 s. The hand on the
// handle is limp (viscous only: 5 N·s/m, 0.05 N·m·s/rad), so the controller
// does all of the move, as in mic-passive.
//
// What is measured comes from the plant: the hand's position distance d_h and
// its orientation distance ϑ_h (the angle of R_t R_hᵀ, 002 eq. 6-7) from the
// plant's true pose; the references d_r and ϑ_r recomputed here from 002
// eq. (13) with the move's start (the first tick the task presents it, when
// the law starts its references) and the true d₀, ϑ₀ then; the torque the
// motors apply (the plant's generalised torques through J⁻ᵀ at the true q),
// split about φ_z (the true axis of R_t R_hᵀ) and across it.
// Checks (issue 8, "reaches the target pose, with the orientation distance
// following its reference like the position distance"):
//   reached_position_mm, reached_orientation_deg: at t_f + 1 s;
//   orientation_tracking: the RMS of (ϑ_h − ϑ_r)/ϑ₀ over the move, and the
//     same for the position, (d_h − d_r)/d₀: both below 0.1, and the
//     orientation's within 0.05 of the position's (it follows its reference
//     as the position follows its own);
//   orientation_lag_ok: ϑ_h ≥ ϑ_r − 1° over the move (the controller never turns
//     the hand ahead of its reference; mic-passive's lag_ok, 1 mm there);
//   perp_torque_beyond_medium_ratio: across φ_z the robot only damps: the rms
//     of the torque across φ_z minus eq. (15)'s medium −K_d⊥ ω_⊥ (ω the
//     plant's) over the rms torque about φ_z, below 0.1. (The torque across
//     φ_z itself is a note: the body's inertia is not isotropic, so it turns
//     off φ_z by itself and the medium resists that.)

#include "experiments.hpp"

#include "backdrive/controllers/law_support.hpp"
#include "backdrive/controllers/minimal_intervention.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/trajectory/min_jerk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace backdrive::experiments {

namespace {

using robots::RigidHandle;
using HRig = Rig<RigidHandle>;
namespace rh = robots::rigid_handle;

constexpr double kMoveTime_s = 1.5;
constexpr double kAfter_s = 1.0;
constexpr double kReach_m = 0.005;
constexpr double kReach_deg = 3.0;
constexpr double kTrackingBound = 0.1;
constexpr double kTrackingLikeBound = 0.05;
constexpr double kLagSlack_deg = 1.0;
constexpr double kPerpBound = 0.1;
constexpr double kDeg = 180.0 / 3.141592653589793;

/// The start pose: the origin, turned 90° about x.
Vector6 start_pose() {
  Vector6 s = Vector6::Zero();
  s.tail<3>() = Vector3(90.0 / kDeg, 0.0, 0.0);
  return s;
}

/// The target pose: 13.6 cm away, the start turned a further 60° about an oblique world axis.
Vector6 target_pose() {
  Vector6 t;
  t.head<3>() = Vector3(0.12, 0.05, 0.04);
  const Eigen::AngleAxisd turn(60.0 / kDeg, Vector3(0.3, 0.8, 0.5).normalized());
  t.tail<3>() = rh::rotation_vector(Matrix3(turn * rh::rotation(Vector3(start_pose().tail<3>()))));
  return t;
}

/// One move from the start pose to `to`, presented from the first tick on.
class PoseMove final : public TaskStage<6, 6> {
 public:
  explicit PoseMove(const Vector6& to) : to_(to) {}
  void reset(const Input& first) noexcept override {
    from_ = first.task.position;
    announced_ = false;
  }
  void update(const Input&, TaskReference<6>& ref) noexcept override {
    ref.x = to_;
    ref.xd.setZero();
    ref.target = to_;
    ref.target_point = 2;
    ref.target_changed = !announced_;
    announced_ = true;
    ref.move.active = true;
    ref.move.from = from_;
    ref.move.to = to_;
    ref.move.move_time_s = kMoveTime_s;
  }
  const char* name() const noexcept override { return "pose_move"; }

 private:
  Vector6 to_, from_ = Vector6::Zero();
  bool announced_ = false;
};

/// A limp hand: viscous on the handle's twist (the arm's tissue, no will of its own).
class LimpHand final : public hal::sim::Environment<6> {
 public:
  static constexpr double kLinear = 5.0;    // N·s/m
  static constexpr double kAngular = 0.05;  // N·m·s/rad
  Vector6 force_world(double, const TaskState<6>& h) noexcept override {
    Vector6 f;
    f.head<3>() = -kLinear * h.velocity.head<3>();
    f.tail<3>() = -kAngular * h.velocity.tail<3>();
    return f;
  }
  bool stateless() const noexcept override { return true; }
  const char* name() const noexcept override { return "limp_hand"; }
};

struct PoseRun {
  double t0_s = std::numeric_limits<double>::quiet_NaN();
  double d0_m = 0.0, theta0_rad = 0.0;
  double final_distance_m = 0.0, final_angle_rad = 0.0;
  double pos_sq = 0.0, ori_sq = 0.0;
  int move_ticks = 0;
  double min_angle_lag_rad = std::numeric_limits<double>::infinity();  // min (ϑ_h − ϑ_r)
  double min_distance_lag_m = std::numeric_limits<double>::infinity();
  double along_sq = 0.0, across_sq = 0.0, beyond_medium_sq = 0.0;
  int support_ticks = 0;
  double max_torque_Nm = 0.0, max_force_N = 0.0;
  bool safe_mode = false;
  std::vector<double> t, d_hand, d_ref, a_hand, a_ref;
  double position_tracking() const { return move_ticks > 0 ? std::sqrt(pos_sq / move_ticks) : 0.0; }
  double orientation_tracking() const { return move_ticks > 0 ? std::sqrt(ori_sq / move_ticks) : 0.0; }
  double ratio() const { return along_sq > 0.0 ? std::sqrt(across_sq / along_sq) : 0.0; }
  double beyond_medium_ratio() const { return along_sq > 0.0 ? std::sqrt(beyond_medium_sq / along_sq) : 0.0; }
};

PoseRun run_pose(HRig& rig, double medium_across) {
  const Vector6 target = target_pose();
  const Vector3 p_t = target.head<3>();
  const Matrix3 r_t = rh::rotation(Vector3(target.tail<3>()));
  PoseMove task(target);
  HRig::Run run;
  run.law = "mic";
  run.environment = std::make_unique<LimpHand>();
  run.start = rig.at(start_pose());
  run.seconds = kMoveTime_s + kAfter_s + 0.05;
  run.task = &task;
  PoseRun m;
  Vector6 prev_true = start_pose();  // the plant where the tick that just ran started
  const auto out = rig.run(run, [&](const HRig::View& v, const HRig::Device& d) {
    const Vector6 now = d.plant().handle().position;
    if (v.input.move.active) {
      const double t = v.input.time_s;
      const double d_h = (p_t - prev_true.head<3>()).norm();
      const controllers::mic::RelativeRotation e =
          controllers::mic::relative_rotation(rh::rotation(Vector3(prev_true.tail<3>())), r_t);
      if (!std::isfinite(m.t0_s)) {
        m.t0_s = t;
        m.d0_m = d_h;
        m.theta0_rad = e.angle;
      }
      if (t <= m.t0_s + kMoveTime_s + kAfter_s) {
        const MinJerkProfile prof = min_jerk_profile((t - m.t0_s) / kMoveTime_s);
        const double d_r = m.d0_m * (1.0 - prof.s);        // 002 eq. (13)
        const double a_r = m.theta0_rad * (1.0 - prof.s);  // the same for ϑ
        if (t <= m.t0_s + kMoveTime_s) {  // over the move (after it both references are 0)
          m.pos_sq += std::pow((d_h - d_r) / m.d0_m, 2);
          m.ori_sq += std::pow((e.angle - a_r) / m.theta0_rad, 2);
          ++m.move_ticks;
          m.min_angle_lag_rad = std::min(m.min_angle_lag_rad, e.angle - a_r);
          m.min_distance_lag_m = std::min(m.min_distance_lag_m, d_h - d_r);
        }
        const Vector6 wrench =
            controllers::endpoint_force(rig.model, d.plant().state().position, d.plant().motor_torque());
        const Vector3 tau = wrench.tail<3>();
        m.max_torque_Nm = std::max(m.max_torque_Nm, tau.norm());
        m.max_force_N = std::max(m.max_force_N, wrench.head<3>().norm());
        if (e.angle > kReach_deg / kDeg) {
          const double along = tau.dot(e.axis);
          m.along_sq += along * along;
          const Vector3 across = tau - along * e.axis;
          m.across_sq += across.squaredNorm();
          // what the robot does across φ_z beyond the viscous medium −K_d⊥ ω_⊥ (ω the plant's)
          const Vector3 w = d.plant().handle().velocity.tail<3>();
          m.beyond_medium_sq += (across + medium_across * (w - w.dot(e.axis) * e.axis)).squaredNorm();
          ++m.support_ticks;
        }
        m.t.push_back(t - m.t0_s);
        m.d_hand.push_back(d_h / m.d0_m);
        m.d_ref.push_back(d_r / m.d0_m);
        m.a_hand.push_back(e.angle / m.theta0_rad);
        m.a_ref.push_back(a_r / m.theta0_rad);
        m.final_distance_m = (p_t - now.head<3>()).norm();
        m.final_angle_rad = controllers::mic::relative_rotation(rh::rotation(Vector3(now.tail<3>())), r_t).angle;
      }
    }
    prev_true = now;
  });
  m.safe_mode = out.safe_mode;
  return m;
}

}  // namespace

Result run_mic_pose(const Options& o) {
  Result r;
  r.experiment = "mic-pose";
  HRig rig(o.robots_dir / "rigid_handle.yaml", o.seed);
  r.conditions = rig.conditions();
  const auto law = controllers::MinimalIntervention<RigidHandle>::Params::from_config(rig.file.controller);
  json task;
  task["task"] = "one move from rest at the origin, turned 90 deg about x, to the target pose";
  task["start_rotation_vector_rad"] = config::to_list<3>(Vector3(start_pose().tail<3>()));
  task["target_position_m"] = config::to_list<3>(Vector3(target_pose().head<3>()));
  task["target_rotation_vector_rad"] = config::to_list<3>(Vector3(target_pose().tail<3>()));
  task["move_time_s"] = kMoveTime_s;
  r.conditions["task"] = task;
  json hand;
  hand["type"] = "limp hand: viscous on the twist";
  hand["linear_damping"] = LimpHand::kLinear;
  hand["angular_damping"] = LimpHand::kAngular;
  r.conditions["patient"] = hand;
  json c;
  c["reference"] = law.reference == controllers::mic::ReferenceForm::kFeedForward ? "feedforward" : "feedback";
  c["stiffness_initial"] = law.stiffness.initial;
  c["stiffness_gain"] = law.stiffness.gain;
  c["orientation_stiffness_initial"] = law.orientation_stiffness.initial;
  c["orientation_stiffness_gain"] = law.orientation_stiffness.gain;
  c["orientation_stiffness_max"] = law.orientation_stiffness.max;
  c["orientation_damping_along"] = law.orientation_damping.along;
  c["orientation_damping_across"] = law.orientation_damping.across;
  c["max_torque_Nm"] = law.max_torque_Nm;
  c["damping_ratio"] = law.damping_ratio;
  r.conditions["law"] = c;

  const PoseRun m = run_pose(rig, law.orientation_damping.across);
  r.notes.push_back(fmt("the move: d0 = %.3f m, theta0 = %.1f deg, t_f - t0 = %.1f s", m.d0_m, m.theta0_rad * kDeg,
                        kMoveTime_s));
  r.notes.push_back(fmt("at t_f + 1 s: %.2f mm and %.2f deg from the target pose", 1e3 * m.final_distance_m,
                        m.final_angle_rad * kDeg));
  r.notes.push_back(fmt("min (d_h - d_r) %.2f mm, min (theta_h - theta_r) %.2f deg", 1e3 * m.min_distance_lag_m,
                        m.min_angle_lag_rad * kDeg));
  r.notes.push_back(fmt("the motors: largest force %.1f N, torque %.2f N m", m.max_force_N, m.max_torque_Nm));
  r.notes.push_back(fmt("torque across phi_z over torque about it, rms %.3f: the medium against the body's own turn off "
                        "phi_z (its inertia is not isotropic); beyond the medium %.3f",
                        m.ratio(), m.beyond_medium_ratio()));
  if (o.plot) {
    Plot p;
    p.title = "minimal-intervention controller, full pose (002 eq. 6-17)";
    p.xlabel = "t - t0 [s]";
    p.ylabel = "distance over its start value";
    p.series.push_back({"d_r / d0 (002 eq. 13)", m.t, m.d_ref, "#888888", 1.5, "6,4"});
    p.series.push_back({"d_h / d0 (the plant)", m.t, m.d_hand, "#000000", 1.5, ""});
    p.series.push_back({"theta_r / theta0", m.t, m.a_ref, "#e377c2", 1.5, "6,4"});
    p.series.push_back({"theta_h / theta0 (the plant)", m.t, m.a_hand, "#d62728", 1.5, ""});
    r.plot = p;
  }
  r.checks.push_back(at_most("reached_position_mm", 1e3 * m.final_distance_m, 1e3 * kReach_m,
                             "issue 8: the target pose reached; the position within 5 mm at t_f + 1 s (mic-passive's)"));
  r.checks.push_back(at_most("reached_orientation_deg", m.final_angle_rad * kDeg, kReach_deg,
                             "issue 8: the target pose reached; the orientation within 3 deg at t_f + 1 s"));
  r.checks.push_back(at_most("position_tracking", m.position_tracking(), kTrackingBound,
                             "RMS of (d_h - d_r)/d0 over the move, below 0.1: the position follows its reference"));
  r.checks.push_back(at_most("orientation_tracking", m.orientation_tracking(), kTrackingBound,
                             "RMS of (theta_h - theta_r)/theta0 over the move, below 0.1 (issue 8: the orientation "
                             "distance follows its reference)"));
  r.checks.push_back(within("orientation_tracking_like_position", m.orientation_tracking() - m.position_tracking(),
                            0.0, kTrackingLikeBound,
                            "issue 8: 'like the position distance': the two normalised tracking errors within 0.05"));
  r.checks.push_back(at_least("orientation_lag_deg", m.min_angle_lag_rad * kDeg, -kLagSlack_deg,
                              "theta_h >= theta_r - 1 deg over the move: never turned ahead of the reference "
                              "(mic-passive's lag_ok for the angle)"));
  r.checks.push_back(at_most("perp_torque_beyond_medium_ratio", m.beyond_medium_ratio(), kPerpBound,
                             "across phi_z the robot only damps (002 eq. 15: -K_d_perp omega_perp, omega the plant's): "
                             "rms of the rest over rms torque about phi_z while farther than 3 deg, below 0.1 "
                             "(mic-passive's perp_force_ratio; a body whose inertia is not isotropic turns off phi_z "
                             "by itself, so the medium's own share is a note)"));
  r.checks.push_back(no_safe_stop(m.safe_mode ? 1 : 0));
  return r;
}

}  // namespace backdrive::experiments
