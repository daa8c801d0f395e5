#pragma once
// The estimator stage of the tick: one device measurement → the law's input.
//
//   joint position   the encoder reading as read
//   joint velocity   the device's velocity (has_joint_velocity) low-passed, else
//                    the backward difference of the encoder over the measured
//                    period, low-passed (loop.velocity_cutoff_hz)
//   handle x, ẋ      forward kinematics, J(q)·q̇; a device that measures the
//                    handle's position at the handle (has_handle_position: an
//                    output-side encoder behind a compliant transmission) gives
//                    x instead, so force and position are sensed at the same
//                    point (the passivity observer needs that); ẋ stays J(q)·q̇,
//                    the actuator's, where damping is certain to dissipate
//   force_world_raw  R_ws·F_s: the F/T reading in the world frame, unfiltered
//   force_world      force_world_raw low-passed (loop.force_cutoff_hz)
//   tau_measured     the device's torque reading
//
// Which force a law takes: force feedback multiplies F_e by K_f, so it takes
// the filtered force (the sensor's noise is amplified otherwise); the natural
// admittance model and the passivity observer integrate F_e against the
// motion sampled at the same instant, and a low-pass would make the force lag
// the motion, which makes NAC's port active and hides activity from the
// observer, so they take the raw force (docs/controllers/passivity.md).
//
// All filters are backdrive::LowPass (include/backdrive/filters.hpp). estimate()
// is noexcept and allocation-free.

#include "backdrive/controller.hpp"
#include "backdrive/device.hpp"
#include "backdrive/filters.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

namespace backdrive::runtime {

struct EstimatorOptions {
  double velocity_cutoff_hz = 50.0;  // 0: no low-pass
  double force_cutoff_hz = 30.0;     // 0: no low-pass
};

template <RobotModel M>
class Estimator {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Input = ControlInput<kDof, kTask>;
  using MeasurementT = hal::Measurement<kDof, kTask>;

  Estimator(const M& model, const EstimatorOptions& options) noexcept
      : model_(model),
        options_(options),
        velocity_(options.velocity_cutoff_hz),
        velocity_lp_(options.velocity_cutoff_hz),
        force_lp_(options.force_cutoff_hz) {}

  /// Forget every filter's state (before the first tick of a run).
  void reset() noexcept {
    velocity_.clear();
    velocity_lp_.clear();
    force_lp_.clear();
  }

  /// Fill the measured part of `in` (everything but time, period and reference)
  /// from `m`, over the measured period dt_s.
  void estimate(const MeasurementT& m, double dt_s, Input& in) noexcept {
    in.joint.position = m.joint_position;
    if (m.has_joint_velocity) {
      in.joint.velocity = velocity_lp_.update(m.joint_velocity, dt_s);
    } else {
      in.joint.velocity = velocity_.update(m.joint_position, dt_s);
    }
    in.task.position = m.has_handle_position ? m.handle_position : forward_kinematics(model_, in.joint.position);
    in.task.velocity.noalias() = jacobian(model_, in.joint.position) * in.joint.velocity;
    if (m.has_force) {
      in.force_world_raw.noalias() = m.rotation_world_sensor * m.force_sensor;
      in.force_world = force_lp_.update(in.force_world_raw, dt_s);
    } else {
      in.force_world_raw.setZero();
      in.force_world.setZero();
    }
    in.tau_measured = m.motor_torque;
  }

  const EstimatorOptions& options() const noexcept { return options_; }

 private:
  M model_;
  EstimatorOptions options_;
  VelocityEstimator<kDof> velocity_;
  LowPass<kDof> velocity_lp_;
  LowPass<kTask> force_lp_;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(EXT, M) EXT template class Estimator<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR, extern)

}  // namespace backdrive::runtime
