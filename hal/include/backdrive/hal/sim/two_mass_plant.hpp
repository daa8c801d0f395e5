#pragma once
// The two-mass plant of Colgate's force-feedback passivity limit (000 §II.B.2,
// ref. [16]): the actuator's inertia m₁, a transmission compliance (stiffness
// k and damping b: screw, nut, structure), then the carriage mass m₂ that
// carries the force sensor at the handle. The environment acts on m₂; the
// sensor reads the force the environment applies (F_e).
//
//   m₁ ẍ₁ = F_a − T,                 T = k(x₁ − x₂) + b(ẋ₁ − ẋ₂)
//   m₂ ẍ₂ = T + F_e − m₂ g − f(ẋ₂)    (weight and carriage friction, when given)
//
// For pure force feedback F_a = K_f·F_e (no weight, no friction) the port
// admittance Y = ẋ₂/F_e is
//   Y(s) = (m₁s² + (1+K_f)(bs + k)) / (s·(m₁m₂s² + (m₁+m₂)(bs + k)))
// and Re Y(jω) = b·m₁·ω⁴·(m₁ − K_f·m₂)/|D(jω)|²: passive iff K_f ≤ m₁/m₂
// (docs/controllers/force_feedback.md derives it).
//
// It is a plant for hal::sim::SimDevice (the same interface as Plant<M>), so
// the loop's tick runs it with the device's sensing and latency. Its joint is
// the actuator: x₁ = offset + ratio·q (ratio = lead/2π for a screw, 1 for a
// linear axis), so a controller with the rigid model of the same robot
// (robots::ScrewModule, whose FK is z = ratio·θ) sees the motor encoder, as on
// the real module; the handle (x₂) is what the environment and the F/T sensor
// see. Actuator: the command (joint units) saturated at ±tau_max, then the
// current loop of integrator.hpp; integration: rk4_step at internal_rate_hz,
// the environment asked at the start of every substep (zero-order hold at the
// internal rate). noexcept, allocation-free.

#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/integrator.hpp"
#include "backdrive/hal/sim/plant.hpp"
#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace backdrive::hal::sim {

struct TwoMassParams {
  double actuator_mass = 2.0;      // m₁ [kg] (rotor and screw, reflected to the nut)
  double carriage_mass = 3.5;      // m₂ [kg] (nut, carriage, sensor, handle)
  double stiffness = 1.0e4;        // k [N/m]
  double damping = 75.0;           // b [N·s/m]
  double ratio = 1.0;              // x₁ = offset + ratio·q [m per joint unit]
  double offset = 0.0;             // m (a screw module's z_offset)
  double gravity_accel = 0.0;      // g [m/s²] on m₂ along −x (0: a horizontal axis)
  double carriage_coulomb_N = 0.0; // Coulomb friction on the carriage [N], smoothed by tanh(ẋ₂/v_c)
  double carriage_viscous = 0.0;   // N·s/m
  double coulomb_velocity = 0.005; // v_c [m/s]

  /// The force-feedback gain above which the port is not passive: m₁/m₂.
  double kf_limit() const noexcept { return actuator_mass / carriage_mass; }
};

struct TwoMassState {
  double x1 = 0.0, v1 = 0.0;  // actuator
  double x2 = 0.0, v2 = 0.0;  // carriage (handle)
};

class TwoMassPlant {
 public:
  static constexpr int kDof = 1;
  static constexpr int kTaskDim = 1;

  /// `actuator`: internal_rate_hz, current_loop_time_constant_s and tau_max
  /// (joint units; a negative entry: unlimited) of PlantParams are used.
  TwoMassPlant(const TwoMassParams& p, const PlantParams<1>& actuator)
      : p_(p), rate_hz_(actuator.internal_rate_hz), current_(actuator.current_loop_time_constant_s) {
    if (!(p_.actuator_mass > 0.0) || !(p_.carriage_mass > 0.0) || !(p_.stiffness > 0.0) || !(p_.damping >= 0.0) ||
        !(p_.ratio > 0.0) || !(p_.coulomb_velocity > 0.0)) {
      throw std::invalid_argument("two-mass plant: masses, stiffness and ratio must be > 0, damping >= 0");
    }
    if (!(rate_hz_ > 0.0)) rate_hz_ = 10000.0;
    tau_max_ = actuator.tau_max(0) >= 0.0 ? actuator.tau_max(0) : std::numeric_limits<double>::infinity();
    reset(JointState<1>{});
  }

