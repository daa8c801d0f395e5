#pragma once
// The tick: the one function that performs one control tick,
//
//   read → estimate → task → (safety admits?) → law → safety → write → telemetry enqueue
//
// given where the tick sits in the schedule (TickTiming: slot, skipped slots,
// overruns) and what the clock says (TickClock: time, measured period, the stop
// ramp). It has no thread and no clock of its own: the real-time thread and
// the fast clock of runtime::ControlLoop call it; everything else that runs
// the system (the experiments, the fault tests, the benchmarks, and next the
// log re-run) runs it through ControlLoop.
//
// Stages (not owned): the estimator is the tick's own (runtime/estimator.hpp);
// the task (TaskStage), the law (Controller) and the safety stage (SafetyStage)
// are given, all three (a tick without one writes zero torque and reports a
// settled safe stop: there is no tick without a safety stage). The law runs
// only when the safety stage admits the tick, and is reset on the first tick
// it runs after not running (the first tick of a run, or after a fault reset).
//
// step() allocates nothing, locks nothing, throws nothing and does no I/O but
// the device's (and the lock-free ring push). Debug builds compiled with
// EIGEN_RUNTIME_NO_MALLOC have Eigen's malloc check armed around it.

#include "backdrive/controller.hpp"
#include "backdrive/device.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/runtime/estimator.hpp"
#include "backdrive/runtime/realtime.hpp"
#include "backdrive/safety_stage.hpp"
#include "backdrive/task_stage.hpp"
#include "backdrive/telemetry/record.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <sched.h>

namespace backdrive::runtime {

/// What the driver's clock says about this tick.
struct TickClock {
  double time_s = 0.0;        // loop time of the tick [s] (slot · P on the fast clock)
  double period_s = 0.001;    // measured period since the previous tick (the nominal one on the first)
  std::int64_t utime = 0;     // telemetry timestamp [µs]
  double torque_scale = 1.0;  // the loop's stop ramp on the law's torque (1 while running)
  std::int8_t phase = 0;      // 0 running, 1 ramping down (telemetry)
};

/// What one tick did.
struct TickReport {
  hal::Status read_status = hal::Status::kOk;
  hal::Status write_status = hal::Status::kOk;
  bool law_ran = false;
  bool safe_mode = false;
  bool settled = false;       // the safety stage's safe sequence is over
  std::uint32_t fault_bits = kFaultNone;
};

/// Where the tick's (and the loop's) records go: the telemetry ring, if any.
/// With wait_when_full (the fast clock) a full ring is waited on (bounded), so
/// a fast log loses nothing; in real time a full ring drops the record and counts it.
class TelemetryOut {
 public:
  void attach(telemetry::TelemetryRing* ring, bool wait_when_full) noexcept {
    ring_ = ring;
    wait_ = wait_when_full;
  }
  bool attached() const noexcept { return ring_ != nullptr; }
  void reset_counts() noexcept { dropped_ = 0; }
  std::int64_t dropped() const noexcept { return dropped_; }

  bool push(const telemetry::Record& r) noexcept {
    if (ring_ == nullptr) return false;
    if (ring_->try_push(r)) return true;
    if (wait_) {
      const std::int64_t give_up = monotonic_ns() + 2'000'000'000;
      while (monotonic_ns() < give_up) {
        sched_yield();
        if (ring_->try_push(r)) return true;
      }
    }
    ++dropped_;
    return false;
  }

  bool event(telemetry::EventType type, std::int32_t code, const double (&value)[3], const char* text, double time_s,
             std::int64_t utime) noexcept {
    if (ring_ == nullptr) return false;
    telemetry::Record r;
    r.kind = telemetry::RecordKind::kEvent;
    r.utime = utime;
    r.event = telemetry::EventRecord{};
    r.event.time_s = time_s;
    r.event.type = type;
    r.event.code = code;
    for (int i = 0; i < 3; ++i) r.event.value[i] = value[i];
    telemetry::copy_text(r.event.text, text);
    return push(r);
  }
  bool event(telemetry::EventType type, std::int32_t code, const char* text, double time_s, std::int64_t utime) noexcept {
    const double v[3] = {0.0, 0.0, 0.0};
    return event(type, code, v, text, time_s, utime);
  }

