#pragma once
// Sensor models of the simulated device: incremental encoders (quantization,
// optional velocity measurement with noise) and a force/torque sensor at the
// handle (sensor-frame rotation, first-order bandwidth, bias, white noise,
// saturation). Sampled once per tick; noexcept and allocation-free.

#include "backdrive/hal/sim/random.hpp"
#include "backdrive/types.hpp"

#include <cmath>
#include <limits>

namespace backdrive::hal::sim {

inline constexpr double kTwoPi = 6.283185307179586;

/// Quantum [rad] of an encoder with `counts_per_rev` counts per revolution (0: ideal).
constexpr double quantum_from_counts_per_rev(double counts_per_rev) noexcept {
  return counts_per_rev > 0.0 ? kTwoPi / counts_per_rev : 0.0;
}
/// Quantum [m] of a linear encoder (or a screw-driven joint measured in metres).
constexpr double quantum_from_counts_per_metre(double counts_per_metre) noexcept {
  return counts_per_metre > 0.0 ? 1.0 / counts_per_metre : 0.0;
}

template <int Dof>
struct EncoderParams {
  /// Position quantum per joint [rad or m]; 0 = ideal (no quantization).
  Vector<Dof> quantum = Vector<Dof>::Zero();
  /// The device also reports joint velocities (a tachometer or the drive's estimate).
  bool measure_velocity = false;
  Vector<Dof> velocity_noise_std = Vector<Dof>::Zero();  // rad/s or m/s
};

/// Quantization to the nearest count: q_meas = Δ·round(q/Δ), so the reading
/// is unbiased and moves in steps of exactly Δ.
template <int Dof>
Vector<Dof> quantize(const Vector<Dof>& q, const Vector<Dof>& quantum) noexcept {
  Vector<Dof> out = q;
  for (int i = 0; i < Dof; ++i) {
    const double d = quantum(i);
    if (d > 0.0 && std::isfinite(q(i))) out(i) = d * std::floor(q(i) / d + 0.5);
  }
  return out;
}

/// Rotation sensor -> world for a sensor turned by `yaw_rad` about the world
/// z axis (TaskDim 2 and 3; 6: force and torque alike); identity for TaskDim 1.
template <int TaskDim>
Matrix<TaskDim> yaw_rotation(double yaw_rad) noexcept {
  Matrix<TaskDim> r = Matrix<TaskDim>::Identity();
  if constexpr (TaskDim >= 2) {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    for (int k = 0; k < (TaskDim == 6 ? 6 : 3); k += 3) {
      if (k + 1 >= TaskDim) break;
      r(k, k) = c;
      r(k, k + 1) = -s;
      r(k + 1, k) = s;
      r(k + 1, k + 1) = c;
    }
  } else {
    (void)yaw_rad;
  }
  return r;
}

/// An encoder at the handle (output side of the transmission), world frame.
template <int TaskDim>
struct HandleEncoderParams {
  bool enabled = false;
  Vector<TaskDim> quantum = Vector<TaskDim>::Zero();  // m per count; 0 = ideal
};

template <int TaskDim>
struct ForceSensorParams {
  bool enabled = true;
  double noise_std_N = 0.0;                               // white noise per axis per sample
  Vector<TaskDim> bias_N = Vector<TaskDim>::Zero();       // sensor frame
  double bandwidth_hz = 0.0;                              // first-order cut-off; 0 = unfiltered
  double saturation_N = std::numeric_limits<double>::infinity();  // per axis, sensor frame
  Matrix<TaskDim> rotation_world_sensor = Matrix<TaskDim>::Identity();
};

/// F/T sensor: F_s = sat(LPF(R_wsᵀ·F_world) + bias + noise). The low-pass is
/// the exact discretization of a first-order filter at the sample period:
/// y += (1 − e^(−2π f_c dt))·(x − y); it starts from zero at reset.
template <int TaskDim>
class ForceSensor {
 public:
  using VecX = Vector<TaskDim>;
  ForceSensor() = default;
  explicit ForceSensor(const ForceSensorParams<TaskDim>& p) : p_(p) {}
  void reset() noexcept {
    filtered_ = VecX::Zero();
    saturated_ = false;
  }
  /// One sample of the force the environment applies to the handle (world frame).
  VecX sample(const VecX& force_world, double dt, SimRng& rng) noexcept {
    const VecX f_sensor = p_.rotation_world_sensor.transpose() * force_world;
    if (p_.bandwidth_hz > 0.0 && dt > 0.0) {
      const double a = 1.0 - std::exp(-kTwoPi * p_.bandwidth_hz * dt);
      filtered_ += a * (f_sensor - filtered_);
    } else {
      filtered_ = f_sensor;
    }
    VecX out = filtered_ + p_.bias_N;
    if (p_.noise_std_N > 0.0) {
      for (int i = 0; i < TaskDim; ++i) out(i) += p_.noise_std_N * rng.gaussian();
    }
    saturated_ = false;
    for (int i = 0; i < TaskDim; ++i) {
      if (out(i) > p_.saturation_N) {
        out(i) = p_.saturation_N;
        saturated_ = true;
      } else if (out(i) < -p_.saturation_N) {
        out(i) = -p_.saturation_N;
        saturated_ = true;
      }
    }
    return out;
  }
  bool saturated() const noexcept { return saturated_; }
  const ForceSensorParams<TaskDim>& params() const noexcept { return p_; }

 private:
  ForceSensorParams<TaskDim> p_{};
  VecX filtered_ = VecX::Zero();
  bool saturated_ = false;
};

}  // namespace backdrive::hal::sim