  /// The handle at x₂ = offset + ratio·q (where the rigid model puts it), at
  /// rest, the actuator above it by the transmission's stretch under the
  /// carriage's weight (so a start at rest is an equilibrium with F_a = m₂g).
  void reset(const JointState<1>& initial) noexcept {
    s_.x2 = p_.offset + p_.ratio * initial.position[0];
    s_.v2 = p_.ratio * initial.velocity[0];
    s_.x1 = s_.x2 + p_.carriage_mass * p_.gravity_accel / p_.stiffness;
    s_.v1 = s_.v2;
    current_.reset();
    work_ = PlantWork{};
    t_ = 0.0;
    f_env_ = Vector1::Zero();
    update_views();
  }

  void set_amplifier_enabled(bool enabled) noexcept {
    enabled_ = enabled;
    if (!enabled_) current_.cut();
  }
  bool amplifier_enabled() const noexcept { return enabled_; }

  /// Advance dt with the command (joint units) held; env is asked at every substep.
  template <int TaskDim>
  void step(const Vector1& tau_command, Environment<TaskDim>& env, double t0, double dt) noexcept {
    static_assert(TaskDim == 1, "the two-mass plant has one task axis");
    if (!(dt > 0.0)) return;
    if (enabled_) {
      double c = std::isfinite(tau_command[0]) ? tau_command[0] : 0.0;
      current_.set_target(Vector1(std::clamp(c, -tau_max_, tau_max_)));
    } else {
      current_.cut();
    }
    const int n = std::max(1, static_cast<int>(std::ceil(dt * rate_hz_ - 1e-9)));
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
      const double fe = env.force_world(t0 + i * h, handle())[0];
      f_env_[0] = fe;
      substep(fe, h);
    }
  }

  const JointState<1>& state() const noexcept { return joint_; }
  TaskState<1> handle() const noexcept { return handle_; }
  /// The actuator's torque (joint units), the current loop's output.
  Vector1 motor_torque() const noexcept { return current_.torque(); }
  const Vector1& last_force_env_world() const noexcept { return f_env_; }
  const PlantWork& work() const noexcept { return work_; }
  const TwoMassState& masses() const noexcept { return s_; }
  const TwoMassParams& params() const noexcept { return p_; }
  double time() const noexcept { return t_; }
  /// Kinetic + transmission spring + carriage weight energy [J].
  double total_energy() const noexcept {
    const double d = s_.x1 - s_.x2;
    return 0.5 * p_.actuator_mass * s_.v1 * s_.v1 + 0.5 * p_.carriage_mass * s_.v2 * s_.v2 +
           0.5 * p_.stiffness * d * d + p_.carriage_mass * p_.gravity_accel * s_.x2;
  }

 private:
  using Z = Vector<7>;  // x1, v1, x2, v2, motor work, environment work, dissipated

  void substep(double fe, double h) noexcept {
    current_.begin(h);
    Z z = Z::Zero();
    z[0] = s_.x1;
    z[1] = s_.v1;
    z[2] = s_.x2;
    z[3] = s_.v2;
    const auto f = [&](double s, const Z& y) noexcept {
      const double fa = current_.at(s)[0] / p_.ratio;  // actuator force at the nut
      const double dv = y[1] - y[3];
      const double spring = p_.stiffness * (y[0] - y[2]);
      const double tr = spring + p_.damping * dv;
      const double fric = p_.carriage_coulomb_N * robots::friction_tanh(y[3] / p_.coulomb_velocity) + p_.carriage_viscous * y[3];
      Z d;
      d[0] = y[1];
      d[1] = (fa - tr) / p_.actuator_mass;
      d[2] = y[3];
      d[3] = (tr + fe - p_.carriage_mass * p_.gravity_accel - fric) / p_.carriage_mass;
      d[4] = fa * y[1];
      d[5] = fe * y[3];
      d[6] = p_.damping * dv * dv + fric * y[3];
      return d;
    };
    z = rk4_step(z, 0.0, h, f);
    s_ = {z[0], z[1], z[2], z[3]};
    work_.motor += z[4];
    work_.environment += z[5];
    work_.dissipated += z[6];
    current_.finish();
    t_ += h;
    update_views();
  }

  void update_views() noexcept {
    joint_.position[0] = (s_.x1 - p_.offset) / p_.ratio;
    joint_.velocity[0] = s_.v1 / p_.ratio;
    handle_.position[0] = s_.x2;
    handle_.velocity[0] = s_.v2;
  }

  TwoMassParams p_;
  double rate_hz_ = 10000.0;
  double tau_max_ = std::numeric_limits<double>::infinity();
  CurrentLoop<1> current_;
  TwoMassState s_;
  JointState<1> joint_;
  TaskState<1> handle_;
  PlantWork work_;
  Vector1 f_env_ = Vector1::Zero();
  double t_ = 0.0;
  bool enabled_ = true;
};

}  // namespace backdrive::hal::sim
