#pragma once
// Minimum-jerk trajectories (Hogan 1984; Flash & Hogan 1985).
//
// Closed form (feed-forward), 000 eq. (8) and 002 eq. (13):
//   s(τ) = 10τ³ − 15τ⁴ + 6τ⁵,  τ = (t − t₀)/(t_f − t₀) ∈ [0, 1]
//   (000 eq. 8 prints 16τ⁵: a misprint, s(1) would be 11; see shared/papers/README.md)
//   x(t) = x₀ + (x_f − x₀)·s(τ)
//
// Feedback form (Hoff & Arbib 1993), 002 eq. (14), per axis, D = t_f − t:
//   x⃛ = −60/D³·(x − x_f) − 36/D²·ẋ − 9/D·ẍ
// From any state (x, ẋ, ẍ) this is the jerk of the minimum-jerk path that reaches
// x_f at rest at t_f, so a perturbed movement re-plans to the same end time. The
// gains grow like 1/D³, so D is floored at `min_horizon_ticks` ticks, and from
// t_f on the generator holds the target.

#include "backdrive/types.hpp"

#include <algorithm>
#include <cmath>

namespace backdrive {

/// The normalized minimum-jerk profile and its first two derivatives with respect to τ.
struct MinJerkProfile {
  double s = 0.0;     // 10τ³ − 15τ⁴ + 6τ⁵
  double ds = 0.0;    // 30τ² − 60τ³ + 30τ⁴
  double dds = 0.0;   // 60τ − 180τ² + 120τ³
};

/// 000 eq. (8) corrected, 002 eq. (13). τ is clamped to [0, 1].
constexpr MinJerkProfile min_jerk_profile(double tau) noexcept {
  const double t = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
  const double t2 = t * t;
  const double t3 = t2 * t;
  return {t3 * (10.0 - 15.0 * t + 6.0 * t2),
          t2 * (30.0 - 60.0 * t + 30.0 * t2),
          t * (60.0 - 180.0 * t + 120.0 * t2)};
}

template <int N>
struct MinJerkSample {
  Vector<N> position = Vector<N>::Zero();
  Vector<N> velocity = Vector<N>::Zero();
  Vector<N> acceleration = Vector<N>::Zero();
};

/// Feed-forward minimum-jerk move from rest at x₀ (time t₀) to rest at x_f (time t₀ + T).
template <int N>
class MinJerkTrajectory {
 public:
  MinJerkTrajectory() = default;
  MinJerkTrajectory(const Vector<N>& start, const Vector<N>& goal, double start_time_s,
                    double duration_s) noexcept
      : start_(start), goal_(goal), t0_(start_time_s), duration_(std::max(duration_s, 1e-9)) {}

  MinJerkSample<N> sample(double time_s) const noexcept {
    const double tau = (time_s - t0_) / duration_;
    const MinJerkProfile p = min_jerk_profile(tau);
    const Vector<N> delta = goal_ - start_;
    MinJerkSample<N> out;
    out.position = start_ + delta * p.s;
    if (tau > 0.0 && tau < 1.0) {
      out.velocity = delta * (p.ds / duration_);
      out.acceleration = delta * (p.dds / (duration_ * duration_));
    }
    return out;
  }

  const Vector<N>& start() const noexcept { return start_; }
  const Vector<N>& goal() const noexcept { return goal_; }
  double start_time() const noexcept { return t0_; }
  double duration() const noexcept { return duration_; }
  double end_time() const noexcept { return t0_ + duration_; }

 private:
  Vector<N> start_ = Vector<N>::Zero();
  Vector<N> goal_ = Vector<N>::Zero();
  double t0_ = 0.0;
  double duration_ = 1.0;
};

/// Hoff-Arbib feedback minimum-jerk generator, 002 eq. (14), stepped at a fixed period.
/// Each step integrates (14) exactly from the current state, so an unperturbed move
/// matches the closed form (13) and a perturbed one follows the re-planned quintic.
template <int N>
class HoffArbibGenerator {
 public:
  /// period_s: the step the generator is advanced by (the control period).
  /// min_horizon_ticks: floor of D = t_f − t in periods (gains bounded by 60/(k·dt)³).
  explicit HoffArbibGenerator(double period_s = 0.001, int min_horizon_ticks = 3) noexcept
      : dt_(period_s > 0.0 ? period_s : 0.001),
        min_horizon_s_(std::max(1, min_horizon_ticks) * dt_) {}

