#pragma once
// backdrive-experiments: shared vocabulary of the reproductions (checks,
// results, plots), the simulated-hand environments and the 1 kHz loop that
// drives a SimDevice with a law exactly as the real-time loop does
// (read -> law -> write -> advance, sampled measurements, one tick of latency).

#include "backdrive/controller.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sim_device.hpp"
#include "backdrive/robots/model.hpp"

#include <Eigen/QR>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::experiments {

/// One comparison of a measured value with the paper's (or the theory's).
struct Check {
  std::string name;
  double measured = 0.0;
  double expected = 0.0;
  double tolerance = 0.0;
  std::string kind;  // "within": |measured − expected| ≤ tolerance; "at_least": measured ≥ expected − tolerance;
                     // "at_most": measured ≤ expected + tolerance
  bool pass = false;
  std::string source;  // where the expected value and the tolerance come from
};

inline Check within(std::string name, double measured, double expected, double tolerance, std::string source) {
  Check c{std::move(name), measured, expected, tolerance, "within", false, std::move(source)};
  c.pass = std::isfinite(measured) && std::abs(measured - expected) <= tolerance;
  return c;
}
inline Check at_least(std::string name, double measured, double bound, std::string source) {
  Check c{std::move(name), measured, bound, 0.0, "at_least", false, std::move(source)};
  c.pass = std::isfinite(measured) && measured >= bound;
  return c;
}
inline Check at_most(std::string name, double measured, double bound, std::string source) {
  Check c{std::move(name), measured, bound, 0.0, "at_most", false, std::move(source)};
  c.pass = std::isfinite(measured) && measured <= bound;
  return c;
}

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color = "#000000";
  double width = 1.5;
  std::string dash;  // SVG stroke-dasharray, empty = solid
};

struct Plot {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
};

struct Result {
  std::string experiment;
  std::vector<Check> checks;
  std::vector<std::string> notes;  // measured context, printed before the checks
  std::optional<Plot> plot;
  bool pass() const {
    for (const auto& c : checks) {
      if (!c.pass) return false;
    }
    return !checks.empty();
  }
};

struct Options {
  std::uint64_t seed = 1;
  bool plot = false;
  std::filesystem::path robots_dir;
};

struct Experiment {
  const char* name;
  const char* description;
  Result (*run)(const Options&);
};

const std::vector<Experiment>& registry();

Result run_eq7(const Options&);
Result run_fig3(const Options&);
Result run_colgate(const Options&);
Result run_nac(const Options&);
Result run_manus_stiffness(const Options&);

void write_svg(const Plot& plot, const std::filesystem::path& file);

// ---------------------------------------------------------------- environments

/// A hand that holds the handle through a stiff spring-damper to a smooth
/// scripted path (a sum of sines about `center`), like hal::sim::ScriptedHand
/// but with several frequencies, so one run excites inertia, friction and stiffness.
template <int TaskDim>
class MultiSineHand final : public hal::sim::Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  struct Component {
    VecX amplitude = VecX::Zero();
    double frequency_hz = 1.0;
    double phase_rad = 0.0;
  };
  MultiSineHand(VecX center, std::vector<Component> components, double stiffness, double damping,
                double ramp_s = 0.5)
      : center_(center), comps_(std::move(components)), k_(stiffness), b_(damping), ramp_(ramp_s) {}

  TaskState<TaskDim> scripted(double t) const noexcept {
    TaskState<TaskDim> s;
    s.position = center_;
    // Smooth start: the amplitude ramps with a C¹ envelope over ramp_ seconds.
    const double u = ramp_ > 0.0 ? std::min(1.0, t / ramp_) : 1.0;
    const double env = u * u * (3.0 - 2.0 * u);
    const double denv = (ramp_ > 0.0 && t < ramp_) ? 6.0 * u * (1.0 - u) / ramp_ : 0.0;
    for (const auto& c : comps_) {
      const double w = 2.0 * 3.141592653589793 * c.frequency_hz;
      const double sn = std::sin(w * t + c.phase_rad), cs = std::cos(w * t + c.phase_rad);
      s.position += env * c.amplitude * sn;
      s.velocity += c.amplitude * (env * w * cs + denv * sn);
    }
    return s;
  }
  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    const TaskState<TaskDim> s = scripted(t);
    last_ = k_ * (s.position - h.position) + b_ * (s.velocity - h.velocity);
    return last_;
  }
  const char* name() const noexcept override { return "multi_sine_hand"; }
  const VecX& last_force() const noexcept { return last_; }

 private:
  VecX center_;
  std::vector<Component> comps_;
  double k_, b_, ramp_;
  VecX last_ = VecX::Zero();
};

/// A stiff half-space wall (surface at `surface`, the wall at x > surface along
/// axis 0) with a hand pushing the handle into it: the push ramps linearly to
/// push_N over ramp_s and then holds. F = push − max(0, k·d + b·ẋ) with d the penetration.
template <int TaskDim>
class PushedWall final : public hal::sim::Environment<TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  PushedWall(double surface, double stiffness, double damping, double push_N, double ramp_s)
      : surface_(surface), k_(stiffness), b_(damping), push_(push_N), ramp_(ramp_s) {}
  VecX force_world(double t, const TaskState<TaskDim>& h) noexcept override {
    VecX f = VecX::Zero();
    f[0] = push_ * (ramp_ > 0.0 ? std::min(1.0, t / ramp_) : 1.0);
    const double d = h.position[0] - surface_;
    if (d > 0.0) f[0] -= std::max(0.0, k_ * d + b_ * h.velocity[0]);
    return f;
  }
  const char* name() const noexcept override { return "pushed_wall"; }
  double equilibrium() const noexcept { return surface_ + push_ / k_; }

 private:
  double surface_, k_, b_, push_, ramp_;
};

