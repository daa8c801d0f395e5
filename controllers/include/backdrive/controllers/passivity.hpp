#pragma once
// Time-domain passivity observer and controller (Hannaford & Ryu 2002) at the
// handle port, wrapping any law.
//
// Port and sign convention. The port is the handle: effort F_e (the force the
// environment, i.e. the hand, applies to the handle; ControlInput::force_world_raw,
// unfiltered, so that force and position are the same instant's samples)
// and flow ẋ (the handle velocity, world frame). The observer integrates the
// energy that flows FROM the environment INTO the robot,
//
//   E(n) = E(n−1) + ½ (F_e(n) + F_e(n−1))ᵀ (x(n) − x(n−1))          (PO)
//
// (the trapezoidal work integral over the measured displacement, exact for a
// spring-like environment and independent of velocity estimation). Starting
// at rest, a passive robot has E(n) ≥ 0 for every n; E < 0 means the robot has
// given the environment more energy than it received: it is acting as a source.
//
// Controller (PC). When E(n) < 0 the layer adds a damping α at the actuator,
// collocated with the joint motion, F_pc = −α v_a with v_a = J(q) q̇:
//
//   α(n) = −E(n) / (Δt |v_a(n)|²)      dissipates exactly the excess in one tick
//   α(n) = min(α(n), α_max),  |F_pc| ≤ F_max,  α = 0 when |v_a| < v_min
//
// The bounds are what keep it from jolting when v ≈ 0 (α ∝ 1/v² there). The
// PC's own dissipation is not added to E: it reaches the port physically, so E
// stays the measured port energy (docs/controllers/passivity.md).
//
// Command latency (L ticks between computing a torque and its reaching the
// amplifier: the device's property, PassivityParams::command_latency_ticks).
// The damping commanded at tick n acts during tick n+L: the PC is a delayed
// damper on the actuator's inertia m_a, and a delayed damper is stable only
// below a bound (z^(L+1) − z^L + αΔt/m_a = 0 inside the unit circle):
//   α Δt / m_a < κ_L = 2 sin(π / (2(2L + 1)))     (κ_0 = 2, κ_1 = 1, κ_2 ≈ 0.62)
// Above it the PC's own damping chatters at the Nyquist rate and is a source
// (Hulin, Albu-Schäffer, Hirzinger 2014, "Passivity and stability boundaries
// for haptic systems with time delay", IEEE TCST 22(4), give the continuous-
// time form of this boundary). The layer therefore caps α at κ_L·m_a/Δt with
// m_a the smallest eigenvalue of the model's task inertia Λ(q) (a rigid model's
// actuator inertia); behind a compliant transmission the actuator's own
// inertia is smaller than the model's Λ, and max_damping must be set from it
// (robots/vertical.yaml; docs/controllers/passivity.md derives both).
//
// Telemetry: ControlOutput::passivity_energy_J = E, ::added_damping = α.
// With the controller disabled the layer only observes.

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <memory>
#include <string>

namespace backdrive::controllers {

/// The observer alone (usable without a wrapped law, e.g. by experiments).
template <int TaskDim>
class PassivityObserver {
 public:
  void reset() noexcept {
    energy_ = 0.0;
    min_energy_ = 0.0;
    primed_ = false;
  }
  /// One tick: the handle position and the environment force at this sample (unfiltered).
  double update(const Vector<TaskDim>& x, const Vector<TaskDim>& force_env) noexcept {
    if (!x.allFinite() || !force_env.allFinite()) return energy_;  // a bad sample adds nothing
    if (primed_) energy_ += 0.5 * (force_env + f_prev_).dot(x - x_prev_);
    x_prev_ = x;
    f_prev_ = force_env;
    primed_ = true;
    min_energy_ = std::min(min_energy_, energy_);
    return energy_;
  }
  double energy() const noexcept { return energy_; }
  double min_energy() const noexcept { return min_energy_; }

 private:
  double energy_ = 0.0;
  double min_energy_ = 0.0;
  bool primed_ = false;
  Vector<TaskDim> x_prev_ = Vector<TaskDim>::Zero();
  Vector<TaskDim> f_prev_ = Vector<TaskDim>::Zero();
};

struct PassivityParams {
  bool controller_enabled = false;  // false: observe only
  double max_damping = 3000.0;      // α_max [N·s/m]
  double max_force_N = 100.0;       // |F_pc| bound [N]
  double min_velocity = 1e-4;       // v_min [m/s]: below it α = 0
  int command_latency_ticks = 0;    // L: set from the device (Device::command_latency_ticks), not from the yaml

