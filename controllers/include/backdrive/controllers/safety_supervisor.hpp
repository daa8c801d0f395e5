#pragma once
// The safety supervisor: the tick's safety stage (backdrive::SafetyStage,
// include/backdrive/safety_stage.hpp). It checks what the tick read, before the
// law, and the law's request, after it, and latches a safe mode within the
// same tick as a fault.
//
// Checks (each sets a bit of the fault table, include/backdrive/faults.hpp):
//   kFaultNaN            NaN/Inf in the position, velocity, force, measured torque,
//                        reference, or the law's torque
//   kFaultSensorRange    joint position outside [q_min − margin, q_max + margin],
//                        |force| beyond the force sensor's range
//   kFaultEncoderFrozen  the measured force moved by > frozen_force_change_N since the
//                        raw encoder reading last changed, and frozen_ticks reads later
//                        the reading is still bit-identical (or, with a drive that
//                        measures velocity, the count is frozen for frozen_ticks reads
//                        while |q̇| > frozen_velocity): the world pushed, nothing moved.
//                        A robot at rest that is then pushed moves its count within a
//                        few ticks, so a push from rest is not taken for a frozen encoder.
//   kFaultForceSaturated |raw F/T component| ≥ ft_saturation_N (the sensor clips)
//   kFaultTorqueLimit    the law asks for |τ_i| > tau_limit_i
//   kFaultForceLimit     the law's endpoint force |J⁻ᵀ(τ − g)| > force_limit_N
//   kFaultVelocityLimit  |q̇_i| > qd_limit_i or |ẋ| > velocity_limit
//   kFaultWorkspace      the handle is deeper than workspace_fault_depth beyond the
//                        workspace box (inside the band the box is a stiff damped
//                        wall, workspace_stiffness / workspace_damping)
//   kFaultStaleData      the device timestamp did not advance for max_stale_ticks reads
//   kFaultMissedTicks    ≥ max_missed_ticks schedule slots passed without a tick
//                        (TickTiming::skipped_slots: a stall of the process, a late
//                        wake-up, an overrunning tick); fewer are resumed with the
//                        measured period (docs/safety.md)
//   kFaultEstop          e-stop pressed
//   kFaultDevice         the device's read() did not return kOk (and no e-stop)
//   kFaultOverrun        TickTiming::consecutive_overruns reached the loop's limit
//   kFaultOperatorStop   TickTiming::operator_stop: an operator's stop from the command
//                        channel (backdrive/telemetry/commands.hpp); the damped stop
//   any bit the law raises in its output (kFaultIkFailed)
//
// Safe mode (latched; only reset_faults() leaves it, and only when no fault is
// active any more): the law is no longer admitted; for damping_time_s the
// output is damping injection τ = Jᵀ(−B_s ẋ) [+ g(q) when safe_gravity_hold],
// then it ramps linearly to zero torque over ramp_time_s, then stays zero
// (settled()). With an invalid state (NaN, frozen encoder, missed ticks) the
// damping term uses ẋ = 0 and gravity the last valid q. A failed read (any
// status but kOk: a device error, or an e-stop chain that deactivated the
// drives) is torque off at once (the device cannot be trusted with a command
// computed from the last tick's state); an e-stop that a device reports while
// its read still succeeds gets the damped stop.
//
// Invariant: the returned torque satisfies |τ_i| ≤ tau_limit_i on every tick,
// whatever the law or the inputs (a non-finite request becomes 0).
//
// Events: every transition (entering safe mode, a new fault while latched,
// leaving it on reset) is pushed to a fixed-capacity queue; the tick drains it
// with pop_event() and logs each one (LCM BD_EVENT). Overflow drops the oldest.

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/device.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/safety_stage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace backdrive::controllers {

inline constexpr int kMaxFrozenTicks = 256;

template <int Dof, int TaskDim>
struct SafetyParams {
  Vector<Dof> tau_limit = Vector<Dof>::Constant(std::numeric_limits<double>::infinity());  // N·m or N
  double force_limit_N = 200.0;               // endpoint force the law may ask for
  Vector<Dof> qd_limit = Vector<Dof>::Constant(1e9);   // rad/s or m/s
  double velocity_limit = 2.0;                // |ẋ| [m/s]
  Vector<Dof> q_min = Vector<Dof>::Constant(-1e9);
  Vector<Dof> q_max = Vector<Dof>::Constant(1e9);
  Vector<Dof> q_margin = Vector<Dof>::Constant(0.05);  // beyond the joint range before a range fault
                                                       // (from_model: 10% of the range)
  Vector<TaskDim> workspace_min = Vector<TaskDim>::Constant(-1e9);  // m
  Vector<TaskDim> workspace_max = Vector<TaskDim>::Constant(1e9);
  double workspace_stiffness = 5000.0;        // N/m, wall beyond the box
  double workspace_damping = 50.0;            // N·s/m
  double workspace_fault_depth = 0.01;        // m beyond the box: fault
  double force_sensor_range_N = 1000.0;       // |F| beyond: range fault
  double ft_saturation_N = std::numeric_limits<double>::infinity();  // sensor clip level
  int frozen_ticks = 20;
  double frozen_force_change_N = 3.0;
  double frozen_velocity = 0.05;              // rad/s or m/s, measured velocity with a frozen count
  int max_stale_ticks = 3;
  int max_missed_ticks = 10;                  // schedule slots without a tick (10 ms at 1 kHz)
  double safe_damping = 40.0;                 // B_s [N·s/m]
  double damping_time_s = 0.5;
  double ramp_time_s = 0.5;
  bool safe_gravity_hold = true;
  bool gravity_in_request = true;             // the law's τ includes g(q) (for the force check);
                                              // factory.hpp supervisor_params() sets it from the law

  void validate(const std::string& file = kParamsInCode) const {
    const std::string s = "controller.safety.";
    detail::check_range_each<Dof>(tau_limit, file, s + "tau_limit", 0.0, std::numeric_limits<double>::infinity());
    detail::check_range(force_limit_N, file, s + "force_limit_N", 0.0, 1e5);
    detail::check_range(velocity_limit, file, s + "velocity_limit", 0.0, 1e3);
    detail::check_range_each<Dof>(q_margin, file, s + "q_margin", 0.0, 1e9);
    detail::check_range(workspace_stiffness, file, s + "workspace_stiffness", 0.0, 1e7);
    detail::check_range(workspace_damping, file, s + "workspace_damping", 0.0, 1e5);
    detail::check_range(workspace_fault_depth, file, s + "workspace_fault_depth", 0.0, 10.0);
    detail::check_range(frozen_ticks, file, s + "frozen_ticks", 2, kMaxFrozenTicks);
    detail::check_range(frozen_force_change_N, file, s + "frozen_force_change_N", 0.0, 1e5);
    detail::check_range(max_stale_ticks, file, s + "max_stale_ticks", 1, 100000);
    detail::check_range(max_missed_ticks, file, s + "max_missed_ticks", 1, 100000);
    detail::check_range(safe_damping, file, s + "safe_damping", 0.0, 1e5);
    detail::check_range(damping_time_s, file, s + "damping_time_s", 0.0, 100.0);
    detail::check_range(ramp_time_s, file, s + "ramp_time_s", 0.0, 100.0);
  }

  /// Limits from the model (ActuatorLimits, and workspace_min/max where the model has them).
  template <RobotModel M>
  static SafetyParams from_model(const M& model) {
    SafetyParams p;
    for (int i = 0; i < Dof; ++i) p.tau_limit[i] = model.limits.torque_bound(i);
    p.qd_limit = model.limits.qd_max;
    p.q_min = model.limits.q_min;
    p.q_max = model.limits.q_max;
    for (int i = 0; i < Dof; ++i) {
      const double span = p.q_max[i] - p.q_min[i];
      p.q_margin[i] = (std::isfinite(span) && span > 0.0 && span < 1e8) ? 0.1 * span : 0.05;
    }
    if constexpr (requires { model.workspace_min; model.workspace_max; }) {
      p.workspace_min = model.workspace_min;
      p.workspace_max = model.workspace_max;
    }
    return p;
  }

  /// from_model, then the `controller: safety:` yaml map overrides.
  template <RobotModel M>
  static SafetyParams from_config(const ControllerConfig& cfg, const M& model) {
    SafetyParams p = from_model(model);
    const config::YamlSection s = cfg.law("safety");
    s.allow_only({"tau_limit", "force_limit_N", "qd_limit", "velocity_limit", "q_margin", "workspace_min",
                  "workspace_max", "workspace_stiffness", "workspace_damping", "workspace_fault_depth",
                  "force_sensor_range_N", "ft_saturation_N", "frozen_ticks", "frozen_force_change_N",
                  "frozen_velocity", "max_stale_ticks", "max_missed_ticks", "safe_damping", "damping_time_s",
                  "ramp_time_s", "safe_gravity_hold"});
    p.tau_limit = detail::read_vector<Dof>(s, "tau_limit", p.tau_limit);
    p.force_limit_N = detail::read_number(s, "force_limit_N", p.force_limit_N);
    p.qd_limit = detail::read_vector<Dof>(s, "qd_limit", p.qd_limit);
    p.velocity_limit = detail::read_number(s, "velocity_limit", p.velocity_limit);
    p.q_margin = detail::read_vector<Dof>(s, "q_margin", p.q_margin);
    p.workspace_min = detail::read_vector<TaskDim>(s, "workspace_min", p.workspace_min);
    p.workspace_max = detail::read_vector<TaskDim>(s, "workspace_max", p.workspace_max);
    p.workspace_stiffness = detail::read_number(s, "workspace_stiffness", p.workspace_stiffness);
    p.workspace_damping = detail::read_number(s, "workspace_damping", p.workspace_damping);
    p.workspace_fault_depth = detail::read_number(s, "workspace_fault_depth", p.workspace_fault_depth);
    p.force_sensor_range_N = detail::read_number(s, "force_sensor_range_N", p.force_sensor_range_N);
    p.ft_saturation_N = detail::read_number(s, "ft_saturation_N", p.ft_saturation_N);
    p.frozen_ticks = static_cast<int>(s.integer_or("frozen_ticks", p.frozen_ticks, -1000000000, 1000000000));
    p.frozen_force_change_N = detail::read_number(s, "frozen_force_change_N", p.frozen_force_change_N);
    p.frozen_velocity = detail::read_number(s, "frozen_velocity", p.frozen_velocity);
    p.max_stale_ticks = static_cast<int>(s.integer_or("max_stale_ticks", p.max_stale_ticks, -1000000000, 1000000000));
    p.max_missed_ticks = static_cast<int>(s.integer_or("max_missed_ticks", p.max_missed_ticks, -1000000000, 1000000000));
    p.safe_damping = detail::read_number(s, "safe_damping", p.safe_damping);
    p.damping_time_s = detail::read_number(s, "damping_time_s", p.damping_time_s);
    p.ramp_time_s = detail::read_number(s, "ramp_time_s", p.ramp_time_s);
    p.safe_gravity_hold = s.boolean_or("safe_gravity_hold", p.safe_gravity_hold);
    p.validate(cfg.file);
    return p;
  }
};

template <RobotModel M>
class SafetySupervisor final : public SafetyStage<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  static constexpr int kEventCapacity = 64;
  using Base = SafetyStage<kDof, kTask>;
  using typename Base::Context;
  using typename Base::Output;
  using Input = ControlInput<kDof, kTask>;
  using Params = SafetyParams<kDof, kTask>;

  SafetySupervisor(const M& model, const Params& params) : model_(model), params_(params) { params_.validate(); }

  void reset() noexcept override {
    safe_ = false;
    latched_ = kFaultNone;
    active_ = kFaultNone;
    inputs_ = kFaultNone;
    admitted_ = false;
    have_prev_ = false;
    frozen_count_ = 0;
    force_head_ = 0;
    force_count_ = 0;
    stale_count_ = 0;
    have_valid_q_ = false;
    q_valid_.setZero();
    safe_elapsed_s_ = 0.0;
    read_failed_ = false;
    torque_off_ = false;
    head_ = 0;  // a new run does not log the last run's transitions
    count_ = 0;
    dropped_ = 0;
  }

  /// Before the law: the checks on what the tick read. The law runs only when
  /// this returns true (not in safe mode, inputs valid).
  bool admit(const Context& ctx) noexcept override {
    inputs_ = check_inputs(ctx);
    admitted_ = !safe_ && (inputs_ & kInputInvalid) == 0;
    return admitted_;
  }

  /// After the law (or instead of it): the request checks, the latch, the safe
  /// output and the clamp. `out` is the law's output when admitted.
  void apply(const Context& ctx, Output& out) noexcept override { out = finish(ctx.input, inputs_, admitted_, out); }

  /// Leave safe mode: only when no fault is active now.
  bool reset_faults(const Input& in) noexcept {
    if (!safe_) return true;
    if (active_ != kFaultNone) return false;
    safe_ = false;
    latched_ = kFaultNone;
    torque_off_ = false;
    frozen_count_ = 0;
    stale_count_ = 0;
    push_event({in.time_s, kFaultNone, false});
    return true;
  }

  /// Drain one event (oldest first). RT-safe.
  bool pop_event(SafetyEvent& e) noexcept override {
    if (count_ == 0) return false;
    e = events_[static_cast<std::size_t>(head_)];
    head_ = (head_ + 1) % kEventCapacity;
    --count_;
    return true;
  }
  std::uint64_t dropped_events() const noexcept { return dropped_; }

  bool safe_mode() const noexcept override { return safe_; }
  bool settled() const noexcept override {
    if (!safe_) return false;
    if (torque_off_) return true;
    return safe_elapsed_s_ >= params_.damping_time_s + params_.ramp_time_s;
  }
  std::uint32_t fault_bits() const noexcept { return latched_; }
  /// Faults detected on the last tick (not latched).
  std::uint32_t active_faults() const noexcept { return active_; }
  const Params& params() const noexcept { return params_; }

 private:
  // Inputs the law must not see (it is not run on such a tick).
  static constexpr std::uint32_t kInputInvalid = kFaultNaN | kFaultEncoderFrozen | kFaultStaleData |
                                                 kFaultMissedTicks | kFaultDevice | kFaultEstop |
                                                 kFaultSensorRange | kFaultForceSaturated | kFaultOverrun;
  // Faults after which the estimated state is not this tick's (the safe
  // output's damping then uses ẋ = 0 and gravity the last valid q).
  static constexpr std::uint32_t kStateInvalid = kFaultNaN | kFaultEncoderFrozen | kFaultMissedTicks | kFaultStaleData;

  Output finish(const Input& in, std::uint32_t active, bool law_valid, Output out) noexcept {
    std::uint32_t request_faults = kFaultNone;
    if (law_valid) {
      // Workspace boundary: a stiff damped wall beyond the box.
      const Vector<kTask> f_wall = workspace_force(in.task);
      if (f_wall.squaredNorm() > 0.0) {
        out.tau_joint.noalias() += jacobian(model_, in.joint.position).transpose() * f_wall;
      }
      request_faults = check_request(in, out.tau_joint) | (out.fault_bits & all_fault_bits());
    }
    const std::uint32_t now = active | request_faults;
    active_ = now;
    // A failed read (a device error, or an e-stop chain that deactivated the
    // drives) cuts the torque at once: the device cannot be trusted with a
    // damping command computed from the last tick's state.
    if (read_failed_) torque_off_ = true;
    if (safe_) {
      // Time in safe mode from the measured periods, so a NaN or frozen clock
      // cannot stop the ramp to zero (fallback: the nominal 1 ms tick).
      const double step = in.period.count();
      safe_elapsed_s_ += (std::isfinite(step) && step > 0.0 && step < 1.0) ? step : 0.001;
    }
    if (now != kFaultNone) {
      const std::uint32_t added = now & ~latched_;
      latched_ |= now;
      if (!safe_) {
        safe_ = true;
        safe_elapsed_s_ = 0.0;
        push_event({in.time_s, latched_, true});
      } else if (added != 0) {
        push_event({in.time_s, latched_, true});
      }
    }
    const bool state_ok = (active & kStateInvalid) == 0;
    if (state_ok && in.joint.position.allFinite()) {
      q_valid_ = in.joint.position;
      have_valid_q_ = true;
    }
    if (safe_) {
      const double energy = out.passivity_energy_J;
      out = Output{};
      out.passivity_energy_J = energy;
      out.tau_joint = safe_torque(in, active);
    }
    clamp_torque(out.tau_joint);
    out.fault_bits = latched_;  // every fault latches safe mode, so this holds this tick's too
    out.safe_mode = safe_;
    return out;
  }

  std::uint32_t check_inputs(const Context& ctx) noexcept {
    const Input& in = ctx.input;
    const hal::Measurement<kDof, kTask>& raw = ctx.raw;
    std::uint32_t f = kFaultNone;
    const bool read_ok = ctx.read_status == hal::Status::kOk;
    read_failed_ = !read_ok;
    if (raw.estop_pressed) f |= kFaultEstop;
    if (!read_ok && !raw.estop_pressed) f |= kFaultDevice;
    if (ctx.timing.max_consecutive_overruns > 0 &&
        ctx.timing.consecutive_overruns >= ctx.timing.max_consecutive_overruns) {
      f |= kFaultOverrun;
    }
    if (ctx.timing.operator_stop) f |= kFaultOperatorStop;
    if (!read_ok) return f;  // nothing else of this tick can be trusted
    const bool finite = in.joint.position.allFinite() && in.joint.velocity.allFinite() &&
                        in.task.position.allFinite() && in.task.velocity.allFinite() &&
                        in.force_world.allFinite() && in.force_world_raw.allFinite() && in.tau_measured.allFinite() &&
                        raw.joint_position.allFinite() && (!raw.has_force || raw.force_sensor.allFinite()) &&
                        in.x_ref.allFinite() && in.xd_ref.allFinite() && std::isfinite(in.time_s);
    if (!finite) f |= kFaultNaN;
    if (finite) {
      for (int i = 0; i < kDof; ++i) {
        if (in.joint.position[i] < params_.q_min[i] - params_.q_margin[i] ||
            in.joint.position[i] > params_.q_max[i] + params_.q_margin[i]) {
          f |= kFaultSensorRange;
        }
        if (std::abs(in.joint.velocity[i]) > params_.qd_limit[i]) f |= kFaultVelocityLimit;
      }
      if (in.task.velocity.norm() > params_.velocity_limit) f |= kFaultVelocityLimit;
      if (raw.has_force) {
        if (in.force_world_raw.norm() > params_.force_sensor_range_N) f |= kFaultSensorRange;
        if (raw.force_sensor.cwiseAbs().maxCoeff() >= params_.ft_saturation_N) f |= kFaultForceSaturated;
      }
      if (workspace_depth(in.task.position) > params_.workspace_fault_depth) f |= kFaultWorkspace;
    }
    // Watchdog: the schedule's skipped slots, the device's timestamps.
    if (ctx.timing.skipped_slots >= params_.max_missed_ticks) f |= kFaultMissedTicks;
    if (have_prev_) {
      if (raw.device_time_ns <= prev_time_ns_) {
        ++stale_count_;
      } else {
        stale_count_ = 0;
      }
      if (stale_count_ >= params_.max_stale_ticks) f |= kFaultStaleData;
      // Frozen encoder: the force moved by more than the threshold and then, for
      // frozen_ticks more reads, the raw count still did not change (the world
      // pushed, nothing moved). A robot at rest that is pushed moves its count
      // long before, so a push from rest is not taken for a frozen encoder.
      if (finite && stale_count_ == 0) {
        if (raw.joint_position == prev_raw_q_) {
          ++frozen_count_;
        } else {
          frozen_count_ = 0;
          freeze_start_force_ = in.force_world_raw;  // the read the count last changed on
        }
        push_force(in.force_world_raw);
        const int n = params_.frozen_ticks;
        if (frozen_count_ >= n && force_count_ > n) {
          const bool force_moved = (force_ago(n) - freeze_start_force_).norm() > params_.frozen_force_change_N;
          const bool velocity_says =
              raw.has_joint_velocity && raw.joint_velocity.cwiseAbs().maxCoeff() > params_.frozen_velocity;
          if (force_moved || velocity_says) f |= kFaultEncoderFrozen;
        }
      }
    }
    if (!have_prev_ && finite) freeze_start_force_ = in.force_world_raw;  // the first read starts the count's history
    have_prev_ = true;
    prev_time_ns_ = raw.device_time_ns;
    if (raw.joint_position.allFinite()) prev_raw_q_ = raw.joint_position;
    return f;
  }

  std::uint32_t check_request(const Input& in, const Vector<kDof>& tau) const noexcept {
    std::uint32_t f = kFaultNone;
    if (!tau.allFinite()) return kFaultNaN;
    for (int i = 0; i < kDof; ++i) {
      if (std::abs(tau[i]) > params_.tau_limit[i]) f |= kFaultTorqueLimit;
    }
    Vector<kDof> tau_end = tau;
    if (params_.gravity_in_request) tau_end -= gravity(model_, in.joint.position);
    if (endpoint_force(model_, in.joint.position, tau_end).norm() > params_.force_limit_N) f |= kFaultForceLimit;
    return f;
  }

  /// Largest distance of x outside the workspace box (0 inside).
  double workspace_depth(const Vector<kTask>& x) const noexcept {
    double d = 0.0;
    for (int i = 0; i < kTask; ++i) {
      d = std::max(d, params_.workspace_min[i] - x[i]);
      d = std::max(d, x[i] - params_.workspace_max[i]);
    }
    return d;
  }

  Vector<kTask> workspace_force(const TaskState<kTask>& h) const noexcept {
    Vector<kTask> f = Vector<kTask>::Zero();
    for (int i = 0; i < kTask; ++i) {
      const double below = params_.workspace_min[i] - h.position[i];
      const double above = h.position[i] - params_.workspace_max[i];
      if (below > 0.0) f[i] = std::max(0.0, params_.workspace_stiffness * below - params_.workspace_damping * h.velocity[i]);
      if (above > 0.0) f[i] = std::min(0.0, -params_.workspace_stiffness * above - params_.workspace_damping * h.velocity[i]);
    }
    return f;
  }

  Vector<kDof> safe_torque(const Input& in, std::uint32_t active) const noexcept {  // damping, then the ramp
    if (torque_off_) return Vector<kDof>::Zero();
    const double t = safe_elapsed_s_;
    double scale = 1.0;
    if (t > params_.damping_time_s) {
      scale = params_.ramp_time_s > 0.0 ? 1.0 - (t - params_.damping_time_s) / params_.ramp_time_s : 0.0;
    }
    if (!(scale > 0.0)) return Vector<kDof>::Zero();
    const bool state_ok = (active & kStateInvalid) == 0 && in.joint.position.allFinite() && in.joint.velocity.allFinite();
    Vector<kDof> tau = Vector<kDof>::Zero();
    if (state_ok) {
      const Matrix<kTask, kDof> j = jacobian(model_, in.joint.position);
      tau.noalias() = j.transpose() * (-params_.safe_damping * (j * in.joint.velocity));
    }
    if (params_.safe_gravity_hold && have_valid_q_) tau += gravity(model_, state_ok ? in.joint.position : q_valid_);
    return scale * tau;
  }

  void clamp_torque(Vector<kDof>& tau) const noexcept {
    for (int i = 0; i < kDof; ++i) {
      double v = tau[i];
      if (!std::isfinite(v)) v = 0.0;
      const double lim = params_.tau_limit[i];
      tau[i] = std::clamp(v, -lim, lim);
    }
  }

  // The raw forces of the last kMaxFrozenTicks + 1 valid reads (the frozen-encoder check).
  void push_force(const Vector<kTask>& f) noexcept {
    forces_[static_cast<std::size_t>(force_head_)] = f;
    force_head_ = (force_head_ + 1) % kForceRing;
    if (force_count_ < kForceRing) ++force_count_;
  }
  /// The force pushed `n` reads before the newest (n < force_count_).
  const Vector<kTask>& force_ago(int n) const noexcept {
    return forces_[static_cast<std::size_t>(((force_head_ - 1 - n) % kForceRing + kForceRing) % kForceRing)];
  }

  void push_event(const SafetyEvent& e) noexcept {
    if (count_ == kEventCapacity) {
      head_ = (head_ + 1) % kEventCapacity;
      --count_;
      ++dropped_;
    }
    const int tail = (head_ + count_) % kEventCapacity;
    events_[static_cast<std::size_t>(tail)] = e;
    ++count_;
  }

  M model_;
  Params params_;
  bool safe_ = false;
  double safe_elapsed_s_ = 0.0;  // time spent in safe mode
  std::uint32_t latched_ = kFaultNone;
  std::uint32_t active_ = kFaultNone;
  std::uint32_t inputs_ = kFaultNone;  // admit()'s findings for this tick
  bool admitted_ = false;
  bool have_prev_ = false;
  std::int64_t prev_time_ns_ = 0;
  Vector<kDof> prev_raw_q_ = Vector<kDof>::Zero();
  int frozen_count_ = 0;
  Vector<kTask> freeze_start_force_ = Vector<kTask>::Zero();
  static constexpr int kForceRing = kMaxFrozenTicks + 1;
  std::array<Vector<kTask>, kForceRing> forces_{};
  int force_head_ = 0;
  int force_count_ = 0;
  int stale_count_ = 0;
  bool have_valid_q_ = false;
  bool read_failed_ = false;  // this tick's read did not return kOk
  bool torque_off_ = false;   // latched with safe mode: zero torque, no damping phase
  Vector<kDof> q_valid_ = Vector<kDof>::Zero();
  std::array<SafetyEvent, kEventCapacity> events_{};
  int head_ = 0;
  int count_ = 0;
  std::uint64_t dropped_ = 0;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_SAFETY_SUPERVISOR(EXT, M) EXT template class SafetySupervisor<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_SAFETY_SUPERVISOR, extern)

}  // namespace backdrive::controllers
