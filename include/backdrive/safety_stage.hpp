#pragma once
// The safety stage of the tick (core interface; controllers::SafetySupervisor
// implements it). Each tick it sees what the tick read and where the tick sits
// in the schedule, before the law (admit) and after it (apply):
//
//   read → estimate → task → admit? → law → apply → write → telemetry
//
// admit() checks the estimated state, the raw measurement, the read status
// and the timing (missed slots, overruns); when it refuses, the law is not run
// this tick and apply() writes the stage's own (safe) output. apply() limits
// the law's output in place. Both run in the real-time thread: noexcept, no
// allocation, no lock. A stage that enters safe mode keeps the loop ticking
// until settled() (its safe sequence is over, zero torque for good).

#include "backdrive/controller.hpp"
#include "backdrive/device.hpp"

#include <cstdint>

namespace backdrive {

/// Where a tick sits in the schedule, as the loop's clock saw it.
struct TickTiming {
  std::int64_t slot = 0;              // schedule slot of this tick (t = slot · P)
  std::int64_t skipped_slots = 0;     // slots that passed without a tick since the previous tick
  bool previous_overrun = false;      // the previous tick ended after its deadline
  int consecutive_overruns = 0;       // overruns in a row up to and including the previous tick
  int max_consecutive_overruns = 10;  // the loop's limit (loop.max_consecutive_overruns)
  bool operator_stop = false;         // an operator's stop was taken (the command channel; latched by the loop)
};

/// Everything the safety stage sees on one tick.
template <int Dof, int TaskDim>
struct SafetyContext {
  const ControlInput<Dof, TaskDim>& input;      // the estimate (and the task's reference)
  const hal::Measurement<Dof, TaskDim>& raw;    // this tick's measurement (the last good one if the read failed)
  hal::Status read_status;                      // what device.read() returned
  const TickTiming& timing;
};

/// A discrete safety transition, logged by the tick as BD_EVENT.
struct SafetyEvent {
  double time_s = 0.0;             // ControlInput::time_s of the tick
  std::uint32_t fault_bits = 0;    // latched faults after the transition
  bool entered_safe_mode = false;  // true: in safe mode after it; false: left it (reset)
};

template <int Dof, int TaskDim>
class SafetyStage {
 public:
  using Context = SafetyContext<Dof, TaskDim>;
  using Output = ControlOutput<Dof, TaskDim>;
  virtual ~SafetyStage() = default;
  /// Before the first tick of a run.
  virtual void reset() noexcept = 0;
  /// Check this tick's inputs. false: the law must not run (safe mode, or inputs it must not see).
  virtual bool admit(const Context& ctx) noexcept = 0;
  /// Limit `out` in place: the law's output when admitted, else a zeroed Output to fill.
  /// out.safe_mode and out.fault_bits report the stage's state.
  virtual void apply(const Context& ctx, Output& out) noexcept = 0;
  /// Transitions since the last call, oldest first; false when there are none.
  virtual bool pop_event(SafetyEvent&) noexcept { return false; }
  virtual bool safe_mode() const noexcept = 0;
  /// In safe mode with its sequence finished: torque is zero from now on.
  virtual bool settled() const noexcept = 0;
};

}  // namespace backdrive
