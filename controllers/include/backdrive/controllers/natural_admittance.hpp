#pragma once
// Natural admittance control (Newman 1992, cited by 000 as [17]).
//
// An admittance model driven by the measured interaction force F_e gives a
// reference velocity v_r; a high-gain velocity compensator C(s) makes the robot
// track it:
//
//   F_imp = K(x₀ − x) + B(ẋ₀ − ẋ)                       the chosen impedance
//   M_m v̇_r = F_e + F_imp                               admittance model, M_m = μ·Λ(q)
//   F_c   = C(s)(v_r − ẋ),  C(s) = (K_v + K_i/s)·1/(1 + s/ω_r)   PI with roll-off
//   F_a   = F_imp + F_c,    τ = Jᵀ F_a + g(q)
//
// Λ(q) = (J B⁻¹ Jᵀ)⁻¹ is the robot's natural (physical) inertia at the handle
// and μ = mass_scale. With the plant M ẍ = F_a + F_e − F_f and μ = 1, the
// tracking error e = v_r − ẋ obeys (M s + C(s)) e = F_f: for any compensator
// C the closed-loop admittance is the model's, ẋ = v_r = (F_e + F_imp)/(M s),
// and friction enters only through F_f/(M s + C(s)), which the high-gain PI
// rejects (completely at steady velocity). The port is then passive: a mass, a
// spring K and a damper B. With μ < 1 (less than the natural inertia) the real
// part of the admittance is K_v(μ − 1)/(μ(K_v² + ω²M²)) < 0 at every frequency
// (for a proportional C): the port is active, which is why NAC keeps the
// natural inertia. docs/controllers/natural_admittance.md derives both.
//
// Discrete form (one tick of length dt, measured): the model is first advanced
// over the tick that just ended, with the trapezoid of the F_e samples (what
// the plant itself integrated over that tick) and the F_imp commanded on the
// previous tick; then e = v_r − ẋ is formed at this sample. Integrating the
// model with a force the plant did not feel (a filtered or a one-sided sample)
// excites e with F_e and makes the port active against stiff environments:
// the law therefore takes the estimator's UNFILTERED force,
// ControlInput::force_world_raw (docs/controllers/natural_admittance.md,
// "Which force"), and has no force filter of its own.
// The integral term is clamped (anti-windup, integral_limit_N) and |e| is
// bounded by max_velocity_error (so a blocked robot cannot wind the model up).

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/filters.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <algorithm>

namespace backdrive::controllers {

template <RobotModel M>
class NaturalAdmittance final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;

  struct Params {
    Vector<kTask> stiffness = Vector<kTask>::Constant(100.0);    // K [N/m]
    Vector<kTask> damping = Vector<kTask>::Constant(10.0);       // B [N·s/m]
    double mass_scale = 1.0;                                     // μ = M_m / Λ [-]; < 1 is not passive
    // Defaults are conservative for a ~1-5 kg handle inertia at 1 kHz (K_v·dt/Λ ≲ 0.3);
    // each robot's yaml sets its own. A large K_i is not passive with friction (see docs).
    Vector<kTask> velocity_gain = Vector<kTask>::Constant(400.0);     // K_v [N·s/m]
    Vector<kTask> integral_gain = Vector<kTask>::Constant(800.0);     // K_i [N/m]
    double rolloff_hz = 150.0;                                   // ω_r/2π, 0 = none
    Vector<kTask> integral_limit_N = Vector<kTask>::Constant(40.0);   // |∫ K_i e| bound [N]
    double max_velocity_error = 0.3;                             // |v_r − ẋ| bound [m/s]
    bool gravity_compensation = true;

    void validate(const std::string& file = kParamsInCode) const {
      const std::string law = "controller.nac.";
      detail::check_range_each<kTask>(stiffness, file, law + "stiffness", 0.0, 1e6);
      detail::check_range_each<kTask>(damping, file, law + "damping", 0.0, 1e5);
      detail::check_range(mass_scale, file, law + "mass_scale", 0.05, 20.0);
      detail::check_range_each<kTask>(velocity_gain, file, law + "velocity_gain", 0.0, 1e6);
      detail::check_range_each<kTask>(integral_gain, file, law + "integral_gain", 0.0, 1e8);
      detail::check_range(rolloff_hz, file, law + "rolloff_hz", 0.0, 1e5);
      detail::check_range_each<kTask>(integral_limit_N, file, law + "integral_limit_N", 0.0, 1e5);
      detail::check_range(max_velocity_error, file, law + "max_velocity_error", 1e-6, 100.0);
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("nac");
      s.allow_only({"stiffness", "damping", "mass_scale", "velocity_gain", "integral_gain", "rolloff_hz",
                    "integral_limit_N", "max_velocity_error", "gravity_compensation"});
      Params p;
      p.stiffness = detail::read_vector<kTask>(s, "stiffness", p.stiffness);
      p.damping = detail::read_vector<kTask>(s, "damping", p.damping);
      p.mass_scale = detail::read_number(s, "mass_scale", p.mass_scale);
      p.velocity_gain = detail::read_vector<kTask>(s, "velocity_gain", p.velocity_gain);
      p.integral_gain = detail::read_vector<kTask>(s, "integral_gain", p.integral_gain);
      p.rolloff_hz = detail::read_number(s, "rolloff_hz", p.rolloff_hz);
      p.integral_limit_N = detail::read_vector<kTask>(s, "integral_limit_N", p.integral_limit_N);
      p.max_velocity_error = detail::read_number(s, "max_velocity_error", p.max_velocity_error);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.validate(cfg.file);
      return p;
    }
  };

