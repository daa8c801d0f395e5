#pragma once
// The two-mass plant of Colgate's force-feedback passivity limit (000 §II.B.2,
// ref. [16]): the actuator's inertia m₁, a transmission compliance (stiffness
// k and damping b: screw, nut, structure), then the carriage mass m₂ that
// carries the force sensor at the handle. The environment acts on m₂; the
// sensor reads the force the environment applies (F_e), and a mass beyond the
// sensor would not change the passivity condition.
//
//   m₁ ẍ₁ = F_a − T,        T = k(x₁ − x₂) + b(ẋ₁ − ẋ₂)
//   m₂ ẍ₂ = T + F_e
//
// For pure force feedback F_a = K_f·F_e the port admittance Y = ẋ₂/F_e is
//   Y(s) = (m₁s² + (1+K_f)(bs + k)) / (s·(m₁m₂s² + (m₁+m₂)(bs + k)))
// and Re Y(jω) = b·m₁·ω⁴·(m₁ − K_f·m₂)/|D(jω)|²: passive iff K_f ≤ m₁/m₂
// (docs/controllers/force_feedback.md derives it).
//
// Actuator: saturation at ±force_max, then the first-order current loop
// T_c·Ḟ_m = sat(F_cmd) − F_m solved exactly inside each substep (as Plant does).
// Integration: RK4 at internal_rate_hz, the environment evaluated at the start
// of every substep (zero-order hold at the internal rate). noexcept,
// allocation-free.
//
// For the laws, the plant looks like a 1-DOF linear axis (LinearAxis below):
// joint coordinate = actuator position x₁ (the motor encoder), task
// coordinate = carriage position x₂ (a linear encoder at the handle).

#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/types.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace backdrive::hal::sim {

struct TwoMassParams {
  double actuator_mass = 3.5;      // m₁ [kg] (rotor and screw, reflected)
  double carriage_mass = 2.0;      // m₂ [kg] (nut, carriage, sensor)
  double stiffness = 1.0e4;        // k [N/m]
  double damping = 75.0;           // b [N·s/m]
  double internal_rate_hz = 10000.0;
  double current_loop_time_constant_s = 0.0005;
  double force_max = std::numeric_limits<double>::infinity();  // N

  /// The force-feedback gain above which the port is not passive: m₁/m₂.
  double kf_limit() const noexcept { return actuator_mass / carriage_mass; }
};

struct TwoMassState {
  double x1 = 0.0, v1 = 0.0;  // actuator
  double x2 = 0.0, v2 = 0.0;  // carriage (handle)
};

class TwoMassPlant {
 public:
  explicit TwoMassPlant(const TwoMassParams& p) : p_(p) {
    if (!(p_.actuator_mass > 0.0) || !(p_.carriage_mass > 0.0) || !(p_.stiffness > 0.0) || !(p_.damping >= 0.0)) {
      throw std::invalid_argument("two-mass plant: masses and stiffness must be > 0, damping >= 0");
    }
    if (!(p_.internal_rate_hz > 0.0)) p_.internal_rate_hz = 10000.0;
  }

  void reset(const TwoMassState& s) noexcept {
    s_ = s;
    f_motor_ = 0.0;
    t_ = 0.0;
    last_force_env_ = 0.0;
  }

