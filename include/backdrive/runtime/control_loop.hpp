#pragma once
// The public 1 kHz loop, in the spirit of libfranka's Robot::control(callback):
//
//   backdrive::runtime::ControlLoop<Model> loop(model, options);
//   auto result = loop.run(device, [&](const auto& state) {
//     return torques;   // Vector<Dof>, or a full ControlOutput<Dof, TaskDim>
//   });
//
// The callback gets the estimated state and the MEASURED period (state.period)
// and returns joint torques. The library keeps everything around it: the
// absolute schedule on a thread named `bd-rt` (SCHED_FIFO, mlockall, CPU
// affinity when permitted), the estimation filters, the safety stage, the
// statistics, the telemetry ring, the stop on SIGINT/SIGTERM and the device
// lifecycle (configure → activate → read/write → deactivate).
//
// Each tick: read → estimate → callback → safety → write → telemetry enqueue,
// then (simulated devices) advance the plant by the period. The tick allocates
// nothing, locks nothing, throws nothing; debug builds compiled with
// EIGEN_RUNTIME_NO_MALLOC have Eigen's malloc check armed around it.
//
// Schedule: slot k starts at t₀ + k·P (CLOCK_MONOTONIC, TIMER_ABSTIME), never
// re-anchored. A tick that ends after t₀ + (k+1)·P is an overrun. The next tick
// runs in the first slot that has not started yet (at least k+1): slots whose
// start passed are skipped and counted (missed ticks), never run back to back,
// so the law never sees a period shorter than the schedule's. N consecutive overruns bring a safe stop. In ClockMode::kFast the loop
// does not sleep and time is simulated (k·P): nothing depends on the wall
// clock, so the same inputs give the same log.

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/hal/device.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/runtime/filters.hpp"
#include "backdrive/runtime/histogram.hpp"
#include "backdrive/runtime/loop_options.hpp"
#include "backdrive/runtime/realtime.hpp"
#include "backdrive/runtime/safety.hpp"
#include "backdrive/telemetry/record.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <type_traits>
#include <utility>

#include <pthread.h>
#include <sched.h>

namespace backdrive::runtime {

/// How a run ended.
enum class ExitReason : std::uint8_t {
  kCompleted = 0,      // the duration elapsed
  kStopRequested,      // request_stop()
  kSignal,             // SIGINT or SIGTERM
  kOverruns,           // max_consecutive_overruns reached
  kSafeMode,           // the safety stage entered safe mode (NaN, e-stop, supervisor)
  kDeviceError,        // read/write returned Status::kError, or configure/activate failed
  kDeviceDeactivated,  // the device asked to be deactivated
};
const char* to_string(ExitReason r) noexcept;
/// Process exit status for a reason: 0 completed or stop requested, 128+signal
/// for a signal (130 SIGINT, 143 SIGTERM), 3 overruns, 4 device error,
/// 5 device deactivated, 6 safe mode.
int exit_status(ExitReason r, int signal_number) noexcept;

struct LoopStatistics {
  ClockMode clock = ClockMode::kRealTime;
  RealtimeReport realtime;
  std::int64_t ticks = 0;
  std::int64_t missed_ticks = 0;
  std::int64_t overruns = 0;
  int consecutive_overruns = 0;
  int max_consecutive_overruns = 0;
  DurationHistogram wakeup_latency;  // actual − scheduled start (real time only)
  DurationHistogram compute;         // read → telemetry enqueue
  DurationHistogram period;          // measured period (real time only)
  DurationHistogram plant;           // simulated plant advance (sim devices only)
  std::int64_t telemetry_dropped = 0;
  std::uint32_t fault_bits = 0;      // every bit seen during the run
  std::int64_t fault_ticks = 0;      // ticks with any fault bit set
  double loop_time_s = 0.0;          // schedule time covered (ticks + missed) · P
  double wall_time_s = 0.0;          // wall-clock duration of the run
};

struct LoopResult {
  ExitReason reason = ExitReason::kCompleted;
  int signal_number = 0;
  int exit_status() const noexcept { return runtime::exit_status(reason, signal_number); }
};

namespace detail {
template <class D>
concept AdvanceablePlant = requires(D& d, double dt) { d.advance(dt); };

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
class ControlLoop {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  static_assert(kDof <= telemetry::kMaxJoints && kTask <= telemetry::kMaxTask,
                "telemetry records hold at most kMaxJoints joints and kMaxTask task axes");
  using State = ControlInput<kDof, kTask>;
  using Output = ControlOutput<kDof, kTask>;
  using Torques = Vector<kDof>;
  using Safety = SafetyStage<kDof, kTask>;
  using DeviceBase = hal::Device<kDof, kTask>;

