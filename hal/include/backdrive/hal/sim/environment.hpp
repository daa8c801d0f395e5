#pragma once
// What holds the handle of the simulated robot. An Environment returns the
// force it applies to the handle (world frame, F_e of 000 eq. 2) given the
// time and the handle's state; environments with their own dynamics (the
// passive arm) integrate their state from the previous call's time to `t`.
//
// Calls must come with non-decreasing t. Plant::step(τ, env, t0, dt) calls
// force_world once per plant substep (10 kHz by default). force_world and
// set_target are noexcept and allocate nothing; constructors may allocate.
//
// Implementations: FreeSpace, SpringDamperWall, PassiveArm, ActivePatient,
// ScriptedHand. All are deterministic from reset(seed).

#include "backdrive/hal/sim/integrator.hpp"
#include "backdrive/hal/sim/random.hpp"
#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/types.hpp"

#include <Eigen/Geometry>  // cross() for 3-axis handles
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace backdrive::hal::sim {

template <int TaskDim>
class Environment {
 public:
  using VecX = Vector<TaskDim>;
  virtual ~Environment() = default;
  /// Back to the initial state; `seed` drives every random element.
  virtual void reset(std::uint64_t seed) noexcept { (void)seed; }
  /// The force the environment applies to the handle [N, world frame].
  virtual VecX force_world(double t, const TaskState<TaskDim>& handle) noexcept = 0;
  /// A new target for environments that pursue one (ActivePatient); others ignore it.
  virtual void set_target(const VecX& target_world, double t) noexcept {
    (void)target_world;
    (void)t;
  }
  /// True when force_world is a pure function of (t, handle) with no state to
  /// advance: the plant may then evaluate it at its RK4 stages (several calls
  /// per substep, at non-decreasing times).
  virtual bool stateless() const noexcept { return false; }
  /// True when the force is always zero (free space): the plant skips the coupling.
  virtual bool exerts_no_force() const noexcept { return false; }
  /// Energy stored in the environment's springs and masses [J] (0 for none).
  virtual double stored_energy() const noexcept { return 0.0; }
  virtual const char* name() const noexcept = 0;
};

namespace detail {

/// Clamp the Euclidean norm of v to at most `limit` (limit < 0: no clamp).
template <int N>
Vector<N> clamp_norm(const Vector<N>& v, double limit) noexcept {
  if (!(limit >= 0.0)) return v;
  const double n = v.norm();
  if (n > limit && n > 0.0) return v * (limit / n);
  return v;
}

/// A unit vector perpendicular to d (zero for 1-D, or for d = 0).
template <int N>
Vector<N> perpendicular(const Vector<N>& d) noexcept {
  Vector<N> p = Vector<N>::Zero();
  const double n = d.norm();
  if (!(n > 0.0)) return p;
  if constexpr (N == 2) {
    p << -d(1) / n, d(0) / n;
  } else if constexpr (N == 3) {
    // horizontal perpendicular (d × z), or d × x when d is vertical
    Vector3 u = Vector3(d(0), d(1), d(2)) / n;
    Vector3 c = u.cross(Vector3::UnitZ());
    if (c.norm() < 1e-6) c = u.cross(Vector3::UnitX());
    c.normalize();
    p << c(0), c(1), c(2);
  } else if constexpr (N > 3) {
    // Gram-Schmidt against the first axis that is not parallel
    for (int k = 0; k < N; ++k) {
      Vector<N> e = Vector<N>::Unit(k);
      Vector<N> c = e - e.dot(d / n) * (d / n);
      if (c.norm() > 1e-6) return c.normalized();
    }
  }
  return p;
}

/// A random unit vector (deterministic from the rng).
template <int N>
Vector<N> random_direction(SimRng& rng) noexcept {
  Vector<N> v;
  for (int i = 0; i < N; ++i) v(i) = rng.gaussian();
  const double n = v.norm();
  if (!(n > 1e-12)) return Vector<N>::Unit(0);
  return v / n;
}

}  // namespace detail

/// Nothing holds the handle.
template <int TaskDim>
class FreeSpace final : public Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  VecX force_world(double, const TaskState<TaskDim>&) noexcept override { return VecX::Zero(); }
  bool stateless() const noexcept override { return true; }
  bool exerts_no_force() const noexcept override { return true; }
  const char* name() const noexcept override { return "none"; }
};

