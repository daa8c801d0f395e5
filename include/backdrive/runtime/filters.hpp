#pragma once
// State estimation filters of the loop, allocation-free and noexcept.
//
// Velocity from encoders: backward difference v_k = (q_k − q_{k−1}) / Δt_k over
// the MEASURED period Δt_k, then a first-order low-pass
//   y_k = y_{k−1} + α (v_k − y_{k−1}),  α = Δt_k / (Δt_k + τ),  τ = 1 / (2π f_c)
// (backward-Euler discretization of 1/(τs + 1)). f_c defaults to 50 Hz.
// Force: the same first-order low-pass on the world-frame force (f_c default 30 Hz).
// A cutoff of 0 (or less) disables the low-pass (y = input).

#include "backdrive/types.hpp"

#include <numbers>

namespace backdrive::runtime {

template <int N>
class FirstOrderLowPass {
 public:
  explicit FirstOrderLowPass(double cutoff_hz = 0.0) noexcept { set_cutoff(cutoff_hz); }
  void set_cutoff(double cutoff_hz) noexcept {
    tau_s_ = cutoff_hz > 0.0 ? 1.0 / (2.0 * std::numbers::pi * cutoff_hz) : 0.0;
  }
  double cutoff_hz() const noexcept {
    return tau_s_ > 0.0 ? 1.0 / (2.0 * std::numbers::pi * tau_s_) : 0.0;
  }
  void reset(const Vector<N>& value) noexcept {
    y_ = value;
    initialized_ = true;
  }
  const Vector<N>& update(const Vector<N>& x, double dt_s) noexcept {
    if (!initialized_ || tau_s_ <= 0.0 || dt_s <= 0.0) {
      y_ = x;
      initialized_ = true;
      return y_;
    }
    const double alpha = dt_s / (dt_s + tau_s_);
    y_ += alpha * (x - y_);
    return y_;
  }
  const Vector<N>& value() const noexcept { return y_; }

 private:
  double tau_s_ = 0.0;
  Vector<N> y_ = Vector<N>::Zero();
  bool initialized_ = false;
};

/// Backward difference + first-order low-pass; the first sample gives zero velocity.
template <int N>
class VelocityEstimator {
 public:
  explicit VelocityEstimator(double cutoff_hz = 50.0) noexcept : lowpass_(cutoff_hz) {}
  void reset(const Vector<N>& q) noexcept {
    q_prev_ = q;
    lowpass_.reset(Vector<N>::Zero());
    initialized_ = true;
  }
  const Vector<N>& update(const Vector<N>& q, double dt_s) noexcept {
    if (!initialized_ || dt_s <= 0.0) {
      reset(q);
      return lowpass_.value();
    }
    const Vector<N> raw = (q - q_prev_) / dt_s;
    q_prev_ = q;
    return lowpass_.update(raw, dt_s);
  }
  const Vector<N>& value() const noexcept { return lowpass_.value(); }
  double cutoff_hz() const noexcept { return lowpass_.cutoff_hz(); }

 private:
  FirstOrderLowPass<N> lowpass_;
  Vector<N> q_prev_ = Vector<N>::Zero();
  bool initialized_ = false;
};

}  // namespace backdrive::runtime
