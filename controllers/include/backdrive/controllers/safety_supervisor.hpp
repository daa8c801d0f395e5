#pragma once
// The safety supervisor: wraps every law, checks the inputs and the law's
// request every tick, and latches a safe mode within the same tick as a fault.
//
// Checks (each sets a FaultBits bit of backdrive/controller.hpp):
//   kFaultNaN            NaN/Inf in the position, velocity, force or measured torque
//   kFaultSensorRange    joint position outside [q_min − margin, q_max + margin],
//                        |force| beyond the force sensor's range
//   kFaultEncoderFrozen  raw encoder reading bit-identical for frozen_ticks ticks
//                        while the measured force changed by > frozen_force_change_N
//                        (or the measured joint velocity exceeded frozen_velocity)
//   kFaultForceSaturated |raw F/T component| ≥ ft_saturation_N (the sensor clips)
//   kFaultTorqueLimit    the law asks for |τ_i| > tau_limit_i
//   kFaultForceLimit     the law's endpoint force |J⁻ᵀ(τ − g)| > force_limit_N
//   kFaultVelocityLimit  |q̇_i| > qd_limit_i or |ẋ| > velocity_limit
//   kFaultWorkspace      the handle is deeper than workspace_fault_depth beyond the
//                        workspace box (inside the band the box is a stiff damped
//                        wall, workspace_stiffness / workspace_damping)
//   kFaultStaleData      the device timestamp did not advance for max_stale_ticks reads
//   kFaultMissedTicks    ≥ max_missed_ticks consecutive ticks missed (loop tick counter
//                        jumped, or the device repeated its sample)
//   kFaultEstop          e-stop pressed
//   kFaultDevice         the device's read() did not return kOk
//
// Safe mode (latched; only reset_faults() leaves it, and only when no fault is
// active any more): the law is no longer called; for damping_time_s the output
// is damping injection τ = Jᵀ(−B_s ẋ) [+ g(q) when safe_gravity_hold], then it
// ramps linearly to zero torque over ramp_time_s, then stays zero. With an
// invalid state (NaN, frozen encoder) the damping term uses ẋ = 0 and gravity
// uses the last valid q.
//
// Invariant: the returned torque satisfies |τ_i| ≤ tau_limit_i on every tick,
// whatever the law or the inputs (a non-finite request becomes 0).
//
// Events: every transition (entering safe mode, a new fault while latched,
// leaving it on reset) is pushed to a fixed-capacity queue; the loop drains it
// with pop_event() and logs each one (LCM BD_EVENT). Overflow drops the oldest.
//
// Interface for the real-time loop:
//   SupervisorInput in;                  // filled each tick, see below
//   in.control = ...;                    // what the law sees (estimated state, F_e, reference)
//   fill_from_measurement(in, m, status, tick);   // raw fields from hal::Measurement
//   auto out = supervisor.supervise(in, dt);      // noexcept, allocation-free
//   SafetyEvent e; while (supervisor.pop_event(e)) log(e);
// update(in, dt) (the Controller interface) supervises with the raw fields
// derived from `in` (no e-stop, tick counter advanced by one per call).
// When the loop runs the law itself, supervise_output(in, out) applies the
// same checks to the law's output; controllers/supervisor_stage.hpp wraps that
// as a runtime::SafetyStage for runtime::ControlLoop::set_safety().

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/hal/device.hpp"
#include "backdrive/robots/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

