#pragma once
// The low-level admittance structure of paper 002 (section 2.2.4, Fig. 5),
// beneath any task-level law: the law's task force, as desired joint torques
// τ_e = Jᵀ F_e, is compared with the measured interaction torques; the
// difference drives a joint-space admittance filter ʲY_c whose output is a
// desired joint velocity q̇_d (and, integrated, a desired position q_d) for a
// local PI velocity controller ʲD; the robot's own dynamics are compensated by
// its model, ʲẐ_r q̇.
//
//   ʲY_c:  m_c q̈_d + b_c q̇_d = τ_e − τ_hs                       (per joint)
//   ʲD:    τ_c = k_p (q̇_d − q̇) + k_i (q_d − q)                  (PI of velocity = PD of position)
//   τ    = τ_c + ʲẐ_r q̇ = τ_c + f̂(q, q̇) + Ĉ(q, q̇) q̇ + μ M̂(q) q̈ + ĝ(q)
//
// τ_hs is the torque the robot applies to the arm: the F/T sensor measures the
// force the hand applies to the handle, F_s = −F_h, so τ_e − τ_hs = τ_e + Jᵀ F_s
// (the unfiltered sample, ControlInput::force_world_raw, as the natural
// admittance law and the passivity observer take it: force and motion of the
// same instant). With Z_r the robot's impedance, Ẑ_r its model and Z_e the
// task law's impedance (F_e = −Z_e v_h), 002 eq. (25)-(30) give the closed-loop
// impedance the hand feels,
//   Z_cl = −F_h / v_h = (D Y_c + I)⁻¹ (Z_r − Ẑ_r + D (Y_c Z_e + I))            002 eq. (30)
//   D → ∞:  Z_cl → Z_e + Y_c⁻¹                                                002 eq. (31)
// with D = J⁻ᵀ ʲD J⁻¹ (28), Y_c = J ʲY_c Jᵀ (29), Z_r = J⁻ᵀ ʲZ_r J⁻¹ (26).
// backdrive-experiments `admittance-zcl` measures Z_cl on the plant and
// compares it with both (docs/controllers/admittance.md).
//
// Ẑ_r: the model's friction f̂ (friction_compensation), its Coriolis terms, a
// fraction μ of its inertia times the estimated joint acceleration
// (inertia_compensation; the acceleration is the difference of the estimated
// velocity, low-passed at acceleration_cutoff_hz; μ > 0 feeds a noisy signal
// back positively, and μ M̂ > M makes the robot's residual inertia negative:
// keep μ well below 1), and gravity when the task law asks for it (the law's
// own g(q) is taken out of τ_e first, so gravity is compensated once).
//
// Discrete form, one tick of length dt (measured): the admittance filter by
// backward Euler, q̇_d ← (q̇_d + dt u / m_c)/(1 + dt b_c / m_c) (m_c = 0: the
// pure damper q̇_d = u / b_c), stable for any dt; q_d ← q_d + dt q̇_d. Bounds
// keep a blocked robot (a wall, the safety stage's stop) from winding the
// filter up: |q̇_d| ≤ max_velocity, |q_d − q| ≤ max_position_error per joint.
// A non-finite estimate, force or result: no torque, kFaultNaN, the state held;
// a fault the law itself raised: the law's output as it is, the state held.
// Everything in update() is noexcept, fixed-size and allocation-free.

#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/filters.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

namespace backdrive::controllers {

/// The admittance structure's parameters (the yaml's `controller: admittance:`), per joint.
template <int Dof>
struct AdmittanceParams {
  using VecQ = Vector<Dof>;
  bool enabled = false;                          // false: the law's torque goes to the safety stage as it is
  VecQ mass = VecQ::Constant(1.0);               // m_c of ʲY_c [kg or kg·m²]
  VecQ damping = VecQ::Constant(20.0);           // b_c of ʲY_c [N·s/m or N·m·s/rad]
  VecQ velocity_gain = VecQ::Constant(100.0);    // k_p of ʲD [N·s/m or N·m·s/rad]
  VecQ position_gain = VecQ::Constant(1000.0);   // k_i of ʲD [N/m or N·m/rad]
  VecQ max_velocity = VecQ::Constant(1.0);       // |q̇_d| bound [m/s or rad/s]
  VecQ max_position_error = VecQ::Constant(0.02);  // |q_d − q| bound [m or rad]
  bool friction_compensation = true;             // f̂(q, q̇) in Ẑ_r
  double inertia_compensation = 0.0;             // μ in [0, 0.9]: μ M̂(q) q̈ in Ẑ_r
  double acceleration_cutoff_hz = 20.0;          // the q̈ estimate's low-pass