  /// Start a move from rest at `start` at time t0 to `goal` at time t_f.
  void start(const Vector<N>& start, const Vector<N>& goal, double t0_s, double tf_s) noexcept {
    state_.position = start;
    state_.velocity.setZero();
    state_.acceleration.setZero();
    goal_ = goal;
    time_ = t0_s;
    tf_ = tf_s;
  }

  /// Perturb the state mid-move (e.g. the hand was pushed); the generator re-plans
  /// from this state to the same goal and end time.
  void set_state(const MinJerkSample<N>& state) noexcept { state_ = state; }
  /// Move the goal (a moving target); the end time stays.
  void set_goal(const Vector<N>& goal) noexcept { goal_ = goal; }
  void set_end_time(double tf_s) noexcept { tf_ = tf_s; }

  /// Advance by one period and return the new state.
  const MinJerkSample<N>& step() noexcept {
    const double remaining = tf_ - time_;
    if (remaining <= 0.5 * dt_) {
      // At or past t_f: hold the target at rest.
      state_.position = goal_;
      state_.velocity.setZero();
      state_.acceleration.setZero();
    } else {
      // 002 eq. (14) is a linear ODE whose solution from the current state (x, ẋ, ẍ)
      // is the minimum-jerk quintic that reaches x_f at rest after the horizon D:
      //   x(σ) = x + ẋσ + ẍσ²/2 + c₃σ³ + c₄σ⁴ + c₅σ⁵,  6c₃ = x⃛(0) = −60e/D³ − 36ẋ/D² − 9ẍ/D.
      // Advancing along it by one period integrates (14) exactly (no hold on the jerk).
      const double d = std::max(remaining, min_horizon_s_);  // floored horizon
      const double h = std::min(dt_, remaining);
      const double d2 = d * d, d3 = d2 * d, d4 = d3 * d, d5 = d4 * d;
      const Vector<N> e = goal_ - state_.position;
      const Vector<N>& v = state_.velocity;
      const Vector<N>& a = state_.acceleration;
      const Vector<N> c3 = (20.0 * e - 12.0 * d * v - 3.0 * d2 * a) / (2.0 * d3);
      const Vector<N> c4 = (-30.0 * e + 16.0 * d * v + 3.0 * d2 * a) / (2.0 * d4);
      const Vector<N> c5 = (12.0 * e - 6.0 * d * v - d2 * a) / (2.0 * d5);
      const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
      const Vector<N> x_next = state_.position + v * h + a * (h2 / 2.0) + c3 * h3 + c4 * h4 + c5 * h5;
      const Vector<N> v_next = v + a * h + 3.0 * c3 * h2 + 4.0 * c4 * h3 + 5.0 * c5 * h4;
      const Vector<N> a_next = a + 6.0 * c3 * h + 12.0 * c4 * h2 + 20.0 * c5 * h3;
      state_.position = x_next;
      state_.velocity = v_next;
      state_.acceleration = a_next;
    }
    time_ += dt_;
    return state_;
  }

  const MinJerkSample<N>& state() const noexcept { return state_; }
  const Vector<N>& goal() const noexcept { return goal_; }
  double time() const noexcept { return time_; }
  double end_time() const noexcept { return tf_; }
  double period() const noexcept { return dt_; }
  bool finished() const noexcept { return tf_ - time_ <= 0.5 * dt_; }

 private:
  double dt_;
  double min_horizon_s_;
  MinJerkSample<N> state_{};
  Vector<N> goal_ = Vector<N>::Zero();
  double time_ = 0.0;
  double tf_ = 0.0;
};

}  // namespace backdrive
