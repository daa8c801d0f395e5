#pragma once
// The controller contract shared by every interaction law, the safety
// supervisor and the passivity layer. update() runs in the real-time thread:
// it is noexcept, allocates nothing and takes no lock.

#include "backdrive/types.hpp"

#include <cstdint>

namespace backdrive {

/// What a law sees each tick. Forces are those the environment (the patient's
/// hand) applies to the handle, F_e of 000 eq. (2)/(4), in the world frame.
template <int Dof, int TaskDim>
struct ControlInput {
  double time_s = 0.0;                              // since activation
  Seconds period{0.001};                            // measured, not nominal
  JointState<Dof> joint;                            // estimated q, q̇
  TaskState<TaskDim> task;                          // handle x, ẋ (world)
  Vector<TaskDim> force_world = Vector<TaskDim>::Zero();   // filtered F_e
  Vector<Dof> tau_measured = Vector<Dof>::Zero();   // from current/torque sensing
  // Reference from the task layer (virtual trajectory x₀, ẋ₀ of 000 eq. 3).
  Vector<TaskDim> x_ref = Vector<TaskDim>::Zero();
  Vector<TaskDim> xd_ref = Vector<TaskDim>::Zero();
};

/// Fault bits, shared by supervisor, telemetry and the loop.
enum FaultBits : std::uint32_t {
  kFaultNone = 0,
  kFaultNaN = 1u << 0,
  kFaultSensorRange = 1u << 1,
  kFaultEncoderFrozen = 1u << 2,
  kFaultForceSaturated = 1u << 3,
  kFaultTorqueLimit = 1u << 4,
  kFaultForceLimit = 1u << 5,
  kFaultVelocityLimit = 1u << 6,
  kFaultWorkspace = 1u << 7,
  kFaultStaleData = 1u << 8,
  kFaultMissedTicks = 1u << 9,
  kFaultEstop = 1u << 10,
  kFaultDevice = 1u << 11,
  kFaultOverrun = 1u << 12,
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
  std::uint32_t fault_bits = kFaultNone;
  bool safe_mode = false;
};

/// Run-time polymorphic law, so backdrive-run can pick one by name.
template <int Dof, int TaskDim>
class Controller {
 public:
  using Input = ControlInput<Dof, TaskDim>;
  using Output = ControlOutput<Dof, TaskDim>;
  virtual ~Controller() = default;
  virtual void reset(const Input& first) noexcept = 0;
  virtual Output update(const Input& in, Seconds dt) noexcept = 0;
};

}  // namespace backdrive