  void validate(const std::string& file = kParamsInCode) const {
    const std::string s = "controller.admittance.";
    detail::check_range_each<Dof>(mass, file, s + "mass", 0.0, 1e4);
    detail::check_range_each<Dof>(damping, file, s + "damping", 0.0, 1e6);
    detail::check_range_each<Dof>(velocity_gain, file, s + "velocity_gain", 0.0, 1e6);
    detail::check_range_each<Dof>(position_gain, file, s + "position_gain", 0.0, 1e8);
    detail::check_range_each<Dof>(max_velocity, file, s + "max_velocity", 1e-6, 100.0);
    detail::check_range_each<Dof>(max_position_error, file, s + "max_position_error", 1e-6, 10.0);
    detail::check_range(inertia_compensation, file, s + "inertia_compensation", 0.0, 0.9);
    detail::check_range(acceleration_cutoff_hz, file, s + "acceleration_cutoff_hz", 0.1, 1e4);
    for (int i = 0; i < Dof; ++i) {
      if (!(mass[i] + damping[i] > 0.0)) {
        throw ConfigError(file, s + "mass",
                          "joint " + std::to_string(i) +
                              ": the admittance 1/(m s + b) needs a mass or a damping above zero");
      }
    }
  }
  static AdmittanceParams from_config(const ControllerConfig& cfg) {
    const config::YamlSection s = cfg.law("admittance");
    s.allow_only({"enabled", "mass", "damping", "velocity_gain", "position_gain", "max_velocity",
                  "max_position_error", "friction_compensation", "inertia_compensation", "acceleration_cutoff_hz"});
    AdmittanceParams p;
    p.enabled = s.boolean_or("enabled", p.enabled);
    p.mass = detail::read_vector<Dof>(s, "mass", p.mass);
    p.damping = detail::read_vector<Dof>(s, "damping", p.damping);
    p.velocity_gain = detail::read_vector<Dof>(s, "velocity_gain", p.velocity_gain);
    p.position_gain = detail::read_vector<Dof>(s, "position_gain", p.position_gain);
    p.max_velocity = detail::read_vector<Dof>(s, "max_velocity", p.max_velocity);
    p.max_position_error = detail::read_vector<Dof>(s, "max_position_error", p.max_position_error);
    p.friction_compensation = s.boolean_or("friction_compensation", p.friction_compensation);
    p.inertia_compensation = detail::read_number(s, "inertia_compensation", p.inertia_compensation);
    p.acceleration_cutoff_hz = detail::read_number(s, "acceleration_cutoff_hz", p.acceleration_cutoff_hz);
    p.validate(cfg.file);
    return p;
  }
};

/// Wraps a task-level law (owned) with the admittance structure of 002 Fig. 5.
/// `law_adds_gravity`: whether the law's torque holds g(q) (its
/// gravity_compensation); the layer then takes it out of τ_e and compensates
/// gravity itself, so the torque it returns holds g(q) exactly when the law's did.
template <RobotModel M>
class AdmittanceLayer final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;
  using Params = AdmittanceParams<kDof>;
  using VecQ = Vector<kDof>;

  AdmittanceLayer(const M& model, std::unique_ptr<Base> inner, const Params& params, bool law_adds_gravity)
      : model_(model), inner_(std::move(inner)), params_(params), law_adds_gravity_(law_adds_gravity) {
    if (!inner_) throw ConfigError(kParamsInCode, "controller.admittance", "no law to wrap");
    params_.validate();
    accel_.set_cutoff(params_.acceleration_cutoff_hz);
  }