 private:
  telemetry::TelemetryRing* ring_ = nullptr;
  bool wait_ = false;
  std::int64_t dropped_ = 0;
};

namespace detail {
/// Write `n` doubles of an Eigen vector into a fixed array (rest zero).
template <class V, std::size_t K>
inline void copy_into(double (&dst)[K], const V& v) noexcept {
  const auto n = static_cast<std::size_t>(v.size());
  for (std::size_t i = 0; i < K; ++i) dst[i] = i < n ? v[static_cast<Eigen::Index>(i)] : 0.0;
}

class EigenMallocGuard {
 public:
  EigenMallocGuard() noexcept {
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(false);
#endif
  }
  ~EigenMallocGuard() {
#if defined(EIGEN_RUNTIME_NO_MALLOC)
    Eigen::internal::set_is_malloc_allowed(true);
#endif
  }
  EigenMallocGuard(const EigenMallocGuard&) = delete;
  EigenMallocGuard& operator=(const EigenMallocGuard&) = delete;
};
}  // namespace detail

template <RobotModel M>
class Tick {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  static_assert(kDof <= telemetry::kMaxJoints && kTask <= telemetry::kMaxTask,
                "telemetry records hold at most kMaxJoints joints and kMaxTask task axes");
  using Input = ControlInput<kDof, kTask>;
  using Output = ControlOutput<kDof, kTask>;
  using DeviceT = hal::Device<kDof, kTask>;
  using MeasurementT = hal::Measurement<kDof, kTask>;
  using CommandT = hal::Command<kDof>;
  using Task = TaskStage<kDof, kTask>;
  using Law = Controller<kDof, kTask>;
  using Safety = SafetyStage<kDof, kTask>;

  Tick(const M& model, const EstimatorOptions& estimator) : model_(model), estimator_(model, estimator) {}

  void set_stages(Task* task, Law* law, Safety* safety) noexcept {
    task_ = task;
    law_ = law;
    safety_ = safety;
  }
  void set_telemetry(TelemetryOut* sink) noexcept { sink_ = sink; }

  /// Before the first tick of a run: filters, stages, the fault bookkeeping.
  void reset() noexcept {
    estimator_.reset();
    if (safety_ != nullptr) safety_->reset();
    first_ = true;
    have_estimate_ = false;
    task_started_ = false;
    law_running_ = false;
    seen_faults_ = kFaultNone;
    device_text_ = nullptr;
    in_ = Input{};
    out_ = Output{};
    meas_ = MeasurementT{};
    cmd_ = CommandT{};
    tau_controller_.setZero();
  }