namespace backdrive::controllers {

/// One supervisor transition, for the event log (LCM BD_EVENT).
struct SafetyEvent {
  double time_s = 0.0;               // ControlInput::time_s of the tick
  std::uint32_t fault_bits = 0;      // latched faults after the transition
  bool entered_safe_mode = false;    // true: in safe mode after it; false: left it (reset)
};

/// What the supervisor needs beyond the law's ControlInput.
template <int Dof, int TaskDim>
struct SupervisorInput {
  ControlInput<Dof, TaskDim> control;                       // as given to the law
  std::int64_t device_time_ns = 0;                          // hal::Measurement::device_time_ns
  std::uint64_t tick = 0;                                   // loop tick index (counts missed ticks)
  Vector<Dof> raw_joint_position = Vector<Dof>::Zero();     // encoder reading, unfiltered
  Vector<Dof> raw_joint_velocity = Vector<Dof>::Zero();     // if has_joint_velocity
  bool has_joint_velocity = false;
  Vector<TaskDim> raw_force_sensor = Vector<TaskDim>::Zero();  // sensor frame, unfiltered
  bool has_force = true;
  bool estop_pressed = false;
  bool device_ok = true;                                    // read() returned Status::kOk
};

/// Copy the raw fields of one hal::Measurement (and the read status, tick) into `in`.
template <int Dof, int TaskDim>
inline void fill_from_measurement(SupervisorInput<Dof, TaskDim>& in, const hal::Measurement<Dof, TaskDim>& m,
                                  hal::Status status, std::uint64_t tick) noexcept {
  in.device_time_ns = m.device_time_ns;
  in.tick = tick;
  in.raw_joint_position = m.joint_position;
  in.raw_joint_velocity = m.joint_velocity;
  in.has_joint_velocity = m.has_joint_velocity;
  in.raw_force_sensor = m.force_sensor;
  in.has_force = m.has_force;
  in.estop_pressed = m.estop_pressed;
  in.device_ok = status == hal::Status::kOk;
}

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
  int max_missed_ticks = 3;
  double safe_damping = 40.0;                 // B_s [N·s/m]
  double damping_time_s = 0.5;
  double ramp_time_s = 0.5;
  bool safe_gravity_hold = true;
  bool gravity_in_request = true;             // the law's τ includes g(q) (for the force check);
                                              // factory.hpp supervisor_params() sets it from the law

  void validate() const {
    const char* s = "safety";
    detail::check_range_each<Dof>(tau_limit, s, "tau_limit", 0.0, std::numeric_limits<double>::infinity());
    detail::check_range(force_limit_N, s, "force_limit_N", 0.0, 1e5);
    detail::check_range(velocity_limit, s, "velocity_limit", 0.0, 1e3);
    detail::check_range_each<Dof>(q_margin, s, "q_margin", 0.0, 1e9);
    detail::check_range(workspace_stiffness, s, "workspace_stiffness", 0.0, 1e7);
    detail::check_range(workspace_damping, s, "workspace_damping", 0.0, 1e5);
    detail::check_range(workspace_fault_depth, s, "workspace_fault_depth", 0.0, 10.0);
    detail::check_range(frozen_ticks, s, "frozen_ticks", 2, 100000);
    detail::check_range(frozen_force_change_N, s, "frozen_force_change_N", 0.0, 1e5);
    detail::check_range(max_stale_ticks, s, "max_stale_ticks", 1, 100000);
    detail::check_range(max_missed_ticks, s, "max_missed_ticks", 1, 100000);
    detail::check_range(safe_damping, s, "safe_damping", 0.0, 1e5);
    detail::check_range(damping_time_s, s, "damping_time_s", 0.0, 100.0);
    detail::check_range(ramp_time_s, s, "ramp_time_s", 0.0, 100.0);
  }

