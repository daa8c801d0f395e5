#pragma once
// Tiny models for the controller unit tests (they satisfy RobotModel):
//   Slider  — 1 DOF, mass M, smooth Coulomb + viscous friction, gravity m·g₀
//             along −x, J = 1 (joint = handle position, metres).
//   Skewed  — 2 DOF with a constant, non-diagonal Jacobian J and a diagonal
//             joint inertia, to check every Jᵀ mapping.
// Plus a fixed-step RK4 integrator of a Slider closed with a law, sampled at
// the loop rate (zero-order hold on the torque), for closed-loop unit tests.

#include "backdrive/controller.hpp"
#include "backdrive/robots/model.hpp"

#include <cmath>
#include <cstdlib>
#include <new>

namespace ctl_test {

using namespace backdrive;

struct Slider {
  static constexpr int kDof = 1;
  static constexpr int kTaskDim = 1;
  double mass = 5.5;           // kg (inertia)
  double gravity_mass = 5.5;   // kg (what gravity pulls on)
  double g0 = 0.0;             // m/s²
  double coulomb = 0.0;        // N
  double viscous = 0.0;        // N·s/m
  double v_smooth = 1e-3;      // m/s
  ActuatorLimits<1> limits{};
};
inline Vector1 forward_kinematics(const Slider&, const Vector1& q) noexcept { return q; }
inline IkResult<1> inverse_kinematics(const Slider&, const Vector1& x) noexcept { return {x, true}; }
inline Matrix1 jacobian(const Slider&, const Vector1&) noexcept { return Matrix1::Identity(); }
inline Matrix1 jacobian_dot(const Slider&, const Vector1&, const Vector1&) noexcept { return Matrix1::Zero(); }
inline Matrix1 mass_matrix(const Slider& m, const Vector1&) noexcept { return Matrix1(m.mass); }
inline Matrix1 coriolis_matrix(const Slider&, const Vector1&, const Vector1&) noexcept { return Matrix1::Zero(); }
inline Vector1 coriolis(const Slider&, const Vector1&, const Vector1&) noexcept { return Vector1::Zero(); }
inline Vector1 gravity(const Slider& m, const Vector1&) noexcept { return Vector1(m.gravity_mass * m.g0); }
inline Vector1 friction(const Slider& m, const Vector1&, const Vector1& qd) noexcept {
  return Vector1(m.coulomb * std::tanh(qd[0] / m.v_smooth) + m.viscous * qd[0]);
}
inline double potential_energy(const Slider& m, const Vector1& q) noexcept { return m.gravity_mass * m.g0 * q[0]; }
inline SingularityInfo singularity(const Slider&, const Vector1&) noexcept { return {false, 1.0}; }

struct Skewed {
  static constexpr int kDof = 2;
  static constexpr int kTaskDim = 2;
  Matrix2 j = (Matrix2() << 0.4, 0.1, -0.05, 0.3).finished();
  Vector2 inertia = Vector2(0.2, 0.1);
  Vector2 g = Vector2(0.3, -0.2);  // N·m, constant gravity torque
  ActuatorLimits<2> limits{};
};
inline Vector2 forward_kinematics(const Skewed& m, const Vector2& q) noexcept { return m.j * q; }
inline IkResult<2> inverse_kinematics(const Skewed& m, const Vector2& x) noexcept {
  return {m.j.inverse() * x, true};
}
inline Matrix2 jacobian(const Skewed& m, const Vector2&) noexcept { return m.j; }
inline Matrix2 jacobian_dot(const Skewed&, const Vector2&, const Vector2&) noexcept { return Matrix2::Zero(); }
inline Matrix2 mass_matrix(const Skewed& m, const Vector2&) noexcept { return m.inertia.asDiagonal(); }
inline Matrix2 coriolis_matrix(const Skewed&, const Vector2&, const Vector2&) noexcept { return Matrix2::Zero(); }
inline Vector2 coriolis(const Skewed&, const Vector2&, const Vector2&) noexcept { return Vector2::Zero(); }
inline Vector2 gravity(const Skewed& m, const Vector2&) noexcept { return m.g; }
inline Vector2 friction(const Skewed&, const Vector2&, const Vector2&) noexcept { return Vector2::Zero(); }
inline double potential_energy(const Skewed& m, const Vector2& q) noexcept { return m.g.dot(q); }
inline SingularityInfo singularity(const Skewed&, const Vector2&) noexcept { return {false, 0.1}; }

static_assert(RobotModel<Slider>);
static_assert(RobotModel<Skewed>);

/// One tick's input on a 1-DOF robot with J = 1 (a Slider): joint and handle at x
/// moving at v, the hand's force fe (filtered and raw alike), at loop time t.
inline ControlInput<1, 1> input1(double x, double v, double fe, double t = 0.0) {
  ControlInput<1, 1> in;
  in.time_s = t;
  in.joint.position << x;
  in.joint.velocity << v;
  in.task.position << x;
  in.task.velocity << v;
  in.force_world << fe;
  in.force_world_raw << fe;
  return in;
}

/// A Slider plant closed with a law at `rate_hz`, integrated with RK4 at
/// `substeps` per tick. The environment is a callable f(t, x, v) -> F_e.
struct SliderSim {
  Slider plant;
  double x = 0.0, v = 0.0, t = 0.0;
  double accel(double xx, double vv, double tau, double fe) const {
    return (tau + fe - friction(plant, Vector1(xx), Vector1(vv))[0] - gravity(plant, Vector1(xx))[0]) / plant.mass;
  }
  template <class Env>
  void step(double tau, Env&& env, double dt, int substeps) {
    const double h = dt / substeps;
    for (int i = 0; i < substeps; ++i) {
      const double fe = env(t, x, v);
      const double k1x = v, k1v = accel(x, v, tau, fe);
      const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v, tau, fe);
      const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v, tau, fe);
      const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v, tau, fe);
      x += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
      t += h;
    }
  }
};

}  // namespace ctl_test

// Allocation counting: each test executable that includes this header with
// CTL_TEST_COUNT_ALLOCATIONS defined replaces the global operator new.
#ifdef CTL_TEST_COUNT_ALLOCATIONS
#define BACKDRIVE_COUNT_EVERY_ALLOCATION
#include "alloc_counter.hpp"
namespace ctl_test {
inline std::atomic<long>& g_allocations = backdrive::test::alloc::count;
}  // namespace ctl_test
#endif