  TickReport step(DeviceT& device, const TickTiming& timing, const TickClock& clock) noexcept {
    [[maybe_unused]] const detail::EigenMallocGuard no_malloc;
    TickReport rep;
    // --- read
    rep.read_status = device.read(meas_);
    const bool read_ok = rep.read_status == hal::Status::kOk;
    if (!read_ok) device_text_ = device.status_text();  // the device's own words, for the fault event
    // --- estimate (a failed read leaves the last estimate; the safety stage then cuts the torque)
    in_.time_s = clock.time_s;
    in_.period = Seconds(clock.period_s);
    if (read_ok) {
      estimator_.estimate(meas_, first_ ? 0.0 : clock.period_s, in_);
      have_estimate_ = true;
    }
    first_ = false;
    // --- task
    TaskReference<kTask> ref;
    bool task_ran = false;
    if (task_ == nullptr || law_ == nullptr || safety_ == nullptr) return unwired(device, rep);
    if (have_estimate_) {
      if (!task_started_) {
        task_->reset(in_);
        task_started_ = true;
      }
      task_->update(in_, ref);
      task_ran = true;
      in_.x_ref = ref.x;
      in_.xd_ref = ref.xd;
      in_.move = ref.move;
    } else if (!task_started_) {
      in_.x_ref = in_.task.position;
      in_.xd_ref.setZero();
    }
    if (task_ran && ref.target_changed) {
      device.set_task_target(ref.target);
      if (sink_ != nullptr) {
        double v[3] = {0.0, 0.0, 0.0};
        for (int i = 0; i < std::min(kTask, 3); ++i) v[i] = ref.target[i];
        char text[16];
        std::snprintf(text, sizeof text, "P%d", ref.target_point);
        sink_->event(telemetry::EventType::kTarget, ref.target_point, v, text, clock.time_s, clock.utime);
      }
    }
    if (task_ran && sink_ != nullptr) {
      for (int i = 0; i < ref.num_events && i < TaskReference<kTask>::kMaxEvents; ++i) {
        const TaskEvent& e = ref.events[i];
        char text[96];
        std::snprintf(text, sizeof text, "%s %s", to_string(e.kind), e.text);
        sink_->event(telemetry::EventType::kTask, static_cast<std::int32_t>(e.kind), e.value, text, clock.time_s,
                     clock.utime);
      }
    }
    if (task_ran && ref.game_ended && sink_ != nullptr) {
      telemetry::Record r;
      r.kind = telemetry::RecordKind::kGame;
      r.utime = clock.utime;
      const GameSummary& g = ref.game;
      r.game = telemetry::GameRecord{g.time_s,        g.game,       g.games,       g.moves,          g.t_m_s,
                                     g.k_N_per_m,     g.t_m_after_s, g.k_after_N_per_m, g.updated,
                                     static_cast<std::int8_t>(g.speed_level),
                                     static_cast<std::int8_t>(g.deviation_level), g.initiation, g.moving, g.aiming,
                                     g.reaching};
      sink_->push(r);
    }
    // --- safety admits, law, safety limits
    const SafetyContext<kDof, kTask> ctx{in_, meas_, rep.read_status, timing};
    const bool admitted = safety_->admit(ctx);
    out_ = Output{};
    out_.x_ref = in_.x_ref;
    if (admitted) {
      if (!law_running_) {
        law_->reset(in_);
        law_running_ = true;
      }
      out_ = law_->update(in_);
      tau_controller_ = out_.tau_joint;
      if (clock.torque_scale != 1.0) out_.tau_joint *= std::clamp(clock.torque_scale, 0.0, 1.0);
      rep.law_ran = true;
    } else {
      law_running_ = false;
      tau_controller_.setZero();
    }
    safety_->apply(ctx, out_);
    // --- write
    cmd_.joint_torque = out_.tau_joint;
    rep.write_status = device.write(cmd_);
    // --- report and telemetry
    rep.safe_mode = out_.safe_mode;
    rep.settled = safety_->settled();
    rep.fault_bits = out_.fault_bits;
    if (sink_ != nullptr) publish(clock, timing, rep.read_status);
    return rep;
  }

  const Input& input() const noexcept { return in_; }
  const Output& output() const noexcept { return out_; }
  const MeasurementT& measurement() const noexcept { return meas_; }
  const CommandT& command() const noexcept { return cmd_; }
  /// The law's torque before the stop ramp and the safety stage (0 when it did not run).
  const Vector<kDof>& controller_torque() const noexcept { return tau_controller_; }
  const Estimator<M>& estimator() const noexcept { return estimator_; }
  const M& model() const noexcept { return model_; }

 private:
  /// A tick without its three stages (a wiring error): zero torque, and the
  /// report of a settled safe stop, so the driver ends the run.
  TickReport unwired(DeviceT& device, TickReport rep) noexcept {
    out_ = Output{};
    out_.safe_mode = true;
    cmd_ = CommandT{};
    rep.write_status = device.write(cmd_);
    rep.safe_mode = true;
    rep.settled = true;
    return rep;
  }