// ---------------------------------------------------------------- loop

/// The measurement -> ControlInput step of the loop (state estimate: the
/// sampled encoder, the device's velocity estimate, F/T rotated to the world).
template <RobotModel M>
ControlInput<M::kDof, M::kTaskDim> to_input(const M& model, const hal::Measurement<M::kDof, M::kTaskDim>& m,
                                            double t, double dt) {
  ControlInput<M::kDof, M::kTaskDim> in;
  in.time_s = t;
  in.period = Seconds(dt);
  in.joint.position = m.joint_position;
  in.joint.velocity = m.joint_velocity;
  in.task.position = forward_kinematics(model, m.joint_position);
  in.task.velocity = jacobian(model, m.joint_position) * m.joint_velocity;
  in.force_world = m.rotation_world_sensor * m.force_sensor;
  in.tau_measured = m.motor_torque;
  return in;
}

/// What one tick leaves behind, ground truth taken from the plant after advance().
template <int Dof, int TaskDim>
struct TickRecord {
  double t = 0.0;                         // time at the end of the tick [s]
  TaskState<TaskDim> handle;              // true handle state at t
  ControlInput<Dof, TaskDim> input;       // what the law saw this tick
  ControlOutput<Dof, TaskDim> output;     // what it returned
};

/// Run `law` on `dev` for `seconds` at period dt. `reference(t, in)` sets the
/// reference (x_ref, xd_ref) in place; `on_tick(record)` sees every tick.
template <RobotModel M, class Ref, class OnTick>
void run_loop(hal::sim::SimDevice<M>& dev, Controller<M::kDof, M::kTaskDim>& law, const M& model, double seconds,
              double dt, Ref&& reference, OnTick&& on_tick) {
  dev.configure();
  dev.activate();
  const long ticks = std::lround(seconds / dt);
  hal::Measurement<M::kDof, M::kTaskDim> m;
  TickRecord<M::kDof, M::kTaskDim> rec;
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    dev.read(m);
    rec.input = to_input(model, m, t, dt);
    reference(t, rec.input);
    if (k == 0) law.reset(rec.input);
    rec.output = law.update(rec.input, Seconds(dt));
    hal::Command<M::kDof> cmd;
    cmd.joint_torque = rec.output.tau_joint;
    dev.write(cmd);
    dev.advance(dt);
    rec.t = t + dt;
    rec.handle = dev.plant().handle();
    on_tick(rec);
  }
  dev.deactivate();
}

// ---------------------------------------------------------------- identification

/// Least squares: the apparent 1-DOF impedance the hand feels,
///   F = M·a + F_c·tanh(v/v_s) + G + K·(z − z₀) + B·v,
/// from samples (F, z, v, a).
struct Apparent {
  double mass = 0.0, coulomb = 0.0, gravity = 0.0, stiffness = 0.0, damping = 0.0;
  double rms_residual = 0.0;
  // The force the linear part M·a + G + K(z − z₀) + B·v leaves unexplained,
  // f − (M·a + G + K(z − z₀) + B·v) with the coefficients of the joint fit: the
  // friction as felt, whatever its shape (spikes at reversals included). The
  // tanh column stays in the fit only so that friction is not taken for B.
  double friction_rms = 0.0;   // [N]
  double friction_peak = 0.0;  // max |·| [N]
};

struct ImpedanceSamples {
  std::vector<double> f, z, v, a;
  void add(double f_, double z_, double v_, double a_) {
    f.push_back(f_);
    z.push_back(z_);
    v.push_back(v_);
    a.push_back(a_);
  }
};

inline Apparent fit_apparent(const ImpedanceSamples& s, double z0, double v_smooth) {
  const auto n = static_cast<Eigen::Index>(s.f.size());
  Eigen::MatrixXd a(n, 5);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    a(i, 0) = s.a[k];
    a(i, 1) = std::tanh(s.v[k] / v_smooth);
    a(i, 2) = 1.0;
    a(i, 3) = s.z[k] - z0;
    a(i, 4) = s.v[k];
    b(i) = s.f[k];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  Apparent r{c(0), c(1), c(2), c(3), c(4), 0.0};
  r.rms_residual = std::sqrt((a * c - b).squaredNorm() / static_cast<double>(n));
  const Eigen::VectorXd felt = b - (a * c - a.col(1) * c(1));
  r.friction_rms = std::sqrt(felt.squaredNorm() / static_cast<double>(n));
  r.friction_peak = n > 0 ? felt.cwiseAbs().maxCoeff() : 0.0;
  return r;
}

/// Central-difference accelerations of a uniformly sampled velocity.
inline std::vector<double> differentiate(const std::vector<double>& v, double dt) {
  std::vector<double> a(v.size(), 0.0);
  for (std::size_t i = 1; i + 1 < v.size(); ++i) a[i] = (v[i + 1] - v[i - 1]) / (2.0 * dt);
  return a;
}

}  // namespace backdrive::experiments