  void reset(const Input& first) noexcept override {
    const bool ok = first.joint.position.allFinite() && first.joint.velocity.allFinite();
    q_d_ = ok ? first.joint.position : VecQ::Zero();
    qd_d_ = ok ? first.joint.velocity : VecQ::Zero();
    qd_prev_ = qd_d_;
    accel_.reset(VecQ::Zero());
    inner_->reset(first);
  }

  Output update(const Input& in) noexcept override {
    Output out = inner_->update(in);
    const VecQ& q = in.joint.position;
    const VecQ& qd = in.joint.velocity;
    const double dt = in.period.count();
    // A fault the law raised (a NaN it refused, a failed inverse kinematics) is the
    // safety stage's to act on: its output goes on as it is, and the filter holds.
    if (out.fault_bits != kFaultNone) return out;
    if (!q.allFinite() || !qd.allFinite() || !in.force_world_raw.allFinite() || !out.tau_joint.allFinite() ||
        !(dt > 0.0) || !std::isfinite(dt)) {
      out.tau_joint.setZero();
      out.fault_bits |= kFaultNaN;
      return out;
    }
    const Matrix<kTask, kDof> j = jacobian(model_, q);
    const VecQ g = gravity(model_, q);
    const VecQ tau_e = law_adds_gravity_ ? VecQ(out.tau_joint - g) : out.tau_joint;  // Jᵀ F_e
    const VecQ u = tau_e + j.transpose() * in.force_world_raw;  // τ_e − τ_hs, τ_hs = −Jᵀ F_s
    // The tick's new state, committed only if the torque it gives is finite.
    VecQ qd_d = qd_d_, q_d = q_d_;
    for (int i = 0; i < kDof; ++i) {
      // ʲY_c by backward Euler (the pure damper when m_c = 0)
      const double m = params_.mass[i], b = params_.damping[i];
      double v = m > 0.0 ? (qd_d[i] + dt * u[i] / m) / (1.0 + dt * b / m) : u[i] / b;
      v = std::clamp(v, -params_.max_velocity[i], params_.max_velocity[i]);
      qd_d[i] = v;
      const double lim = params_.max_position_error[i];
      q_d[i] = std::clamp(q_d[i] + dt * v, q[i] - lim, q[i] + lim);
    }
    // ʲD: PI of velocity
    VecQ tau = params_.velocity_gain.cwiseProduct(qd_d - qd) + params_.position_gain.cwiseProduct(q_d - q);
    // ʲẐ_r q̇: the model's own dynamics
    if (params_.friction_compensation) tau += friction(model_, q, qd);
    tau += coriolis(model_, q, qd);
    LowPass<kDof> accel = accel_;
    const VecQ qdd = accel.update((qd - qd_prev_) / dt, dt);
    if (params_.inertia_compensation > 0.0) tau += params_.inertia_compensation * (mass_matrix(model_, q) * qdd);
    if (law_adds_gravity_) tau += g;
    if (!tau.allFinite() || !qdd.allFinite()) {
      out.tau_joint.setZero();
      out.fault_bits |= kFaultNaN;
      return out;
    }
    qd_d_ = qd_d;
    q_d_ = q_d;
    accel_ = accel;
    qd_prev_ = qd;
    out.tau_joint = tau;
    return out;
  }

  /// The desired joint velocity and position of the last tick (ʲY_c's output).
  const VecQ& desired_velocity() const noexcept { return qd_d_; }
  const VecQ& desired_position() const noexcept { return q_d_; }
  const Params& params() const noexcept { return params_; }
  Base& inner() noexcept { return *inner_; }

 private:
  M model_;
  std::unique_ptr<Base> inner_;
  Params params_;
  bool law_adds_gravity_ = true;
  VecQ q_d_ = VecQ::Zero();
  VecQ qd_d_ = VecQ::Zero();
  VecQ qd_prev_ = VecQ::Zero();
  LowPass<kDof> accel_;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_ADMITTANCE(EXT, M) EXT template class AdmittanceLayer<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_ADMITTANCE, extern)

}  // namespace backdrive::controllers