  /// Throws ConfigError when the options are invalid.
  explicit ControlLoop(const M& model, LoopOptions options = {})
      : model_(model), options_(options), default_safety_(model.limits) {
    options_.validate();
    period_ns_ = options_.period_ns();
  }
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// The safety stage (not owned; nullptr: the built-in LimitSafety on the model's limits).
  void set_safety(Safety* stage) noexcept { safety_ = stage; }
  /// The telemetry ring (not owned; nullptr: no telemetry). In kFast mode the
  /// loop waits for room in the ring (no sample is lost, the log stays
  /// deterministic); in real time a full ring drops the sample and counts it.
  void set_telemetry(telemetry::TelemetryRing* ring) noexcept { ring_ = ring; }

  /// Run until the duration elapses or a stop. Configures and activates the
  /// device if it is not active, deactivates it at the end. Blocks the caller;
  /// the ticks run on the `bd-rt` thread. `callback(State&)` (or const State&)
  /// returns Torques or Output; it must not throw, allocate or block. It may set
  /// state.x_ref / state.xd_ref (its reference), which telemetry then logs.
  template <class Device, class Callback>
    requires std::derived_from<Device, DeviceBase>
  LoopResult run(Device& device, Callback&& callback) {
    stop_requested_.store(false, std::memory_order_relaxed);
    stats_ = LoopStatistics{};
    stats_.clock = options_.clock;
    result_ = LoopResult{};
    if (!device.active()) {
      if (device.configure() != hal::Status::kOk || device.activate() != hal::Status::kOk) {
        result_.reason = ExitReason::kDeviceError;
        return result_;
      }
    }
    std::optional<StopSignalLatch> latch;
    if (options_.handle_signals) {
      StopSignalLatch::clear();
      latch.emplace();
    }
    using Cb = std::remove_reference_t<Callback>;
    struct Context {
      ControlLoop* loop;
      Device* device;
      Cb* callback;
    } ctx{this, &device, &callback};
    auto entry = [](void* p) -> void* {
      auto* c = static_cast<Context*>(p);
      c->loop->template body<Device, Cb>(*c->device, *c->callback);
      return nullptr;
    };
    RealtimeRequest request = options_.realtime;
    if (options_.clock == ClockMode::kFast) request.enable = false;  // no deadline: no FIFO hog
    RealtimeReport report;
    report.requested = request.enable;
    if (request.enable && request.lock_memory) {
      std::string why;
      report.memory_locked = lock_process_memory(&why);
      if (!report.memory_locked) report.problems += "mlockall: " + why;
    }
    rt_locked_ = report.memory_locked;
    const std::int64_t wall0 = monotonic_ns();
    block_stop_signals();  // the ticking threads inherit a mask without SIGINT/SIGTERM
    std::uint64_t thread = 0;
    try {
      thread = start_thread("bd-rt", +entry, &ctx, request, &report);
    } catch (...) {
      unblock_stop_signals();
      device.deactivate();
      throw;
    }
    unblock_stop_signals();
    if (options_.print_warnings && !report.problems.empty()) {
      std::fprintf(stderr, "%s\n", report.warning_line().c_str());
    }
    stats_.realtime = report;  // the ticking thread never reads this member
    join_thread(thread);
    stats_.wall_time_s = static_cast<double>(monotonic_ns() - wall0) * 1e-9;
    device.deactivate();
    if (result_.reason == ExitReason::kSignal) result_.signal_number = StopSignalLatch::pending();
    return result_;
  }

  /// Ask the loop to stop (torque ramped to zero). Any thread, or the callback.
  void request_stop() noexcept { stop_requested_.store(true, std::memory_order_relaxed); }

