#pragma once
// The device interface (core): a lifecycle in the spirit of ros2_control's
// hardware interfaces; the implementations live in the hal layer. configure -> activate -> (read, write)* -> deactivate, each step
// returning a status. Faults are values, never exceptions, inside the loop.
// A device that is not active writes zero torque whatever it is asked.

#include "backdrive/types.hpp"

#include <cstdint>

namespace backdrive::hal {

enum class Status : std::uint8_t {
  kOk = 0,
  kError,       // this step failed; the loop goes to safe stop
  kDeactivate,  // the device asks to be deactivated (e-stop chain, lost link)
};

/// One tick's measurements. Fields a device cannot provide keep `valid` false.
template <int Dof, int TaskDim>
struct Measurement {
  std::int64_t device_time_ns = 0;          // device timestamp
  Vector<Dof> joint_position = Vector<Dof>::Zero();   // rad or m
  Vector<Dof> joint_velocity = Vector<Dof>::Zero();   // valid if has_joint_velocity
  bool has_joint_velocity = false;
  Vector<Dof> motor_torque = Vector<Dof>::Zero();     // N·m or N, from current
  // Interaction force/torque at the handle, in the sensor frame, and the
  // rotation sensor -> world (planar robots: rotation about z).
  Vector<TaskDim> force_sensor = Vector<TaskDim>::Zero();
  Matrix<TaskDim> rotation_world_sensor = Matrix<TaskDim>::Identity();
  bool has_force = false;
  // The handle's position measured at the handle (an output-side encoder, e.g. a
  // linear scale on a screw module's carriage), world frame; valid if has_handle_position.
  Vector<TaskDim> handle_position = Vector<TaskDim>::Zero();
  bool has_handle_position = false;
  bool estop_pressed = false;
};

template <int Dof>
struct Command {
  Vector<Dof> joint_torque = Vector<Dof>::Zero();
};

template <int Dof, int TaskDim>
class Device {
 public:
  using MeasurementT = Measurement<Dof, TaskDim>;
  using CommandT = Command<Dof>;
  virtual ~Device() = default;
  // Outside the loop (may allocate, may take time).
  virtual Status configure() = 0;
  virtual Status activate() = 0;
  virtual Status deactivate() = 0;
  // Inside the loop: noexcept, allocation-free.
  virtual Status read(MeasurementT& out) noexcept = 0;
  virtual Status write(const CommandT& cmd) noexcept = 0;
  virtual bool active() const noexcept = 0;
  /// The task stage's current target [m, world]. A simulated device hands it to
  /// its simulated patient (who reaches for it); a real robot ignores it. RT-safe.
  virtual void set_task_target(const Vector<TaskDim>& target_world) noexcept { (void)target_world; }
  /// Ticks between write(cmd) and the torque reaching the amplifier: 1 when the
  /// command of tick k acts during tick k+1 (a sampled bus); laws that pair
  /// their commands with later measurements (the passivity controller) use it.
  virtual int command_latency_ticks() const noexcept { return 1; }
  /// Why the last step did not return kOk, in words ("node 3: heartbeat lost
  /// (none for 50 ms)"); empty while all is well. RT-safe: a fixed buffer.
  virtual const char* status_text() const noexcept { return ""; }
};

}  // namespace backdrive::hal