/// A half-space wall: the handle penetrates when d = (p − x)·n > 0, with p a
/// point on the wall surface and n the unit normal pointing out of the wall
/// (into free space). Force = n·max(0, k·d − b·(ẋ·n)) while d > 0, else 0: the
/// wall only pushes, never pulls (no sticky damping on exit).
template <int TaskDim>
class SpringDamperWall final : public Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Params {
    VecX position = VecX::Zero();        // a point on the surface [m]
    VecX normal = VecX::Unit(0);         // out of the wall, normalized at construction
    double stiffness = 10000.0;          // N/m, >= 0
    double damping = 20.0;               // N·s/m, >= 0
  };
  explicit SpringDamperWall(const Params& p) : p_(p) {
    const double n = p_.normal.norm();
    if (!(n > 0.0) || !std::isfinite(n)) throw std::invalid_argument("wall normal must be a nonzero vector");
    if (!(p_.stiffness >= 0.0) || !(p_.damping >= 0.0)) {
      throw std::invalid_argument("wall stiffness and damping must be >= 0");
    }
    p_.normal /= n;
  }
  void reset(std::uint64_t) noexcept override { depth_ = 0.0; }
  VecX force_world(double, const TaskState<TaskDim>& h) noexcept override {
    depth_ = (p_.position - h.position).dot(p_.normal);
    if (!(depth_ > 0.0)) {
      depth_ = 0.0;
      return VecX::Zero();
    }
    const double push = p_.stiffness * depth_ - p_.damping * h.velocity.dot(p_.normal);
    return push > 0.0 ? VecX(p_.normal * push) : VecX::Zero();
  }
  bool stateless() const noexcept override { return true; }
  double stored_energy() const noexcept override { return 0.5 * p_.stiffness * depth_ * depth_; }
  /// Penetration depth at the last call [m] (0 when outside).
  double penetration() const noexcept { return depth_; }
  const Params& params() const noexcept { return p_; }
  const char* name() const noexcept override { return "wall"; }

 private:
  Params p_;
  double depth_ = 0.0;
};