  /// Enqueue an event from inside the callback (real-time thread only).
  bool emit_event(telemetry::EventType type, std::int32_t code, const double (&value)[3],
                  const char* text) noexcept {
    telemetry::Record r;
    r.kind = telemetry::RecordKind::kEvent;
    r.utime = tick_utime_;
    r.event = telemetry::EventRecord{};
    r.event.time_s = tick_time_s_;
    r.event.type = type;
    r.event.code = code;
    for (int i = 0; i < 3; ++i) r.event.value[i] = value[i];
    telemetry::copy_text(r.event.text, text);
    return push(r);
  }
  /// A target change of the task layer (BD_EVENT "target").
  bool emit_target(int index, const Vector<kTask>& target, const char* text = "target") noexcept {
    double v[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < std::min(kTask, 3); ++i) v[i] = target[i];
    return emit_event(telemetry::EventType::kTarget, index, v, text);
  }

  const LoopStatistics& statistics() const noexcept { return stats_; }
  const LoopOptions& options() const noexcept { return options_; }
  const M& model() const noexcept { return model_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  enum class Phase : std::int8_t { kRunning = 0, kRamping = 1, kStopped = 2 };

  bool push(const telemetry::Record& r) noexcept {
    if (ring_ == nullptr) return false;
    if (ring_->try_push(r)) return true;
    if (options_.clock == ClockMode::kFast) {
      // No deadline in fast mode: wait for the consumer (bounded, in case none runs).
      const std::int64_t give_up = monotonic_ns() + 2'000'000'000;
      while (monotonic_ns() < give_up) {
        sched_yield();
        if (ring_->try_push(r)) return true;
      }
    }
    ++stats_.telemetry_dropped;
    return false;
  }

  void push_stats(double time_s) noexcept {
    telemetry::Record r;
    r.kind = telemetry::RecordKind::kStats;
    r.utime = tick_utime_;
    r.stats = telemetry::StatsRecord{};
    auto& s = r.stats;
    const bool fast = options_.clock == ClockMode::kFast;
    s.time_s = time_s;
    s.clock_mode = static_cast<std::int8_t>(options_.clock);
    s.realtime_scheduling = rt_fifo_;
    s.memory_locked = rt_locked_;
    s.ticks = stats_.ticks;
    s.missed_ticks = stats_.missed_ticks;
    s.overruns = stats_.overruns;
    s.consecutive_overruns = stats_.consecutive_overruns;
    s.max_consecutive_overruns = stats_.max_consecutive_overruns;
    if (!fast) {  // wall-clock figures would make a --fast log non-reproducible
      s.wakeup_latency_max_us = 1e-3 * static_cast<double>(stats_.wakeup_latency.max_ns());
      s.wakeup_latency_p999_us = 1e-3 * static_cast<double>(stats_.wakeup_latency.quantile_ns(0.999));
      s.compute_max_us = 1e-3 * static_cast<double>(stats_.compute.max_ns());
      s.compute_p999_us = 1e-3 * static_cast<double>(stats_.compute.quantile_ns(0.999));
      s.compute_mean_us = 1e-3 * stats_.compute.mean_ns();
      s.period_min_us = 1e-3 * static_cast<double>(stats_.period.min_ns());
      s.period_max_us = 1e-3 * static_cast<double>(stats_.period.max_ns());
      s.telemetry_dropped = stats_.telemetry_dropped;
    }
    s.fault_bits = stats_.fault_bits;
    push(r);
  }

  void push_simple_event(telemetry::EventType type, std::int32_t code, const char* text) noexcept {
    const double v[3] = {0.0, 0.0, 0.0};
    emit_event(type, code, v, text);
  }

  template <class Device, class Cb>
  void body(Device& device, Cb& callback) noexcept {
    using Measurement = typename DeviceBase::MeasurementT;
    using Command = typename DeviceBase::CommandT;
    const bool fast = options_.clock == ClockMode::kFast;
    const std::int64_t P = period_ns_;
    const double P_s = static_cast<double>(P) * 1e-9;
    Safety& safety = safety_ != nullptr ? *safety_ : default_safety_;
    safety.reset();
    {
      // Scheduling actually in force on this thread, for the statistics messages.
      int policy = 0;
      sched_param sp{};
      rt_fifo_ = pthread_getschedparam(pthread_self(), &policy, &sp) == 0 && policy == SCHED_FIFO;
    }
    VelocityEstimator<kDof> velocity(options_.velocity_cutoff_hz);
    FirstOrderLowPass<kDof> velocity_lp(options_.velocity_cutoff_hz);
    FirstOrderLowPass<kTask> force_lp(options_.force_cutoff_hz);
    Measurement meas;
    Command cmd;
    State in;
    const std::int64_t total_slots =
        options_.duration_s > 0.0 ? std::llround(options_.duration_s * options_.rate_hz)
                                  : std::numeric_limits<std::int64_t>::max();
    const std::int64_t ramp_slots = std::max<std::int64_t>(0, std::llround(options_.ramp_down_s * options_.rate_hz));
    std::int64_t ramp_end = std::numeric_limits<std::int64_t>::max();
    const std::int64_t duration_ramp_start =
        total_slots == std::numeric_limits<std::int64_t>::max() ? total_slots
                                                                : std::max<std::int64_t>(0, total_slots - ramp_slots);
    const std::int64_t rt_offset = fast ? 0 : realtime_offset_ns();
    const std::int64_t origin = fast ? 0 : monotonic_ns() + P;  // slot 0: one period from now
    const std::int64_t stats_every = std::max<std::int64_t>(1, std::llround(options_.stats_period_s * options_.rate_hz));
    Phase phase = Phase::kRunning;
    ExitReason reason = ExitReason::kCompleted;
    std::uint32_t seen_faults = 0;
    std::int64_t next_stats_slot = stats_every;
    std::int64_t prev_wake = 0;
    std::int64_t k = 0;
    bool first = true;
    bool device_failed = false;

    auto begin_stop = [&](ExitReason why, std::int64_t from_slot) noexcept {
      if (phase != Phase::kRunning) return;
      phase = Phase::kRamping;
      reason = why;
      ramp_end = std::min(total_slots, from_slot + ramp_slots);
      push_simple_event(telemetry::EventType::kMode, 1, "ramping torque to zero");
    };

    tick_utime_ = fast ? 0 : (monotonic_ns() + rt_offset) / 1000;
    tick_time_s_ = 0.0;
    push_simple_event(telemetry::EventType::kStart, 0, fast ? "start (fast clock)" : "start (real-time clock)");

    while (k < total_slots) {
      const std::int64_t scheduled = origin + k * P;
      std::int64_t wake = scheduled;
      if (!fast) {
        sleep_until_ns(scheduled);
        wake = monotonic_ns();
        stats_.wakeup_latency.record(wake - scheduled);
      }
      const double dt = (first || fast) ? P_s : static_cast<double>(wake - prev_wake) * 1e-9;
      if (!first && !fast) stats_.period.record(wake - prev_wake);
      prev_wake = wake;
      tick_time_s_ = fast ? static_cast<double>(k) * P_s : static_cast<double>(wake - origin) * 1e-9;
      tick_utime_ = fast ? (k * P) / 1000 : (wake + rt_offset) / 1000;

      const std::int64_t c0 = monotonic_ns();
      {
        [[maybe_unused]] const detail::EigenMallocGuard no_malloc;
        // --- read
        const hal::Status rs = device.read(meas);
        if (rs != hal::Status::kOk) {
          reason = rs == hal::Status::kError ? ExitReason::kDeviceError : ExitReason::kDeviceDeactivated;
          device_failed = true;
          cmd.joint_torque.setZero();
          device.write(cmd);
          if (meas.estop_pressed) {
            // The e-stop chain cut the drives: zero torque on this very tick, and the
            // log says why the run ends (the supervisor never sees this tick).
            stats_.fault_bits |= kFaultEstop;
            push_simple_event(telemetry::EventType::kSafeMode, static_cast<std::int32_t>(kFaultEstop),
                              "e-stop: device deactivated, zero torque");
          }
          break;
        }
        // --- estimate
        in.time_s = tick_time_s_;
        in.period = Seconds(dt);
        in.joint.position = meas.joint_position;
        if (meas.has_joint_velocity) {
          in.joint.velocity = velocity_lp.update(meas.joint_velocity, dt);
        } else {
          in.joint.velocity = velocity.update(meas.joint_position, dt);
        }
        in.task.position = forward_kinematics(model_, in.joint.position);
        in.task.velocity.noalias() = jacobian(model_, in.joint.position) * in.joint.velocity;
        if (meas.has_force) {
          const Vector<kTask> f_world = meas.rotation_world_sensor * meas.force_sensor;
          in.force_world = force_lp.update(f_world, dt);
        } else {
          in.force_world.setZero();
        }
        in.tau_measured = meas.motor_torque;
        if (first) {
          hold_ = in.task.position;
          if (!hold_.allFinite()) hold_.setZero();
        }
        in.x_ref = hold_;
        in.xd_ref.setZero();

        // --- law
        Output out;
        // The callback may set in.x_ref / in.xd_ref (its task layer's reference):
        // telemetry then logs them.
        using R = std::invoke_result_t<Cb&, State&>;
        if constexpr (std::is_convertible_v<R, Output> && !std::is_convertible_v<R, Torques>) {
          out = callback(in);
        } else {
          static_assert(std::is_convertible_v<R, Torques>,
                        "the callback returns Vector<Dof> torques or a ControlOutput<Dof, TaskDim>");
          out.tau_joint = callback(in);
          out.x_ref = in.x_ref;
        }
        const Torques tau_controller = out.tau_joint;
        // --- ramp on a stop
        if (phase == Phase::kRamping) {
          const double scale =
              ramp_slots > 0 ? std::clamp(static_cast<double>(ramp_end - k) / static_cast<double>(ramp_slots), 0.0, 1.0)
                             : 0.0;
          out.tau_joint *= scale;
        }
        // --- safety
        safety.apply(in, meas, out);
        // --- write
        cmd.joint_torque = out.tau_joint;
        const hal::Status ws = device.write(cmd);
        if (ws != hal::Status::kOk) {
          reason = ws == hal::Status::kError ? ExitReason::kDeviceError : ExitReason::kDeviceDeactivated;
          device_failed = true;
          break;
        }
        // --- bookkeeping and telemetry
        ++stats_.ticks;
        stats_.fault_bits |= out.fault_bits;
        if (out.fault_bits != 0U) ++stats_.fault_ticks;
        const std::uint32_t new_faults = out.fault_bits & ~seen_faults;
        if (new_faults != 0U) {
          seen_faults |= new_faults;
          push_simple_event(telemetry::EventType::kFault, static_cast<std::int32_t>(new_faults), "fault");
        }
        SafetyEvent se;
        while (safety.pop_event(se)) {
          const double v[3] = {se.time_s, 0.0, 0.0};
          emit_event(se.entered_safe_mode ? telemetry::EventType::kSafeMode : telemetry::EventType::kFault,
                     static_cast<std::int32_t>(se.fault_bits), v,
                     se.entered_safe_mode ? "supervisor: safe mode" : "supervisor: fault");
        }
        if (out.safe_mode && phase == Phase::kRunning) {
          push_simple_event(telemetry::EventType::kSafeMode, static_cast<std::int32_t>(out.fault_bits),
                            "safe mode: stopping");
          begin_stop(ExitReason::kSafeMode, k + 1);
        }
        if (ring_ != nullptr) {
          telemetry::Record r;
          r.kind = telemetry::RecordKind::kState;
          r.utime = tick_utime_;
          r.state = telemetry::StateRecord{};
          auto& s = r.state;
          s.tick = k;
          s.time_s = tick_time_s_;
          s.period_s = dt;
          s.num_joints = static_cast<std::int8_t>(kDof);
          s.num_task = static_cast<std::int8_t>(kTask);
          s.phase = static_cast<std::int8_t>(phase);
          s.safe_mode = out.safe_mode;
          s.fault_bits = out.fault_bits;
          detail::copy_into(s.q, in.joint.position);
          detail::copy_into(s.qd, in.joint.velocity);
          detail::copy_into(s.tau_commanded, cmd.joint_torque);
          detail::copy_into(s.tau_controller, tau_controller);
          detail::copy_into(s.tau_measured, in.tau_measured);
          detail::copy_into(s.x, in.task.position);
          detail::copy_into(s.xd, in.task.velocity);
          detail::copy_into(s.force_world, in.force_world);
          detail::copy_into(s.x_ref, out.x_ref);
          detail::copy_into(s.xd_ref, in.xd_ref);
          detail::copy_into(s.stiffness, out.stiffness);
          detail::copy_into(s.support_force, out.support_force);
          s.passivity_energy_J = out.passivity_energy_J;
          s.added_damping = out.added_damping;
          push(r);
        }
      }
      const std::int64_t c1 = monotonic_ns();
      stats_.compute.record(c1 - c0);
      first = false;

      // --- the plant (simulated devices): one period of simulated time
      if constexpr (detail::AdvanceablePlant<Device>) {
        device.advance(P_s);
        stats_.plant.record(monotonic_ns() - c1);
      }

      // --- deadline, next slot
      std::int64_t next = k + 1;
      if (!fast) {
        const std::int64_t end = monotonic_ns();
        if (end > scheduled + P) {
          ++stats_.overruns;
          ++stats_.consecutive_overruns;
          stats_.max_consecutive_overruns = std::max(stats_.max_consecutive_overruns, stats_.consecutive_overruns);
          if (stats_.consecutive_overruns == options_.max_consecutive_overruns) {
            push_simple_event(telemetry::EventType::kOverrun, stats_.consecutive_overruns,
                              "consecutive overruns: safe stop");
            begin_stop(ExitReason::kOverruns, k + 1);
          }
        } else {
          stats_.consecutive_overruns = 0;
        }
        next = std::max(k + 1, (end - origin + P - 1) / P);  // first slot not yet started
        if (next > k + 1) {
          const std::int64_t skipped = std::min(next, total_slots) - (k + 1);
          stats_.missed_ticks += skipped;
          if constexpr (detail::AdvanceablePlant<Device>) {
            device.advance(static_cast<double>(skipped) * P_s);  // keep the plant on wall time
          }
        }
      }
      // --- stop conditions
      if (phase == Phase::kRunning) {
        if (options_.handle_signals && StopSignalLatch::pending() != 0) {
          begin_stop(ExitReason::kSignal, next);
        } else if (stop_requested_.load(std::memory_order_relaxed)) {
          begin_stop(ExitReason::kStopRequested, next);
        } else if (next >= duration_ramp_start) {
          begin_stop(ExitReason::kCompleted, duration_ramp_start);
        }
      }
      if (next >= next_stats_slot && next < total_slots) {
        push_stats(tick_time_s_);
        next_stats_slot = (next / stats_every + 1) * stats_every;
      }
      if (phase == Phase::kRamping && next >= ramp_end) break;
      k = next;
    }
    // Zero torque before the device is deactivated by run().
    if (!device_failed) {
      cmd.joint_torque.setZero();
      device.write(cmd);
    }
    stats_.loop_time_s = static_cast<double>(stats_.ticks + stats_.missed_ticks) * P_s;
    tick_time_s_ = stats_.loop_time_s;
    tick_utime_ = fast ? (std::min(k + 1, total_slots) * P) / 1000 : (monotonic_ns() + rt_offset) / 1000;
    push_stats(tick_time_s_);
    push_simple_event(telemetry::EventType::kStop, static_cast<std::int32_t>(reason), to_string(reason));
    result_.reason = reason;
  }

  M model_;
  LoopOptions options_;
  std::int64_t period_ns_ = 1'000'000;
  LimitSafety<kDof, kTask> default_safety_;
  Safety* safety_ = nullptr;
  telemetry::TelemetryRing* ring_ = nullptr;
  std::atomic<bool> stop_requested_{false};
  LoopStatistics stats_;
  LoopResult result_;
  Vector<kTask> hold_ = Vector<kTask>::Zero();
  std::int64_t tick_utime_ = 0;
  double tick_time_s_ = 0.0;
  bool rt_fifo_ = false;
  bool rt_locked_ = false;
};

}  // namespace backdrive::runtime