  /// Limits from the model (ActuatorLimits, and workspace_min/max where the model has them).
  template <RobotModel M>
  static SafetyParams from_model(const M& model) {
    SafetyParams p;
    for (int i = 0; i < Dof; ++i) {
      double lim = model.limits.tau_peak[i];
      if (!(lim > 0.0)) lim = model.limits.tau_continuous[i];
      p.tau_limit[i] = lim > 0.0 ? lim : std::numeric_limits<double>::infinity();
    }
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
    const char* s = "safety";
    p.tau_limit = detail::read_vector<Dof>(cfg, s, "tau_limit", p.tau_limit);
    p.force_limit_N = detail::read_scalar(cfg, s, "force_limit_N", p.force_limit_N);
    p.qd_limit = detail::read_vector<Dof>(cfg, s, "qd_limit", p.qd_limit);
    p.velocity_limit = detail::read_scalar(cfg, s, "velocity_limit", p.velocity_limit);
    p.q_margin = detail::read_vector<Dof>(cfg, s, "q_margin", p.q_margin);
    p.workspace_min = detail::read_vector<TaskDim>(cfg, s, "workspace_min", p.workspace_min);
    p.workspace_max = detail::read_vector<TaskDim>(cfg, s, "workspace_max", p.workspace_max);
    p.workspace_stiffness = detail::read_scalar(cfg, s, "workspace_stiffness", p.workspace_stiffness);
    p.workspace_damping = detail::read_scalar(cfg, s, "workspace_damping", p.workspace_damping);
    p.workspace_fault_depth = detail::read_scalar(cfg, s, "workspace_fault_depth", p.workspace_fault_depth);
    p.force_sensor_range_N = detail::read_scalar(cfg, s, "force_sensor_range_N", p.force_sensor_range_N);
    p.ft_saturation_N = detail::read_scalar(cfg, s, "ft_saturation_N", p.ft_saturation_N);
    p.frozen_ticks = static_cast<int>(detail::read_scalar(cfg, s, "frozen_ticks", p.frozen_ticks));
    p.frozen_force_change_N = detail::read_scalar(cfg, s, "frozen_force_change_N", p.frozen_force_change_N);
    p.frozen_velocity = detail::read_scalar(cfg, s, "frozen_velocity", p.frozen_velocity);
    p.max_stale_ticks = static_cast<int>(detail::read_scalar(cfg, s, "max_stale_ticks", p.max_stale_ticks));
    p.max_missed_ticks = static_cast<int>(detail::read_scalar(cfg, s, "max_missed_ticks", p.max_missed_ticks));
    p.safe_damping = detail::read_scalar(cfg, s, "safe_damping", p.safe_damping);
    p.damping_time_s = detail::read_scalar(cfg, s, "damping_time_s", p.damping_time_s);
    p.ramp_time_s = detail::read_scalar(cfg, s, "ramp_time_s", p.ramp_time_s);
    p.safe_gravity_hold = detail::read_scalar(cfg, s, "safe_gravity_hold", 1.0) != 0.0;
    detail::validate_for_file(p, cfg, s);
    return p;
  }
};