/// A passive arm: a point mass m at x_a, coupled to the handle through a
/// spring-damper (k_c, b_c) and to its rest position x_r through another
/// (k_r, b_r). m·ẍ_a = −k_c(x_a − x_h) − b_c(ẋ_a − ẋ_h) − k_r(x_a − x_r) − b_r ẋ_a;
/// the force on the handle is k_c(x_a − x_h) + b_c(ẋ_a − ẋ_h). The arm state is
/// integrated with RK4 at substeps of at most max_step_s, the handle moving
/// with its last known velocity over the interval. At the first call after
/// reset the arm starts at the handle, at rest relative to it, and (unless
/// has_rest_position) takes the handle position as its rest position.
template <int TaskDim>
class PassiveArm final : public Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Params {
    double mass = 2.0;                  // kg, > 0
    double coupling_stiffness = 1000.0; // N/m
    double coupling_damping = 20.0;     // N·s/m
    double rest_stiffness = 50.0;       // N/m (muscle tone)
    double rest_damping = 5.0;          // N·s/m
    bool has_rest_position = false;
    VecX rest_position = VecX::Zero();  // m, world
    double max_step_s = 1e-4;
  };
  explicit PassiveArm(const Params& p) : p_(p) {
    if (!(p_.mass > 0.0)) throw std::invalid_argument("passive arm mass must be > 0");
    if (!(p_.coupling_stiffness >= 0.0) || !(p_.coupling_damping >= 0.0) || !(p_.rest_stiffness >= 0.0) ||
        !(p_.rest_damping >= 0.0)) {
      throw std::invalid_argument("passive arm stiffness and damping must be >= 0");
    }
    if (!(p_.max_step_s > 0.0)) p_.max_step_s = 1e-4;
  }
  void reset(std::uint64_t) noexcept override { started_ = false; }

  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    if (!started_) {
      started_ = true;
      x_a_ = h.position;
      v_a_ = h.velocity;
      rest_ = p_.has_rest_position ? p_.rest_position : h.position;
      t_ = t;
    }
    const double span = t - t_;
    if (span > 0.0) {
      const int n = std::max(1, static_cast<int>(std::ceil(span / p_.max_step_s - 1e-9)));
      const double dt = span / n;
      for (int i = 0; i < n; ++i) {
        const double s0 = t_ + i * dt - t;  // <= 0: time relative to the call
        rk4(h, s0, dt);
      }
      t_ = t;
    }
    x_h_ = h.position;
    return p_.coupling_stiffness * (x_a_ - h.position) + p_.coupling_damping * (v_a_ - h.velocity);
  }

  double stored_energy() const noexcept override {
    if (!started_) return 0.0;
    return 0.5 * p_.mass * v_a_.squaredNorm() + 0.5 * p_.coupling_stiffness * (x_a_ - x_h_).squaredNorm() +
           0.5 * p_.rest_stiffness * (x_a_ - rest_).squaredNorm();
  }
  const VecX& arm_position() const noexcept { return x_a_; }
  const VecX& arm_velocity() const noexcept { return v_a_; }
  const Params& params() const noexcept { return p_; }
  const char* name() const noexcept override { return "passive_arm"; }

 private:
  VecX accel(const VecX& x, const VecX& v, const VecX& xh, const VecX& vh) const noexcept {
    return (-p_.coupling_stiffness * (x - xh) - p_.coupling_damping * (v - vh) - p_.rest_stiffness * (x - rest_) -
            p_.rest_damping * v) /
           p_.mass;
  }
  void rk4(const TaskState<TaskDim>& h, double s0, double dt) noexcept {
    using Z = Vector<2 * TaskDim>;
    Z z;
    z.template head<TaskDim>() = x_a_;
    z.template tail<TaskDim>() = v_a_;
    // The handle moves with its last known velocity over the interval (s: time relative to the call).
    const auto f = [&](double s, const Z& y) noexcept {
      const VecX xh = h.position + h.velocity * s;
      Z dz;
      dz.template head<TaskDim>() = y.template tail<TaskDim>();
      dz.template tail<TaskDim>() = accel(y.template head<TaskDim>(), y.template tail<TaskDim>(), xh, h.velocity);
      return dz;
    };
    z = rk4_step(z, s0, dt, f);
    x_a_ = z.template head<TaskDim>();
    v_a_ = z.template tail<TaskDim>();
  }

  Params p_;
  bool started_ = false;
  double t_ = 0.0;
  VecX x_a_ = VecX::Zero();
  VecX v_a_ = VecX::Zero();
  VecX x_h_ = VecX::Zero();
  VecX rest_ = VecX::Zero();
};

