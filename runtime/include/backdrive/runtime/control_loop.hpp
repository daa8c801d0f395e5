#pragma once
// The 1 kHz loop, in the spirit of libfranka's Robot::control(callback):
//
//   backdrive::runtime::ControlLoop<Model> loop(model, options);
//   loop.set_task(&task);        // optional: HoldTask (x_ref = the handle's start)
//   loop.set_safety(&stage);     // optional: the SafetySupervisor on the model's limits
//   auto result = loop.run(device, law);          // a Controller<Dof, TaskDim>
//   auto result = loop.run(device, [&](auto& state) { return torques; });   // or a callback
//
// The loop owns the schedule; every tick is runtime::Tick::step (tick.hpp):
// read → estimate → task → safety admits → law → safety applies → write →
// telemetry enqueue. Around
// it the loop keeps the absolute schedule on a thread named `bd-rt`
// (SCHED_FIFO, mlockall, CPU affinity when permitted), the statistics, the stop
// on SIGINT/SIGTERM, the stop ramp and the device lifecycle (configure →
// activate → read/write → deactivate). After each tick a simulated device is
// advanced by the period (its `advance(dt)`), then the observer, if any, sees
// the tick (tests and experiments; in real time it must not allocate).
//
// Schedule: slot k starts at t₀ + k·P (CLOCK_MONOTONIC, TIMER_ABSTIME), never
// re-anchored. A tick that ends after its slot's end is an overrun; the next
// tick then waits for the first slot that has not started. A wake-up that
// comes after later slots have started (the process was stalled, e.g. by
// SIGSTOP or a page fault storm) runs in the slot it wakes in. Either way the
// slots that passed without a tick are missed ticks, and the first tick after
// them reports them (TickTiming::skipped_slots) to the safety stage, which
// decides (the supervisor: safe mode from max_missed_ticks on; fewer are
// resumed, with the measured period). A simulated plant is advanced through
// the missed slots before that tick reads (it stays on wall time, the last
// torque held, as a drive without a watchdog holds it). Consecutive overruns
// reach the safety stage the same way (TickTiming::consecutive_overruns; the
// supervisor raises kFaultOverrun at loop.max_consecutive_overruns). Slots
// missed across the end of the run count up to that end only, and no tick
// runs after it: a run that completes accounts for duration·rate slots.
//
// Stops: a duration end, request_stop() or a signal ramp the law's torque to
// zero over ramp_down_s, then stop. Safe mode (the safety stage's call) keeps
// the loop ticking until the stage's sequence is over (settled(): the
// supervisor's damping, then its ramp to zero), then stops. A failed read or
// write stops at once (on a failed read the supervisor has written zero
// torque on that tick). An operator's stop from the command channel
// (set_commands) is the safety stage's safe mode, from the tick it is taken
// on. In ClockMode::kFast the loop does not sleep and time is simulated
// (k·P): nothing depends on the wall clock, so the same inputs give the same log.

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/controllers/safety_supervisor.hpp"
#include "backdrive/device.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/runtime/histogram.hpp"
#include "backdrive/runtime/loop_options.hpp"
#include "backdrive/runtime/realtime.hpp"
#include "backdrive/runtime/tasks.hpp"
#include "backdrive/runtime/tick.hpp"
#include "backdrive/telemetry/commands.hpp"
#include "backdrive/telemetry/record.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <functional>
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
  kOverruns,           // safe mode on kFaultOverrun (max_consecutive_overruns reached)
  kSafeMode,           // the safety stage entered safe mode (any other fault)
  kDeviceError,        // read/write returned Status::kError, or configure/activate failed
  kDeviceDeactivated,  // the device asked to be deactivated (e-stop chain, lost link)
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
  std::int64_t max_missed_in_a_row = 0;  // the longest gap (a stall shows here)
  std::int64_t overruns = 0;
  int consecutive_overruns = 0;
  int max_consecutive_overruns = 0;
  DurationHistogram wakeup_latency;  // actual − scheduled start (real time only)
  DurationHistogram compute;         // the tick: read → telemetry enqueue
  DurationHistogram period;          // measured period (real time only)
  DurationHistogram plant;           // simulated plant advance (sim devices only)
  std::int64_t telemetry_dropped = 0;
  std::uint32_t fault_bits = 0;      // every bit seen during the run
  std::int64_t fault_ticks = 0;      // ticks with any fault bit set
  std::int64_t first_fault_slot = -1;  // the slot of the first tick with a fault bit
  double loop_time_s = 0.0;          // schedule time covered (ticks + missed) · P
  double wall_time_s = 0.0;          // wall-clock duration of the run
  std::int64_t commands_accepted = 0;  // operator commands taken (set_commands)
  std::int64_t commands_rejected = 0;  // refused ones the loop logged
};