template <RobotModel M>
class SafetySupervisor final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  static constexpr int kEventCapacity = 64;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;
  using Params = SafetyParams<kDof, kTask>;
  using SupInput = SupervisorInput<kDof, kTask>;

  SafetySupervisor(const M& model, std::unique_ptr<Base> law, const Params& params)
      : model_(model), law_(std::move(law)), params_(params) {
    if (!law_) throw ConfigError("controller.safety", "law", "no law to supervise");
    params_.validate();
  }
  /// Without a law: for supervise_output() after a law the caller runs itself.
  SafetySupervisor(const M& model, const Params& params) : model_(model), params_(params) { params_.validate(); }

  // --- Controller interface: supervision with raw fields derived from `in`.
  void reset(const Input& first) noexcept override {
    safe_ = false;
    latched_ = kFaultNone;
    have_prev_ = false;
    frozen_count_ = 0;
    stale_count_ = 0;
    own_tick_ = 0;
    q_valid_ = first.joint.position.allFinite() ? first.joint.position : Vector<kDof>::Zero();
    if (law_) law_->reset(first);
  }
  Output update(const Input& in, Seconds dt) noexcept override {
    SupInput s;
    s.control = in;
    s.tick = own_tick_++;
    s.device_time_ns = static_cast<std::int64_t>(std::llround(in.time_s * 1e9));
    s.raw_joint_position = in.joint.position;
    s.raw_force_sensor = in.force_world;
    return supervise(s, dt);
  }

  /// One supervised tick: checks, the law (only while not in safe mode and the
  /// inputs are valid), the workspace walls, the request checks, the latch and
  /// the clamp. noexcept, allocation-free; never returns |τ_i| > tau_limit_i.
  Output supervise(const SupInput& s, Seconds dt) noexcept {
    const std::uint32_t active = check_inputs(s);
    Output out;
    const bool run_law = !safe_ && (active & kInputInvalid) == 0;
    if (run_law && law_) out = law_->update(s.control, dt);
    return finish(s, active, run_law, out);
  }

  /// The same checks when the law has already run (the real-time loop's safety
  /// stage, runtime::SafetyStage): `out` holds the law's output and is replaced
  /// by the supervised one.
  void supervise_output(const SupInput& s, Output& out) noexcept {
    const std::uint32_t active = check_inputs(s);
    const bool law_valid = !safe_ && (active & kInputInvalid) == 0;
    out = finish(s, active, law_valid, out);
  }

  /// Leave safe mode: only when no fault is active now. Resets the law from `in`.
  bool reset_faults(const Input& in) noexcept {
    if (!safe_) return true;
    if (active_ != kFaultNone) return false;
    safe_ = false;
    latched_ = kFaultNone;
    frozen_count_ = 0;
    stale_count_ = 0;
    if (law_) law_->reset(in);
    push_event({in.time_s, kFaultNone, false});
    return true;
  }

  /// Drain one event (oldest first). RT-safe.
  bool pop_event(SafetyEvent& e) noexcept {
    if (count_ == 0) return false;
    e = events_[static_cast<std::size_t>(head_)];
    head_ = (head_ + 1) % kEventCapacity;
    --count_;
    return true;
  }
  std::uint64_t dropped_events() const noexcept { return dropped_; }

  bool safe_mode() const noexcept { return safe_; }
  std::uint32_t fault_bits() const noexcept { return latched_; }
  /// Faults detected on the last tick (not latched).
  std::uint32_t active_faults() const noexcept { return active_; }
  const Params& params() const noexcept { return params_; }
  Base* law() noexcept { return law_.get(); }

 private:
  static constexpr std::uint32_t kInputInvalid = kFaultNaN | kFaultEncoderFrozen | kFaultStaleData |
                                                 kFaultMissedTicks | kFaultDevice | kFaultEstop |
                                                 kFaultSensorRange | kFaultForceSaturated;

  Output finish(const SupInput& s, std::uint32_t active, bool law_valid, Output out) noexcept {
    const Input& in = s.control;
    std::uint32_t request_faults = kFaultNone;
    if (law_valid) {
      // Workspace boundary: a stiff damped wall beyond the box.
      const Vector<kTask> f_wall = workspace_force(in.task);
      if (f_wall.squaredNorm() > 0.0) {
        out.tau_joint.noalias() += jacobian(model_, in.joint.position).transpose() * f_wall;
      }
      request_faults = check_request(in, out.tau_joint);
    }
    const std::uint32_t now = active | request_faults;
    active_ = now;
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
    if (in.joint.position.allFinite() && (active & kFaultEncoderFrozen) == 0) q_valid_ = in.joint.position;
    if (safe_) {
      const double energy = out.passivity_energy_J;
      out = Output{};
      out.passivity_energy_J = energy;
      out.tau_joint = safe_torque(in, active);
    }
    clamp_torque(out.tau_joint);
    out.fault_bits |= latched_;
    out.safe_mode = out.safe_mode || safe_;
    return out;
  }

  std::uint32_t check_inputs(const SupInput& s) noexcept {
    const Input& in = s.control;
    std::uint32_t f = kFaultNone;
    if (s.estop_pressed) f |= kFaultEstop;
    if (!s.device_ok) f |= kFaultDevice;
    const bool finite = in.joint.position.allFinite() && in.joint.velocity.allFinite() &&
                        in.task.position.allFinite() && in.task.velocity.allFinite() &&
                        in.force_world.allFinite() && in.tau_measured.allFinite() &&
                        s.raw_joint_position.allFinite() && (!s.has_force || s.raw_force_sensor.allFinite()) &&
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
      if (s.has_force) {
        if (in.force_world.norm() > params_.force_sensor_range_N) f |= kFaultSensorRange;
        if (s.raw_force_sensor.cwiseAbs().maxCoeff() >= params_.ft_saturation_N) f |= kFaultForceSaturated;
      }
      if (workspace_depth(in.task.position) > params_.workspace_fault_depth) f |= kFaultWorkspace;
    }
    // Watchdog: timestamps and ticks.
    if (have_prev_) {
      const std::uint64_t gap = s.tick > prev_tick_ ? s.tick - prev_tick_ - 1 : 0;
      if (s.device_time_ns <= prev_time_ns_) {
        ++stale_count_;
      } else {
        stale_count_ = 0;
      }
      if (stale_count_ >= params_.max_stale_ticks) f |= kFaultStaleData;
      const std::uint64_t missed = gap + static_cast<std::uint64_t>(stale_count_);
      if (missed >= static_cast<std::uint64_t>(params_.max_missed_ticks)) f |= kFaultMissedTicks;
      // Frozen encoder: identical raw count while the world says it should move.
      if (finite && s.raw_joint_position == prev_raw_q_ && stale_count_ == 0) {
        if (frozen_count_ == 0) frozen_force_ref_ = in.force_world;
        ++frozen_count_;
        const bool force_moved = (in.force_world - frozen_force_ref_).norm() > params_.frozen_force_change_N;
        const bool velocity_says =
            s.has_joint_velocity && s.raw_joint_velocity.cwiseAbs().maxCoeff() > params_.frozen_velocity;
        if (frozen_count_ >= params_.frozen_ticks && (force_moved || velocity_says)) f |= kFaultEncoderFrozen;
      } else if (stale_count_ == 0) {
        frozen_count_ = 0;
      }
    }
    have_prev_ = true;
    prev_tick_ = s.tick;
    prev_time_ns_ = s.device_time_ns;
    if (s.raw_joint_position.allFinite()) prev_raw_q_ = s.raw_joint_position;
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
    const double t = safe_elapsed_s_;
    double scale = 1.0;
    if (t > params_.damping_time_s) {
      scale = params_.ramp_time_s > 0.0 ? 1.0 - (t - params_.damping_time_s) / params_.ramp_time_s : 0.0;
    }
    if (!(scale > 0.0)) return Vector<kDof>::Zero();
    const bool state_ok = (active & (kFaultNaN | kFaultEncoderFrozen)) == 0 && in.joint.position.allFinite() &&
                          in.joint.velocity.allFinite();
    const Vector<kDof> q = state_ok ? in.joint.position : q_valid_;
    Vector<kDof> tau = Vector<kDof>::Zero();
    if (state_ok) {
      const Matrix<kTask, kDof> j = jacobian(model_, q);
      tau.noalias() = j.transpose() * (-params_.safe_damping * (j * in.joint.velocity));
    }
    if (params_.safe_gravity_hold && q.allFinite()) tau += gravity(model_, q);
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
  std::unique_ptr<Base> law_;
  Params params_;
  bool safe_ = false;
  double safe_elapsed_s_ = 0.0;  // time spent in safe mode
  std::uint32_t latched_ = kFaultNone;
  std::uint32_t active_ = kFaultNone;
  bool have_prev_ = false;
  std::uint64_t prev_tick_ = 0;
  std::uint64_t own_tick_ = 0;
  std::int64_t prev_time_ns_ = 0;
  Vector<kDof> prev_raw_q_ = Vector<kDof>::Zero();
  int frozen_count_ = 0;
  Vector<kTask> frozen_force_ref_ = Vector<kTask>::Zero();
  int stale_count_ = 0;
  Vector<kDof> q_valid_ = Vector<kDof>::Zero();
  std::array<SafetyEvent, kEventCapacity> events_{};
  int head_ = 0;
  int count_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace backdrive::controllers