/// An active patient who reaches toward the current target.
///
/// The patient's intent x_i(t) is a minimum-jerk movement (000 eq. 8 with the
/// corrected 10τ³ − 15τ⁴ + 6τ⁵, shared implementation in
/// backdrive/trajectory/min_jerk.hpp) from where the intent was when the target
/// was set to the target, starting onset_delay_s later and lasting
/// movement_duration_s, plus a perpendicular drift d·sin(πτ) (d = drift_m, its
/// sign drawn from the seed for each movement: the path bows to one side and
/// still ends on the target). The hand drives the handle through the hand-arm
/// coupling: F = clamp_|·|≤strength(k(x_i − x) + b(ẋ_i − ẋ)) + tremor + noise,
/// where tremor = A·sin(2πf·t + φ)·u with φ and the unit vector u drawn from the
/// seed, and noise is white Gaussian (force_noise_std_N per call). Before any
/// target the intent is to hold the handle where it was at the first call.
///
/// A weak arm (arm_weight_N > 0; a handle with a vertical axis, the last of a
/// 3-D or 1-D task, world z up): the patient carries carried_fraction of the
/// arm's weight W; the rest, (1 − c)·W, pulls the handle down, added to the
/// force above. A recovering patient (recovery_per_move r > 0) closes the
/// share r of the gap to carrying it all with each move it completes (at the
/// next target): c_k = 1 − (1 − c_0)(1 − r)^k in the move after k moves.
///
/// A disturbance across the path (push_N > 0, 002 Fig. 7): push_delay_s after
/// the move's onset, a half-sine pulse of peak push_N and push_duration_s
/// pushes the handle perpendicular to the straight line from the move's start
/// to its target (to the drift's side), once per move. The intent does not
/// change: the patient's own coupling then brings the hand back toward it.
template <int TaskDim>
class ActivePatient final : public Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Params {
    double strength_N = 30.0;            // max voluntary force (norm), >= 0
    double onset_delay_s = 0.2;          // reaction time after a new target, >= 0
    double movement_duration_s = 1.5;    // minimum-jerk duration, > 0
    double drift_m = 0.0;                // peak perpendicular deviation of the intent
    double tremor_amplitude_N = 0.0;     // >= 0
    double tremor_frequency_hz = 5.0;    // >= 0
    double stiffness = 400.0;            // hand-arm coupling N/m, >= 0
    double damping = 30.0;               // N·s/m, >= 0
    double force_noise_std_N = 0.0;      // >= 0
    double arm_weight_N = 0.0;           // W, the arm's weight at the handle (0: none), >= 0
    double carried_fraction = 1.0;       // c_0: the share of W the patient carries, in [0, 1]
    double recovery_per_move = 0.0;      // r: the share of (1 − c) recovered with each target, in [0, 1]
    double push_N = 0.0;                 // peak of the perpendicular push (0: none), >= 0
    double push_delay_s = 0.5;           // after the move's onset, >= 0
    double push_duration_s = 0.2;        // > 0
  };
  /// The handle axis that points up (the last of a 3-D or 1-D handle; none in a planar one).
  static constexpr int kVertical = TaskDim == 2 ? -1 : TaskDim - 1;

  explicit ActivePatient(const Params& p) : p_(p) {
    if (!(p_.strength_N >= 0.0) || !(p_.onset_delay_s >= 0.0) || !(p_.movement_duration_s > 0.0) ||
        !(p_.tremor_amplitude_N >= 0.0) || !(p_.tremor_frequency_hz >= 0.0) || !(p_.stiffness >= 0.0) ||
        !(p_.damping >= 0.0) || !(p_.force_noise_std_N >= 0.0) || !std::isfinite(p_.drift_m)) {
      throw std::invalid_argument("patient parameters out of range");
    }
    if (!(p_.arm_weight_N >= 0.0) || !std::isfinite(p_.arm_weight_N) || !(p_.carried_fraction >= 0.0) ||
        !(p_.carried_fraction <= 1.0) || !(p_.recovery_per_move >= 0.0) || !(p_.recovery_per_move <= 1.0)) {
      throw std::invalid_argument("patient arm weight, carried fraction or recovery out of range");
    }
    if (!(p_.push_N >= 0.0) || !std::isfinite(p_.push_N) || !(p_.push_delay_s >= 0.0) ||
        !std::isfinite(p_.push_delay_s) || !(p_.push_duration_s > 0.0) || !std::isfinite(p_.push_duration_s)) {
      throw std::invalid_argument("patient push out of range");
    }
    if (p_.arm_weight_N > 0.0 && kVertical < 0) {
      throw std::invalid_argument("a planar handle has no vertical axis for the patient's arm weight");
    }
    reset(1);
  }

  void reset(std::uint64_t seed) noexcept override {
    rng_.seed(derive_seed(seed, 0x9A71E47));
    tremor_phase_ = rng_.uniform(0.0, 6.283185307179586);
    tremor_dir_ = detail::random_direction<TaskDim>(rng_);
    started_ = false;
    moving_ = false;
    pending_ = false;
    hold_ = VecX::Zero();
    drift_sign_ = 1.0;
    drift_dir_ = VecX::Zero();
    last_force_ = VecX::Zero();
    intent_ = MinJerkSample<TaskDim>{};
    carried_ = p_.carried_fraction;
  }

  void set_target(const VecX& target_world, double t) noexcept override {
    if (!started_) {  // no intent yet: start from the handle at the next call
      pending_ = true;
      pending_target_ = target_world;
      pending_time_ = t;
      return;
    }
    begin_move(intent_at(t).position, target_world, t);
  }

  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    if (!started_) {
      started_ = true;
      hold_ = h.position;
      if (pending_) {
        pending_ = false;
        begin_move(h.position, pending_target_, pending_time_);
      }
    }
    intent_ = intent_at(t);
    const VecX voluntary = detail::clamp_norm<TaskDim>(
        p_.stiffness * (intent_.position - h.position) + p_.damping * (intent_.velocity - h.velocity),
        p_.strength_N);
    VecX f = voluntary;
    if (p_.tremor_amplitude_N > 0.0) {
      f += p_.tremor_amplitude_N * std::sin(6.283185307179586 * p_.tremor_frequency_hz * t + tremor_phase_) *
           tremor_dir_;
    }
    if (p_.force_noise_std_N > 0.0) {
      for (int i = 0; i < TaskDim; ++i) f(i) += p_.force_noise_std_N * rng_.gaussian();
    }
    if constexpr (kVertical >= 0) f(kVertical) -= unsupported_weight_N();
    f += push_at(t);
    last_force_ = f;
    return f;
  }

  /// The part of the arm's weight the patient does not carry now, (1 − c_k)·W [N, down].
  double unsupported_weight_N() const noexcept { return (1.0 - carried_) * p_.arm_weight_N; }
  /// c_k: the share of the arm's weight the patient carries now.
  double carried_fraction() const noexcept { return carried_; }
  /// The perpendicular push at time t [N, world] (zero outside its pulse, or with push_N = 0).
  VecX push_at(double t) const noexcept {
    if (!(p_.push_N > 0.0) || !moving_) return VecX::Zero();
    const double s = (t - push_start_s_) / p_.push_duration_s;
    if (!(s > 0.0 && s < 1.0)) return VecX::Zero();
    return drift_sign_ * p_.push_N * std::sin(3.141592653589793 * s) * drift_dir_;
  }

  /// The patient's intended hand position/velocity at the last call.
  const MinJerkSample<TaskDim>& intent() const noexcept { return intent_; }
  const VecX& last_force_world() const noexcept { return last_force_; }
  const Params& params() const noexcept { return p_; }
  const char* name() const noexcept override { return "patient"; }

 private:
  void begin_move(const VecX& from, const VecX& to, double t) noexcept {
    traj_ = MinJerkTrajectory<TaskDim>(from, to, t + p_.onset_delay_s, p_.movement_duration_s);
    // a recovering arm: each move after the first starts with the gap narrowed by r
    if (moving_) carried_ = 1.0 - (1.0 - carried_) * (1.0 - p_.recovery_per_move);
    moving_ = true;
    drift_dir_ = detail::perpendicular<TaskDim>(VecX(to - from));
    drift_sign_ = rng_.uniform() < 0.5 ? -1.0 : 1.0;
    push_start_s_ = t + p_.onset_delay_s + p_.push_delay_s;
  }

  MinJerkSample<TaskDim> intent_at(double t) const noexcept {
    MinJerkSample<TaskDim> s;
    if (!moving_) {
      s.position = hold_;
      return s;
    }
    s = traj_.sample(t);
    const double T = traj_.duration();
    const double tau = (t - traj_.start_time()) / T;
    if (p_.drift_m != 0.0 && tau > 0.0 && tau < 1.0) {
      const double pi = 3.141592653589793;
      const double d = drift_sign_ * p_.drift_m;
      const double sin_pi_tau = std::sin(pi * tau), cos_pi_tau = std::cos(pi * tau);  // one sincos
      s.position += d * sin_pi_tau * drift_dir_;
      s.velocity += d * pi / T * cos_pi_tau * drift_dir_;
      s.acceleration += -d * pi * pi / (T * T) * sin_pi_tau * drift_dir_;
    }
    return s;
  }

  Params p_;
  SimRng rng_;
  double tremor_phase_ = 0.0;
  VecX tremor_dir_ = VecX::Unit(0);
  bool started_ = false;
  bool moving_ = false;
  bool pending_ = false;
  VecX pending_target_ = VecX::Zero();
  double pending_time_ = 0.0;
  VecX hold_ = VecX::Zero();
  MinJerkTrajectory<TaskDim> traj_;
  VecX drift_dir_ = VecX::Zero();
  double drift_sign_ = 1.0;
  MinJerkSample<TaskDim> intent_{};
  VecX last_force_ = VecX::Zero();
  double carried_ = 1.0;
  double push_start_s_ = 0.0;
};