struct LoopResult {
  ExitReason reason = ExitReason::kCompleted;
  int signal_number = 0;
  int exit_status() const noexcept { return runtime::exit_status(reason, signal_number); }
};

/// One finished tick, as the observer sees it (after the plant advance).
template <int Dof, int TaskDim>
struct TickView {
  const TickTiming& timing;
  const TickClock& clock;
  const TickReport& report;
  const ControlInput<Dof, TaskDim>& input;    // the estimate and the reference
  const ControlOutput<Dof, TaskDim>& output;  // after the safety stage
  const hal::Measurement<Dof, TaskDim>& measurement;
  const hal::Command<Dof>& command;           // what was written
};

namespace detail {
template <class D>
concept AdvanceablePlant = requires(D& d, double dt) { d.advance(dt); };

/// A libfranka-style callback as a law: `cb(State&)` returns torques or a full ControlOutput.
template <int Dof, int TaskDim, class Cb>
class CallbackLaw final : public Controller<Dof, TaskDim> {
 public:
  using Input = ControlInput<Dof, TaskDim>;
  using Output = ControlOutput<Dof, TaskDim>;
  explicit CallbackLaw(Cb& cb) noexcept : cb_(cb) {}
  void reset(const Input&) noexcept override {}
  Output update(const Input& in) noexcept override {
    Input state = in;  // the callback may set its own reference (state.x_ref, state.xd_ref)
    using R = std::invoke_result_t<Cb&, Input&>;
    Output out;
    if constexpr (std::is_convertible_v<R, Output> && !std::is_convertible_v<R, Vector<Dof>>) {
      out = cb_(state);
    } else {
      static_assert(std::is_convertible_v<R, Vector<Dof>>,
                    "the callback returns Vector<Dof> torques or a ControlOutput<Dof, TaskDim>");
      out.tau_joint = cb_(state);
      out.x_ref = state.x_ref;
    }
    return out;
  }

 private:
  Cb& cb_;
};
}  // namespace detail

template <RobotModel M>
class ControlLoop {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using State = ControlInput<kDof, kTask>;
  using Output = ControlOutput<kDof, kTask>;
  using Torques = Vector<kDof>;
  using Law = Controller<kDof, kTask>;
  using Safety = SafetyStage<kDof, kTask>;
  using Task = TaskStage<kDof, kTask>;
  using DeviceBase = hal::Device<kDof, kTask>;
  using View = TickView<kDof, kTask>;
  using Observer = std::function<void(const View&)>;

  /// Throws ConfigError when the options are invalid.
  explicit ControlLoop(const M& model, LoopOptions options = {})
      : model_(model),
        options_(options),
        tick_(model, EstimatorOptions{options.velocity_cutoff_hz, options.force_cutoff_hz}),
        default_safety_(model, controllers::SafetyParams<kDof, kTask>::from_model(model)) {
    options_.validate();
    period_ns_ = options_.period_ns();
  }
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// The safety stage (not owned; nullptr: a SafetySupervisor on the model's limits).
  void set_safety(Safety* stage) noexcept { safety_ = stage; }
  /// The task stage (not owned; nullptr: HoldTask, x_ref = the handle's start).
  void set_task(Task* task) noexcept { task_ = task; }
  /// The telemetry ring (not owned; nullptr: no telemetry). On the fast clock the
  /// loop waits for room in the ring (no record is lost, the log stays
  /// deterministic); in real time a full ring drops the record and counts it.
  void set_telemetry(telemetry::TelemetryRing* ring) noexcept { ring_ = ring; }
  /// Sees every tick after the plant advance, on the ticking thread.
  void set_observer(Observer observer) { observer_ = std::move(observer); }
  /// The operator's command rings (not owned; nullptr: no commands, the
  /// default). Before each tick the loop takes every accepted command and up
  /// to kRejectionsPerTick refusals, and logs each as a BD_EVENT "command".
  /// stop: the safety stage sees TickTiming::operator_stop from that tick on
  /// (the supervisor's safe mode, kFaultOperatorStop); pause: the law's torque
  /// ramps to zero over ramp_down_s and stays there (the safety stage's own
  /// output, its workspace wall, still acts); resume: it ramps back to the law's
  /// over max(ramp_down_s, 1 s) (the task goes on while paused).
  void set_commands(telemetry::CommandRing* accepted, telemetry::CommandRing* rejected) noexcept {
    commands_accepted_ = accepted;
    commands_rejected_ = rejected;
  }
  static constexpr int kRejectionsPerTick = 2;