  void publish(const TickClock& clock, const TickTiming& timing, hal::Status read_status) noexcept {
    const std::uint32_t new_faults = out_.fault_bits & ~seen_faults_;
    if (new_faults != 0U) {
      seen_faults_ |= new_faults;
      char names[96];
      const std::size_t n = format_fault_names(new_faults, names, sizeof names);
      // A device fault says why in the device's words ("device: node 2: heartbeat lost ...").
      if ((new_faults & kFaultDevice) != 0U && device_text_ != nullptr && device_text_[0] != '\0' && n + 2 < sizeof names) {
        std::snprintf(names + n, sizeof names - n, ": %s", device_text_);
      }
      sink_->event(telemetry::EventType::kFault, static_cast<std::int32_t>(new_faults), names, clock.time_s, clock.utime);
    }
    if (safety_ != nullptr) {
      SafetyEvent se;
      while (safety_->pop_event(se)) {
        const double v[3] = {se.time_s, 0.0, 0.0};
        char text[96];
        char names[80];
        format_fault_names(se.fault_bits, names, sizeof names);
        std::snprintf(text, sizeof text, "%s: %s", se.entered_safe_mode ? "safe mode" : "faults reset", names);
        sink_->event(se.entered_safe_mode ? telemetry::EventType::kSafeMode : telemetry::EventType::kMode,
                    static_cast<std::int32_t>(se.fault_bits), v, text, clock.time_s, clock.utime);
      }
    }
    telemetry::Record r;
    r.kind = telemetry::RecordKind::kState;
    r.utime = clock.utime;
    r.state = telemetry::StateRecord{};
    auto& s = r.state;
    s.tick = timing.slot;
    s.time_s = clock.time_s;
    s.period_s = clock.period_s;
    s.num_joints = static_cast<std::int8_t>(kDof);
    s.num_task = static_cast<std::int8_t>(kTask);
    s.phase = clock.phase;
    s.safe_mode = out_.safe_mode;
    s.fault_bits = out_.fault_bits;
    detail::copy_into(s.q, in_.joint.position);
    detail::copy_into(s.qd, in_.joint.velocity);
    detail::copy_into(s.tau_commanded, cmd_.joint_torque);
    detail::copy_into(s.tau_controller, tau_controller_);
    detail::copy_into(s.tau_measured, in_.tau_measured);
    detail::copy_into(s.x, in_.task.position);
    detail::copy_into(s.xd, in_.task.velocity);
    detail::copy_into(s.force_world, in_.force_world);
    detail::copy_into(s.x_ref, out_.x_ref);
    detail::copy_into(s.xd_ref, in_.xd_ref);
    detail::copy_into(s.stiffness, out_.stiffness);
    detail::copy_into(s.support_force, out_.support_force);
    s.passivity_energy_J = out_.passivity_energy_J;
    s.added_damping = out_.added_damping;
    s.skipped_slots = timing.skipped_slots;
    s.previous_overrun = timing.previous_overrun;
    s.consecutive_overruns = timing.consecutive_overruns;
    s.torque_scale = clock.torque_scale;
    s.read_status = static_cast<std::int8_t>(read_status);
    s.has_joint_velocity = meas_.has_joint_velocity;
    s.has_force = meas_.has_force;
    s.has_handle_position = meas_.has_handle_position;
    s.estop_pressed = meas_.estop_pressed;
    s.device_time_ns = meas_.device_time_ns;
    detail::copy_into(s.raw_joint_position, meas_.joint_position);
    detail::copy_into(s.raw_joint_velocity, meas_.joint_velocity);
    detail::copy_into(s.raw_motor_torque, meas_.motor_torque);
    detail::copy_into(s.raw_force_sensor, meas_.force_sensor);
    for (int i = 0; i < kTask; ++i) {
      for (int j = 0; j < kTask; ++j) s.raw_rotation_world_sensor[i * kTask + j] = meas_.rotation_world_sensor(i, j);
    }
    detail::copy_into(s.raw_handle_position, meas_.handle_position);
    sink_->push(r);
  }

  M model_;
  Estimator<M> estimator_;
  Task* task_ = nullptr;
  Law* law_ = nullptr;
  Safety* safety_ = nullptr;
  TelemetryOut* sink_ = nullptr;
  bool first_ = true;
  bool have_estimate_ = false;
  bool task_started_ = false;
  bool law_running_ = false;
  std::uint32_t seen_faults_ = kFaultNone;
  const char* device_text_ = nullptr;  // the device's status_text() after a failed read (its own buffer)
  Input in_{};
  Output out_{};
  MeasurementT meas_{};
  CommandT cmd_{};
  Vector<kDof> tau_controller_ = Vector<kDof>::Zero();
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_RUNTIME_INSTANCES_TICK(EXT, M) EXT template class Tick<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_RUNTIME_INSTANCES_TICK, extern)

}  // namespace backdrive::runtime