  /// Advance dt with the actuator command held; env is asked at every substep.
  void step(double force_command, Environment<1>& env, double dt) noexcept {
    if (!(dt > 0.0)) return;
    double c = std::isfinite(force_command) ? force_command : 0.0;
    c = std::clamp(c, -p_.force_max, p_.force_max);
    const int n = std::max(1, static_cast<int>(std::ceil(dt * p_.internal_rate_hz - 1e-9)));
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
      TaskState<1> hs;
      hs.position << s_.x2;
      hs.velocity << s_.v2;
      const double fe = env.force_world(t_, hs)[0];
      last_force_env_ = fe;
      substep(c, fe, h);
    }
  }

  const TwoMassState& state() const noexcept { return s_; }
  double motor_force() const noexcept { return f_motor_; }
  double last_force_env() const noexcept { return last_force_env_; }
  double time() const noexcept { return t_; }
  const TwoMassParams& params() const noexcept { return p_; }
  /// Kinetic + transmission spring energy [J].
  double stored_energy() const noexcept {
    const double d = s_.x1 - s_.x2;
    return 0.5 * p_.actuator_mass * s_.v1 * s_.v1 + 0.5 * p_.carriage_mass * s_.v2 * s_.v2 +
           0.5 * p_.stiffness * d * d;
  }

 private:
  struct D {
    double dx1, dv1, dx2, dv2;
  };
  D deriv(const TwoMassState& s, double fm, double fe) const noexcept {
    const double t = p_.stiffness * (s.x1 - s.x2) + p_.damping * (s.v1 - s.v2);
    return {s.v1, (fm - t) / p_.actuator_mass, s.v2, (t + fe) / p_.carriage_mass};
  }
  double motor_at(double f0, double c, double s) const noexcept {
    const double tc = p_.current_loop_time_constant_s;
    if (!(tc > 0.0)) return c;
    return c + (f0 - c) * std::exp(-s / tc);
  }
  void substep(double c, double fe, double h) noexcept {
    const double f0 = f_motor_;
    const double fs = motor_at(f0, c, 0.0), fm = motor_at(f0, c, 0.5 * h), fend = motor_at(f0, c, h);
    auto add = [](const TwoMassState& s, const D& d, double k) {
      return TwoMassState{s.x1 + k * d.dx1, s.v1 + k * d.dv1, s.x2 + k * d.dx2, s.v2 + k * d.dv2};
    };
    const D k1 = deriv(s_, fs, fe);
    const D k2 = deriv(add(s_, k1, 0.5 * h), fm, fe);
    const D k3 = deriv(add(s_, k2, 0.5 * h), fm, fe);
    const D k4 = deriv(add(s_, k3, h), fend, fe);
    const double w = h / 6.0;
    s_.x1 += w * (k1.dx1 + 2.0 * k2.dx1 + 2.0 * k3.dx1 + k4.dx1);
    s_.v1 += w * (k1.dv1 + 2.0 * k2.dv1 + 2.0 * k3.dv1 + k4.dv1);
    s_.x2 += w * (k1.dx2 + 2.0 * k2.dx2 + 2.0 * k3.dx2 + k4.dx2);
    s_.v2 += w * (k1.dv2 + 2.0 * k2.dv2 + 2.0 * k3.dv2 + k4.dv2);
    f_motor_ = fend;
    t_ += h;
  }

  TwoMassParams p_;
  TwoMassState s_;
  double f_motor_ = 0.0;
  double t_ = 0.0;
  double last_force_env_ = 0.0;
};

/// The controller's view of the two-mass plant: a rigid 1-DOF axis of mass
/// m₁ + m₂ with J = 1 (joint = actuator position, task = handle position).
struct LinearAxis {
  static constexpr int kDof = 1;
  static constexpr int kTaskDim = 1;
  double mass = 5.5;
  ActuatorLimits<1> limits{};
};
inline Vector1 forward_kinematics(const LinearAxis&, const Vector1& q) noexcept { return q; }
inline IkResult<1> inverse_kinematics(const LinearAxis&, const Vector1& x) noexcept { return {x, true}; }
inline Matrix1 jacobian(const LinearAxis&, const Vector1&) noexcept { return Matrix1::Identity(); }
inline Matrix1 jacobian_dot(const LinearAxis&, const Vector1&, const Vector1&) noexcept { return Matrix1::Zero(); }
inline Matrix1 mass_matrix(const LinearAxis& m, const Vector1&) noexcept { return Matrix1(m.mass); }
inline Matrix1 coriolis_matrix(const LinearAxis&, const Vector1&, const Vector1&) noexcept { return Matrix1::Zero(); }
inline Vector1 coriolis(const LinearAxis&, const Vector1&, const Vector1&) noexcept { return Vector1::Zero(); }
inline Vector1 gravity(const LinearAxis&, const Vector1&) noexcept { return Vector1::Zero(); }
inline Vector1 friction(const LinearAxis&, const Vector1&, const Vector1&) noexcept { return Vector1::Zero(); }
inline double potential_energy(const LinearAxis&, const Vector1&) noexcept { return 0.0; }
inline SingularityInfo singularity(const LinearAxis&, const Vector1&) noexcept { return {false, 1.0}; }
static_assert(RobotModel<LinearAxis>);

}  // namespace backdrive::hal::sim
