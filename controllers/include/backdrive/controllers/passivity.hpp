#pragma once
// Time-domain passivity observer and controller (Hannaford & Ryu 2002) at the
// handle port, wrapping any law.
//
// Port and sign convention. The port is the handle: effort F_e (the force the
// environment, i.e. the hand, applies to the handle; ControlInput::force_world)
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
// Telemetry: ControlOutput::passivity_energy_J = E, ::added_damping = α.
// With the controller disabled the layer only observes.

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/robots/model.hpp"

#include <algorithm>
#include <memory>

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
  /// One tick: the handle position and the environment force at this sample.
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

  void validate() const {
    detail::check_range(max_damping, "passivity", "max_damping", 0.0, 1e6);
    detail::check_range(max_force_N, "passivity", "max_force_N", 0.0, 1e5);
    detail::check_range(min_velocity, "passivity", "min_velocity", 1e-9, 10.0);
  }
  static PassivityParams from_config(const ControllerConfig& cfg) {
    PassivityParams p;
    p.controller_enabled = detail::read_scalar(cfg, "passivity", "controller", 0.0) != 0.0;
    p.max_damping = detail::read_scalar(cfg, "passivity", "max_damping", p.max_damping);
    p.max_force_N = detail::read_scalar(cfg, "passivity", "max_force_N", p.max_force_N);
    p.min_velocity = detail::read_scalar(cfg, "passivity", "min_velocity", p.min_velocity);
    detail::validate_for_file(p, cfg, "passivity");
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
    if (!inner_) throw ConfigError("controller.passivity", "inner", "no law to wrap");
    params_.validate();
  }

  void reset(const Input& first) noexcept override {
    observer_.reset();
    observer_.update(first.task.position, first.force_world);
    alpha_ = 0.0;
    inner_->reset(first);
  }

  Output update(const Input& in, Seconds dt) noexcept override {
    const double energy = observer_.update(in.task.position, in.force_world);  // (PO)
    Output out = inner_->update(in, dt);
    alpha_ = 0.0;
    if (params_.controller_enabled && energy < 0.0 && dt.count() > 0.0) {  // (PC)
      const Matrix<kTask, kDof> j = jacobian(model_, in.joint.position);
      const Vector<kTask> v_a = j * in.joint.velocity;
      const double v2 = v_a.squaredNorm();
      if (std::isfinite(v2) && v2 > params_.min_velocity * params_.min_velocity) {
        alpha_ = std::min(-energy / (dt.count() * v2), params_.max_damping);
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

}  // namespace backdrive::controllers
