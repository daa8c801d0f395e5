#pragma once
// The controller contract shared by every interaction law and the passivity
// layer. update() runs in the real-time thread: it is noexcept, allocates
// nothing and takes no lock. The period is ControlInput::period (measured),
// passed once.

#include "backdrive/faults.hpp"
#include "backdrive/types.hpp"

#include <cstdint>
#include <limits>

namespace backdrive {

/// The point-to-point move a task presents, for laws that shape their force
/// around it (the back-wall channel, 000 eq. 8-10, builds its slot frame from
/// it). The task's reference (x₀, ẋ₀) is then the move's minimum-jerk profile:
/// the channel renders it as the back wall.
template <int TaskDim>
struct MoveGuidance {
  bool active = false;                                // a move (or the rest after it) is presented
  Vector<TaskDim> from = Vector<TaskDim>::Zero();     // the move's start [m, world]: the slot frame's origin
  Vector<TaskDim> to = Vector<TaskDim>::Zero();       // its target [m, world]
  double move_time_s = 0.0;                           // t_m of the move's minimum-jerk profile [s]
  // 002 §3.2's third mode, for laws that have it (mic): the hand is held on the
  // path from → to (or the law's grid) by an impedance and moves freely along it.
  bool constrained = false;
  // 002 Fig. 11, for laws that have it (mic): the target moves along the task's
  // path and `to` is where it is now; the law keeps the hand within
  // lead_distance_m of it (the reference distance d_r the task adapts, smaller
  // where the path curves; NaN: the law's own value).
  bool moving_target = false;
  double lead_distance_m = std::numeric_limits<double>::quiet_NaN();
  // The aim stiffness k the task asks for [N/m] (the progressive algorithm's,
  // 000 section III); NaN: the law's own configured value.
  double aim_stiffness = std::numeric_limits<double>::quiet_NaN();
};

/// What a law sees each tick (the estimator stage fills it from the device's
/// measurement, the task stage sets the reference). Forces are those the
/// environment (the patient's hand) applies to the handle, F_e of 000 eq. (2)/(4),
/// in the world frame.
template <int Dof, int TaskDim>
struct ControlInput {
  double time_s = 0.0;                              // loop time of this tick, s since activation
  Seconds period{0.001};                            // measured period since the previous tick
  JointState<Dof> joint;                            // estimated q, q̇
  TaskState<TaskDim> task;                          // handle x, ẋ (world)
  // F_e low-passed by the estimator (loop.force_cutoff_hz): for laws that feed
  // it back through a gain (force feedback) and for display.
  Vector<TaskDim> force_world = Vector<TaskDim>::Zero();
  // F_e as sampled with the encoders (rotated to the world, not filtered): for
  // what must pair force and motion at the same instant (the natural admittance
  // model, the passivity observer's energy; docs/controllers/passivity.md).
  Vector<TaskDim> force_world_raw = Vector<TaskDim>::Zero();
  Vector<Dof> tau_measured = Vector<Dof>::Zero();   // from current/torque sensing
  // Reference from the task stage (virtual trajectory x₀, ẋ₀ of 000 eq. 3).
  Vector<TaskDim> x_ref = Vector<TaskDim>::Zero();
  Vector<TaskDim> xd_ref = Vector<TaskDim>::Zero();
  MoveGuidance<TaskDim> move{};                     // the task's current move (inactive: none)
};

/// What a law returns: joint torques plus the internals telemetry shows.
template <int Dof, int TaskDim>
struct ControlOutput {
  Vector<Dof> tau_joint = Vector<Dof>::Zero();      // N·m or N
  Vector<TaskDim> x_ref = Vector<TaskDim>::Zero();  // reference actually used
  Vector<TaskDim> stiffness = Vector<TaskDim>::Zero();      // diagonal, N/m
  Vector<TaskDim> support_force = Vector<TaskDim>::Zero();  // N, world
  double passivity_energy_J = 0.0;                  // passivity observer
  double added_damping = 0.0;                       // passivity controller
  std::uint32_t fault_bits = kFaultNone;            // a law may raise faults (e.g. kFaultIkFailed)
  bool safe_mode = false;
};

/// Run-time polymorphic law, so that the factory builds one by name.
template <int Dof, int TaskDim>
class Controller {
 public:
  using Input = ControlInput<Dof, TaskDim>;
  using Output = ControlOutput<Dof, TaskDim>;
  virtual ~Controller() = default;
  /// Called on the first tick the law runs (and after a fault reset), with that tick's input.
  virtual void reset(const Input& first) noexcept = 0;
  /// One tick; the period is in.period.
  virtual Output update(const Input& in) noexcept = 0;
};

}  // namespace backdrive