  NaturalAdmittance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
    rolloff_.set_cutoff(params_.rolloff_hz);
  }

  /// The model starts at the robot's velocity, with no stored compensator effort.
  void reset(const Input& first) noexcept override {
    v_ref_ = first.task.velocity;
    integral_.setZero();
    rolloff_.reset(Vector<kTask>::Zero());
    f_e_prev_ = first.force_world_raw;
    f_imp_prev_ = impedance_force(first);
  }

  Output update(const Input& in) noexcept override {
    Output out;
    const double dt = in.period.count() > 0.0 ? in.period.count() : 0.0;
    const Vector<kTask>& f_e = in.force_world_raw;  // unfiltered: what the plant felt
    const Vector<kTask> f_imp = impedance_force(in);

    // Admittance model with the natural inertia, M_m v̇_r = F_e + F_imp, advanced over
    // the tick that just ended: F_e by the trapezoid of its samples (what the plant
    // integrated over that tick), F_imp as commanded on the previous tick.
    mass_model_ = params_.mass_scale * task_inertia(model_, in.joint.position);
    v_ref_ += dt * mass_model_.inverse() * (0.5 * (f_e + f_e_prev_) + f_imp_prev_);
    f_e_prev_ = f_e;
    f_imp_prev_ = f_imp;

    // Velocity compensator on the tracking error at this sample.
    Vector<kTask> e = v_ref_ - in.task.velocity;
    const double e_norm = e.norm();
    if (e_norm > params_.max_velocity_error) {
      e *= params_.max_velocity_error / e_norm;
      v_ref_ = in.task.velocity + e;
    }
    integral_ += dt * params_.integral_gain.cwiseProduct(e);
    integral_ = integral_.cwiseMax(-params_.integral_limit_N).cwiseMin(params_.integral_limit_N);
    const Vector<kTask> f_c = rolloff_.update(params_.velocity_gain.cwiseProduct(e) + integral_, dt);

    const Vector<kTask> f_a = f_imp + f_c;
    out.tau_joint.noalias() = jacobian(model_, in.joint.position).transpose() * f_a;
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    out.x_ref = in.x_ref;
    out.stiffness = params_.stiffness;
    return out;
  }

  const Params& params() const noexcept { return params_; }
  /// Reference velocity of the admittance model after the last update [m/s].
  const Vector<kTask>& reference_velocity() const noexcept { return v_ref_; }
  /// M_m used in the last update [kg].
  const Matrix<kTask>& model_mass() const noexcept { return mass_model_; }

 private:
  M model_;
  Params params_;
  Vector<kTask> v_ref_ = Vector<kTask>::Zero();
  Vector<kTask> integral_ = Vector<kTask>::Zero();
  Matrix<kTask> mass_model_ = Matrix<kTask>::Identity();
  LowPass<kTask> rolloff_;
  Vector<kTask> f_e_prev_ = Vector<kTask>::Zero();
  Vector<kTask> f_imp_prev_ = Vector<kTask>::Zero();

  Vector<kTask> impedance_force(const Input& in) const noexcept {
    return params_.stiffness.cwiseProduct(in.x_ref - in.task.position) +
           params_.damping.cwiseProduct(in.xd_ref - in.task.velocity);
  }
};

struct NaturalAdmittanceLaw {
  static constexpr const char* kName = "nac";
  static constexpr const char* kDescription =
      "natural admittance control: admittance model with the natural inertia, PI velocity loop (Newman, 000 [17])";
  template <RobotModel M>
  using Type = NaturalAdmittance<M>;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_NATURAL_ADMITTANCE(EXT, M) EXT template class NaturalAdmittance<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_NATURAL_ADMITTANCE, extern)

}  // namespace backdrive::controllers