  /// Run `law` until the duration elapses or a stop. Configures and activates the
  /// device if it is not active, deactivates it at the end. Blocks the caller;
  /// the ticks run on the `bd-rt` thread.
  template <class Device>
    requires std::derived_from<Device, DeviceBase>
  LoopResult run(Device& device, Law& law) {
    return run_with(device, law);
  }

  /// Run a callback as the law: `callback(State&)` returns Torques or Output; it
  /// must not throw, allocate or block. It may set state.x_ref / state.xd_ref
  /// (its own reference; it starts as the task's), which telemetry then logs.
  template <class Device, class Callback>
    requires std::derived_from<Device, DeviceBase> && (!std::derived_from<std::remove_cvref_t<Callback>, Law>)
  LoopResult run(Device& device, Callback&& callback) {
    detail::CallbackLaw<kDof, kTask, std::remove_reference_t<Callback>> law(callback);
    return run_with(device, law);
  }

  /// Ask the loop to stop (torque ramped to zero). Any thread, or the law.
  void request_stop() noexcept { stop_requested_.store(true, std::memory_order_relaxed); }

  const LoopStatistics& statistics() const noexcept { return stats_; }
  const LoopOptions& options() const noexcept { return options_; }
  const M& model() const noexcept { return model_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  /// The tick (its last input, output, measurement and command).
  const Tick<M>& tick() const noexcept { return tick_; }

 private:
  enum class Phase : std::int8_t { kRunning = 0, kRamping = 1, kSafeMode = 2 };

  template <class Device>
  LoopResult run_with(Device& device, Law& law) {
    stop_requested_.store(false, std::memory_order_relaxed);
    operator_stop_ = false;
    paused_ = false;
    pause_scale_ = 1.0;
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
    struct Context {
      ControlLoop* loop;
      Device* device;
      Law* law;
    } ctx{this, &device, &law};
    auto entry = [](void* p) -> void* {
      auto* c = static_cast<Context*>(p);
      c->loop->template body<Device>(*c->device, *c->law);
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
    // Held until run() returns (the loop thread is joined first).
    const CpuLatencyHold cpu_latency(request.enable ? request.cpu_dma_latency_us : -1);
    if (cpu_latency.held()) {
      report.cpu_dma_latency_us = request.cpu_dma_latency_us;
    } else if (request.enable && request.cpu_dma_latency_us >= 0) {
      report.problems += std::string(report.problems.empty() ? "" : "; ") + cpu_latency.why();
    }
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

  void push_stats(double time_s, std::int64_t utime) noexcept {
    telemetry::Record r;
    r.kind = telemetry::RecordKind::kStats;
    r.utime = utime;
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
      s.telemetry_dropped = sink_.dropped();
    }
    s.fault_bits = stats_.fault_bits;
    sink_.push(r);
  }

  template <class Device>
  void body(Device& device, Law& law) noexcept {
    const bool fast = options_.clock == ClockMode::kFast;
    const std::int64_t P = period_ns_;
    const double P_s = static_cast<double>(P) * 1e-9;
    Safety* safety = safety_ != nullptr ? safety_ : &default_safety_;
    Task* task = task_ != nullptr ? task_ : &default_task_;
    sink_.attach(ring_, fast);
    sink_.reset_counts();
    tick_.set_stages(task, &law, safety);
    tick_.set_telemetry(ring_ != nullptr ? &sink_ : nullptr);
    tick_.reset();
    {
      // Scheduling actually in force on this thread, for the statistics messages.
      int policy = 0;
      sched_param sp{};
      rt_fifo_ = pthread_getschedparam(pthread_self(), &policy, &sp) == 0 && policy == SCHED_FIFO;
    }
    const std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
    const std::int64_t total_slots =
        options_.duration_s > 0.0 ? std::llround(options_.duration_s * options_.rate_hz) : kNever;
    const std::int64_t ramp_slots = std::max<std::int64_t>(0, std::llround(options_.ramp_down_s * options_.rate_hz));
    const std::int64_t duration_ramp_start = total_slots == kNever ? kNever : std::max<std::int64_t>(0, total_slots - ramp_slots);
    // Safe mode waits for the safety stage's sequence, at most this long.
    const std::int64_t safe_mode_cap = std::llround(10.0 * options_.rate_hz);
    const std::int64_t rt_offset = fast ? 0 : realtime_offset_ns();
    const std::int64_t origin = fast ? 0 : monotonic_ns() + P;  // slot 0: one period from now
    const std::int64_t stats_every = std::max<std::int64_t>(1, std::llround(options_.stats_period_s * options_.rate_hz));
    Phase phase = Phase::kRunning;
    ExitReason reason = ExitReason::kCompleted;
    std::int64_t ramp_end = kNever;
    std::int64_t safe_since = 0;
    std::int64_t next_stats_slot = stats_every;
    std::int64_t prev_wake = 0;
    std::int64_t k = 0;           // the next slot to run
    std::int64_t last_slot = -1;  // the slot of the last tick run
    std::int64_t pending_skip = 0;  // slots skipped after an overrun, reported on the next tick
    bool first = true;
    bool device_failed = false;
    TickTiming timing;
    timing.max_consecutive_overruns = options_.max_consecutive_overruns;
    TickClock clock;
    TickReport rep;

    auto begin_ramp = [&](ExitReason why, std::int64_t from_slot) noexcept {
      if (phase != Phase::kRunning) return;
      phase = Phase::kRamping;
      reason = why;
      ramp_end = std::min(total_slots, from_slot + ramp_slots);
      sink_.event(telemetry::EventType::kMode, 1, "ramping torque to zero", clock.time_s, clock.utime);
    };

    sink_.event(telemetry::EventType::kStart, 0, fast ? "start (fast clock)" : "start (real-time clock)", 0.0,
                fast ? 0 : (monotonic_ns() + rt_offset) / 1000);

    while (k < total_slots || phase == Phase::kSafeMode) {
      // --- wake: the slot we are in, and what was missed since the last tick
      std::int64_t slot = k;
      std::int64_t wake = origin + k * P;
      if (!fast) {
        const std::int64_t scheduled = origin + k * P;
        sleep_until_ns(scheduled);
        wake = monotonic_ns();
        stats_.wakeup_latency.record(wake - scheduled);
        slot = std::max(k, (wake - origin) / P);  // a late wake-up runs in the slot it wakes in
        if (!first) stats_.period.record(wake - prev_wake);
      }
      // A wake-up at or after the run's last slot (a stall across the end of the
      // duration or of a ramp) counts the slots up to that end and ticks no more:
      // a run of duration·rate slots accounts for exactly that many.
      const std::int64_t stop_slot = phase == Phase::kSafeMode ? kNever : std::min(total_slots, ramp_end);
      const bool past_the_end = slot >= stop_slot;
      const std::int64_t skipped = pending_skip + (std::min(slot, stop_slot) - k);
      pending_skip = 0;
      if (skipped > 0) {
        stats_.missed_ticks += skipped;
        stats_.max_missed_in_a_row = std::max(stats_.max_missed_in_a_row, skipped);
        if constexpr (detail::AdvanceablePlant<Device>) {
          device.advance(static_cast<double>(skipped) * P_s);  // the plant stays on wall time
        }
      }
      if (past_the_end) break;  // the zero torque below, as after the last tick
      timing.slot = slot;
      timing.skipped_slots = skipped;
      clock.period_s = (first || fast) ? P_s : static_cast<double>(wake - prev_wake) * 1e-9;
      clock.time_s = fast ? static_cast<double>(slot) * P_s : static_cast<double>(wake - origin) * 1e-9;
      clock.utime = fast ? (slot * P) / 1000 : (wake + rt_offset) / 1000;
      clock.phase = static_cast<std::int8_t>(phase == Phase::kRamping ? 1 : (phase == Phase::kSafeMode ? 2 : 0));
      clock.torque_scale = 1.0;
      if (phase == Phase::kRamping) {
        clock.torque_scale = ramp_slots > 0 ? std::clamp(static_cast<double>(ramp_end - slot) / static_cast<double>(ramp_slots), 0.0, 1.0)
                                            : 0.0;
      }
      if (commands_accepted_ != nullptr || commands_rejected_ != nullptr) take_commands(clock);
      timing.operator_stop = operator_stop_;
      if (paused_ || pause_scale_ < 1.0) {
        // Down over ramp_down_s; back up over at least 1 s, since the task went
        // on while paused and the reference may be a move away from the hand.
        const std::int64_t up_slots = std::max<std::int64_t>(ramp_slots, std::llround(options_.rate_hz));
        const double step = 1.0 / static_cast<double>(std::max<std::int64_t>(1, paused_ ? ramp_slots : up_slots));
        pause_scale_ = std::clamp(pause_scale_ + (paused_ ? -step : step), 0.0, 1.0);
        clock.torque_scale = std::min(clock.torque_scale, pause_scale_);
      }
      prev_wake = wake;
      first = false;

      // --- the tick
      last_slot = slot;
      const std::int64_t c0 = monotonic_ns();
      rep = tick_.step(device, timing, clock);
      const std::int64_t c1 = monotonic_ns();
      stats_.compute.record(c1 - c0);
      ++stats_.ticks;
      stats_.fault_bits |= rep.fault_bits;
      if (rep.fault_bits != 0U) {
        ++stats_.fault_ticks;
        if (stats_.first_fault_slot < 0) stats_.first_fault_slot = slot;
      }

      // --- the plant (simulated devices): one period of simulated time
      if constexpr (detail::AdvanceablePlant<Device>) {
        device.advance(P_s);
        stats_.plant.record(monotonic_ns() - c1);
      }
      if (observer_) {
        const View view{timing, clock, rep, tick_.input(), tick_.output(), tick_.measurement(), tick_.command()};
        observer_(view);
      }

      // --- device failures end the run now (the torque is already cut)
      if (rep.read_status != hal::Status::kOk || rep.write_status != hal::Status::kOk) {
        const hal::Status bad = rep.read_status != hal::Status::kOk ? rep.read_status : rep.write_status;
        reason = bad == hal::Status::kDeactivate ? ExitReason::kDeviceDeactivated : ExitReason::kDeviceError;
        device_failed = true;
        break;
      }

      // --- deadline, next slot
      std::int64_t next = slot + 1;
      if (!fast) {
        const std::int64_t end = monotonic_ns();
        if (end > origin + (slot + 1) * P) {
          ++stats_.overruns;
          ++stats_.consecutive_overruns;
          stats_.max_consecutive_overruns = std::max(stats_.max_consecutive_overruns, stats_.consecutive_overruns);
          timing.previous_overrun = true;
          if (stats_.consecutive_overruns == options_.max_consecutive_overruns) {
            sink_.event(telemetry::EventType::kOverrun, stats_.consecutive_overruns, "consecutive overruns",
                        clock.time_s, clock.utime);
          }
        } else {
          stats_.consecutive_overruns = 0;
          timing.previous_overrun = false;
        }
        timing.consecutive_overruns = stats_.consecutive_overruns;
        next = std::max(slot + 1, (end - origin + P - 1) / P);  // the first slot not yet started
        pending_skip = next - (slot + 1);
      }

      // --- stop conditions
      if (rep.safe_mode && phase != Phase::kSafeMode) {
        phase = Phase::kSafeMode;
        safe_since = slot;
        reason = (rep.fault_bits & kFaultOverrun) != 0U ? ExitReason::kOverruns : ExitReason::kSafeMode;
        sink_.event(telemetry::EventType::kMode, 2, "safe mode: the safety stage's sequence, then stop", clock.time_s,
                    clock.utime);
      }
      if (phase == Phase::kSafeMode) {
        if (rep.settled || next - safe_since >= safe_mode_cap) break;
      } else if (phase == Phase::kRunning) {
        if (options_.handle_signals && StopSignalLatch::pending() != 0) {
          begin_ramp(ExitReason::kSignal, next);
        } else if (stop_requested_.load(std::memory_order_relaxed)) {
          begin_ramp(ExitReason::kStopRequested, next);
        } else if (next >= duration_ramp_start) {
          begin_ramp(ExitReason::kCompleted, duration_ramp_start);
        }
      }
      if (next >= next_stats_slot && next < total_slots) {
        push_stats(clock.time_s, clock.utime);
        next_stats_slot = (next / stats_every + 1) * stats_every;
      }
      if (phase == Phase::kRamping && next >= ramp_end) break;
      k = next;
    }
    // Slots skipped by an overrun of the last tick, up to the run's end.
    if (pending_skip > 0 && phase != Phase::kSafeMode) {
      const std::int64_t tail = std::min(last_slot + 1 + pending_skip, std::min(total_slots, ramp_end)) - (last_slot + 1);
      if (tail > 0) {
        stats_.missed_ticks += tail;
        stats_.max_missed_in_a_row = std::max(stats_.max_missed_in_a_row, tail);
      }
    }
    // Zero torque before the device is deactivated by run().
    if (!device_failed) {
      hal::Command<kDof> zero;
      device.write(zero);
    }
    stats_.telemetry_dropped = sink_.dropped();
    stats_.loop_time_s = static_cast<double>(stats_.ticks + stats_.missed_ticks) * P_s;
    const std::int64_t end_utime = fast ? ((last_slot + 1) * P) / 1000 : (monotonic_ns() + rt_offset) / 1000;
    push_stats(stats_.loop_time_s, end_utime);
    sink_.event(telemetry::EventType::kStop, static_cast<std::int32_t>(reason), to_string(reason), stats_.loop_time_s,
                end_utime);
    stats_.telemetry_dropped = sink_.dropped();
    result_.reason = reason;
  }

  /// The operator's commands waiting before this tick: act on and log each.
  void take_commands(const TickClock& clock) noexcept {
    telemetry::CommandRecord c;
    auto log = [&](const telemetry::CommandRecord& r, bool taken) noexcept {
      char text[96];
      const double v[3] = {static_cast<double>(r.command), static_cast<double>(r.sequence),
                           static_cast<double>(r.size_bytes)};
      if (taken) {
        std::snprintf(text, sizeof text, "%s taken (sequence %lld, from %s)", telemetry::to_string(r.command),
                      static_cast<long long>(r.sequence), r.issuer[0] != '\0' ? r.issuer : "?");
      } else {
        std::snprintf(text, sizeof text, "refused, %s: %s, sequence %lld, %lld bytes, from %s",
                      telemetry::to_string(r.verdict), telemetry::to_string(r.command),
                      static_cast<long long>(r.sequence), static_cast<long long>(r.size_bytes),
                      r.issuer[0] != '\0' ? r.issuer : "?");
      }
      sink_.event(telemetry::EventType::kCommand, static_cast<std::int32_t>(r.verdict), v, text, clock.time_s,
                  clock.utime);
    };
    while (commands_accepted_ != nullptr && commands_accepted_->try_pop(c)) {
      if (c.verdict != telemetry::CommandVerdict::kAccepted) continue;  // only the gate pushes here
      ++stats_.commands_accepted;
      log(c, true);
      switch (c.command) {
        case telemetry::Command::kStop: operator_stop_ = true; break;
        case telemetry::Command::kPause: paused_ = true; break;
        case telemetry::Command::kResume: paused_ = false; break;
        case telemetry::Command::kNone: break;
      }
    }
    for (int i = 0; i < kRejectionsPerTick && commands_rejected_ != nullptr && commands_rejected_->try_pop(c); ++i) {
      ++stats_.commands_rejected;
      log(c, false);
    }
  }

  M model_;
  LoopOptions options_;
  std::int64_t period_ns_ = 1'000'000;
  Tick<M> tick_;
  controllers::SafetySupervisor<M> default_safety_;
  HoldTask<kDof, kTask> default_task_;
  Safety* safety_ = nullptr;
  Task* task_ = nullptr;
  telemetry::TelemetryRing* ring_ = nullptr;
  TelemetryOut sink_;
  Observer observer_;
  std::atomic<bool> stop_requested_{false};
  telemetry::CommandRing* commands_accepted_ = nullptr;
  telemetry::CommandRing* commands_rejected_ = nullptr;
  bool operator_stop_ = false;  // latched for the rest of the run
  bool paused_ = false;
  double pause_scale_ = 1.0;
  LoopStatistics stats_;
  LoopResult result_;
  bool rt_fifo_ = false;
  bool rt_locked_ = false;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(EXT, M) EXT template class ControlLoop<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP, extern)

}  // namespace backdrive::runtime