  static constexpr int kMaxLatencyTicks = 32;

  void validate(const std::string& file = kParamsInCode) const {
    detail::check_range(max_damping, file, "controller.passivity.max_damping", 0.0, 1e6);
    detail::check_range(max_force_N, file, "controller.passivity.max_force_N", 0.0, 1e5);
    detail::check_range(min_velocity, file, "controller.passivity.min_velocity", 1e-9, 10.0);
    detail::check_range(command_latency_ticks, file, "(device) command_latency_ticks", 0, kMaxLatencyTicks);
  }
  static PassivityParams from_config(const ControllerConfig& cfg) {
    const config::YamlSection s = cfg.law("passivity");
    s.allow_only({"controller", "max_damping", "max_force_N", "min_velocity"});
    PassivityParams p;
    p.controller_enabled = s.boolean_or("controller", p.controller_enabled);
    p.max_damping = detail::read_number(s, "max_damping", p.max_damping);
    p.max_force_N = detail::read_number(s, "max_force_N", p.max_force_N);
    p.min_velocity = detail::read_number(s, "min_velocity", p.min_velocity);
    p.validate(cfg.file);
    return p;
  }
};

/// Wraps a law (owned) with the passivity observer and, if enabled, controller.
template <RobotModel M>
class PassivityLayer final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;
  using Params = PassivityParams;

  PassivityLayer(const M& model, std::unique_ptr<Base> inner, const Params& params)
      : model_(model), inner_(std::move(inner)), params_(params) {
    if (!inner_) throw ConfigError(kParamsInCode, "controller.passivity", "no law to wrap");
    params_.validate();
  }

  void reset(const Input& first) noexcept override {
    observer_.reset();
    observer_.update(first.task.position, first.force_world_raw);
    alpha_ = 0.0;
    inner_->reset(first);
  }

  Output update(const Input& in) noexcept override {
    const double energy = observer_.update(in.task.position, in.force_world_raw);  // (PO)
    Output out = inner_->update(in);
    alpha_ = 0.0;
    const double dt = in.period.count();
    if (params_.controller_enabled && energy < 0.0 && dt > 0.0) {  // (PC)
      const Matrix<kTask, kDof> j = jacobian(model_, in.joint.position);
      const Vector<kTask> v_a = j * in.joint.velocity;
      const double v2 = v_a.squaredNorm();
      if (std::isfinite(v2) && v2 > params_.min_velocity * params_.min_velocity) {
        const double cap = std::min(params_.max_damping, delayed_damper_bound(in.joint.position, dt));
        alpha_ = std::min(-energy / (dt * v2), cap);
        Vector<kTask> f_pc = -alpha_ * v_a;
        const double fn = f_pc.norm();
        if (fn > params_.max_force_N) {
          f_pc *= params_.max_force_N / fn;
          alpha_ = params_.max_force_N / std::sqrt(v2);
        }
        out.tau_joint.noalias() += j.transpose() * f_pc;
      }
    }
    out.passivity_energy_J = energy;
    out.added_damping = alpha_;
    return out;
  }

  /// κ_L·m_a/Δt: the largest damping a controller acting L ticks late can add on
  /// the model's smallest task inertia without becoming a source itself.
  double delayed_damper_bound(const Vector<kDof>& q, double dt) const noexcept {
    const int lat = params_.command_latency_ticks;
    const double kappa = 2.0 * std::sin(std::numbers::pi / (2.0 * (2.0 * lat + 1.0)));
    const Matrix<kTask> lambda = task_inertia(model_, q);
    const double m_min = Eigen::SelfAdjointEigenSolver<Matrix<kTask>>(lambda, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
    if (!(m_min > 0.0) || !std::isfinite(m_min)) return params_.max_damping;
    return kappa * m_min / dt;
  }

  double energy() const noexcept { return observer_.energy(); }
  double min_energy() const noexcept { return observer_.min_energy(); }
  double added_damping() const noexcept { return alpha_; }
  Base& inner() noexcept { return *inner_; }
  const Params& params() const noexcept { return params_; }

 private:
  M model_;
  std::unique_ptr<Base> inner_;
  Params params_;
  PassivityObserver<kTask> observer_;
  double alpha_ = 0.0;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_PASSIVITY(EXT, M) EXT template class PassivityLayer<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_PASSIVITY, extern)

}  // namespace backdrive::controllers