/// A hand that drives the handle along a scripted path x_s(t) through a stiff
/// spring-damper: F = k(x_s − x) + b(ẋ_s − ẋ) on the handle. The path is either
/// piecewise-linear waypoints (t_i strictly increasing; held before the first
/// and after the last) or a sine x_s = c + a·sin(2πf·t + φ). The hand feels the
/// reaction −F (hand_reaction_world()); with k large, F is the force the hand
/// needs to move the handle along the path, which is how the laws' apparent
/// stiffness, damping and mass are measured (force-displacement curves).
template <int TaskDim>
class ScriptedHand final : public Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Waypoint {
    double t = 0.0;
    VecX position = VecX::Zero();
  };
  struct Sine {
    VecX center = VecX::Zero();
    VecX amplitude = VecX::Zero();
    double frequency_hz = 1.0;
    double phase_rad = 0.0;
  };
  struct Params {
    double stiffness = 20000.0;  // N/m, > 0
    double damping = 200.0;      // N·s/m, >= 0
    bool use_sine = false;
    std::vector<Waypoint> waypoints;  // used when !use_sine; at least one
    Sine sine;
  };
  explicit ScriptedHand(Params p) : p_(std::move(p)) {
    if (!(p_.stiffness > 0.0) || !(p_.damping >= 0.0)) {
      throw std::invalid_argument("scripted hand stiffness must be > 0 and damping >= 0");
    }
    if (!p_.use_sine) {
      if (p_.waypoints.empty()) throw std::invalid_argument("scripted hand needs at least one waypoint");
      for (std::size_t i = 1; i < p_.waypoints.size(); ++i) {
        if (!(p_.waypoints[i].t > p_.waypoints[i - 1].t)) {
          throw std::invalid_argument("scripted hand waypoint times must be strictly increasing");
        }
      }
    } else if (!(p_.sine.frequency_hz >= 0.0)) {
      throw std::invalid_argument("scripted hand sine frequency must be >= 0");
    }
  }
  void reset(std::uint64_t) noexcept override { last_force_ = VecX::Zero(); }

  /// Scripted position and velocity at time t.
  TaskState<TaskDim> scripted(double t) const noexcept {
    TaskState<TaskDim> s;
    if (p_.use_sine) {
      const double w = 6.283185307179586 * p_.sine.frequency_hz;
      s.position = p_.sine.center + p_.sine.amplitude * std::sin(w * t + p_.sine.phase_rad);
      s.velocity = p_.sine.amplitude * (w * std::cos(w * t + p_.sine.phase_rad));
      return s;
    }
    const auto& w = p_.waypoints;
    if (w.empty()) return s;  // (the constructor refuses this)
    if (t <= w.front().t) {
      s.position = w.front().position;
      return s;
    }
    if (t >= w.back().t) {
      s.position = w.back().position;
      return s;
    }
    const auto it = std::upper_bound(w.begin(), w.end(), t,
                                     [](double tt, const Waypoint& wp) { return tt < wp.t; });
    const Waypoint& b = *it;
    const Waypoint& a = *(it - 1);
    const double span = b.t - a.t;
    const double u = (t - a.t) / span;
    s.position = a.position + u * (b.position - a.position);
    s.velocity = (b.position - a.position) / span;
    return s;
  }

  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    const TaskState<TaskDim> s = scripted(t);
    stretch_ = s.position - h.position;
    last_force_ = p_.stiffness * stretch_ + p_.damping * (s.velocity - h.velocity);
    return last_force_;
  }
  bool stateless() const noexcept override { return true; }
  double stored_energy() const noexcept override { return 0.5 * p_.stiffness * stretch_.squaredNorm(); }
  /// Force applied to the handle at the last call [N, world].
  const VecX& last_force_world() const noexcept { return last_force_; }
  /// What the hand feels: the reaction of the handle, −F [N, world].
  VecX hand_reaction_world() const noexcept { return -last_force_; }
  const Params& params() const noexcept { return p_; }
  const char* name() const noexcept override { return "scripted_hand"; }

 private:
  Params p_;
  VecX last_force_ = VecX::Zero();
  VecX stretch_ = VecX::Zero();
};

}  // namespace backdrive::hal::sim
