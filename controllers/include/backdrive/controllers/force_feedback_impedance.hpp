#pragma once
// Force-feedback impedance control (000 eq. 5-7).
//
//   F_pd = −K(x − x₀) − B(ẋ − ẋ₀)                    000 eq. (5), task space
//   F_a  = F_pd + K_f (F_pd + F_e)                   the law that yields 000 eq. (7)
//   τ    = Jᵀ(q) F_a  [+ g(q) when gravity_compensation]
//
// Substituted into 000 eq. (4), M z̈ + F_f + m g = F_a + F_e, this gives
//   M z̈/(1+K_f) + F_f/(1+K_f) + m g/(1+K_f) + B(ż − ż₀) + K(z − z₀) = F_e   000 eq. (7)
// so the mass, friction and gravity the hand feels are divided by 1 + K_f while
// the stiffness and damping are the commanded K and B.
//
// 000 prints eq. (6) as F_a = K_f (F_pd + F_e). That law does not give eq. (7):
// it gives M z̈/(1+K_f) + ... + (K_f/(1+K_f))·(B(ż−ż₀) + K(z−z₀)) = F_e, i.e. the
// rendered stiffness and damping shrink by K_f/(1+K_f) (5/6 at K_f = 5). The
// project implements the feed-forward form above, which is what eq. (7) and
// the paper's text (a simple impedance controller "augmented with" a
// proportional force loop) describe; test_ctl_force_feedback pins the choice.
//
// F_e is ControlInput::force_world, the force the environment (the hand)
// applies to the handle, low-passed once by the tick's estimator
// (loop.force_cutoff_hz), because the loop gain K_f multiplies the sensor's
// noise. The filter's lag and the command latency change what the hand feels
// slightly (docs/controllers/force_feedback.md, "What latency and filters do").
//
// Passivity: on a rigid plant the law is passive (apparent mass M/(1+K_f) > 0);
// with a compliant transmission between actuator and sensor it is passive only
// for K_f ≤ m₁/m₂ (Colgate; docs/controllers/force_feedback.md). Wrap it in the
// passivity layer (passivity.hpp) where the environment can be stiff.

#include "backdrive/controller.hpp"
#include "backdrive/controllers/law_support.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

namespace backdrive::controllers {

template <RobotModel M>
class ForceFeedbackImpedance final : public Controller<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTask = M::kTaskDim;
  using Base = Controller<kDof, kTask>;
  using typename Base::Input;
  using typename Base::Output;

  struct Params {
    Vector<kTask> stiffness = Vector<kTask>::Constant(100.0);  // K [N/m]
    Vector<kTask> damping = Vector<kTask>::Constant(10.0);     // B [N·s/m]
    double force_gain = 5.0;                                   // K_f [-] (000: 5)
    bool gravity_compensation = false;                         // eq. (7) divides gravity instead

    void validate(const std::string& file = kParamsInCode) const {
      detail::check_range_each<kTask>(stiffness, file, "controller.force-feedback.stiffness", 0.0, 1e6);
      detail::check_range_each<kTask>(damping, file, "controller.force-feedback.damping", 0.0, 1e5);
      detail::check_range(force_gain, file, "controller.force-feedback.force_gain", 0.0, 100.0);
    }
    static Params from_config(const ControllerConfig& cfg) {
      const config::YamlSection s = cfg.law("force-feedback");
      s.allow_only({"stiffness", "damping", "force_gain", "gravity_compensation"});
      Params p;
      p.stiffness = detail::read_vector<kTask>(s, "stiffness", p.stiffness);
      p.damping = detail::read_vector<kTask>(s, "damping", p.damping);
      p.force_gain = detail::read_number(s, "force_gain", p.force_gain);
      p.gravity_compensation = s.boolean_or("gravity_compensation", p.gravity_compensation);
      p.validate(cfg.file);
      return p;
    }
  };

  ForceFeedbackImpedance(const M& model, const Params& params) : model_(model), params_(params) {
    params_.validate();
  }

  void reset(const Input&) noexcept override {}

  Output update(const Input& in) noexcept override {
    Output out;
    const Vector<kTask>& f_e = in.force_world;  // filtered by the estimator
    // 000 eq. (5)
    const Vector<kTask> f_pd = params_.stiffness.cwiseProduct(in.x_ref - in.task.position) +
                               params_.damping.cwiseProduct(in.xd_ref - in.task.velocity);
    // The law that yields 000 eq. (7) (eq. (6) as printed omits the leading F_pd).
    const Vector<kTask> f_a = f_pd + params_.force_gain * (f_pd + f_e);
    out.tau_joint.noalias() = jacobian(model_, in.joint.position).transpose() * f_a;
    if (params_.gravity_compensation) out.tau_joint += gravity(model_, in.joint.position);
    out.x_ref = in.x_ref;
    out.stiffness = params_.stiffness;
    return out;
  }

  const Params& params() const noexcept { return params_; }

 private:
  M model_;
  Params params_;
};

struct ForceFeedbackLaw {
  static constexpr const char* kName = "force-feedback";
  static constexpr const char* kDescription =
      "force-feedback impedance, F_a = F_pd + K_f (F_pd + F_e) (000 eq. 5-7, the law that gives eq. 7)";
  template <RobotModel M>
  using Type = ForceFeedbackImpedance<M>;
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_CONTROLLERS_INSTANCES_FORCE_FEEDBACK_IMPEDANCE(EXT, M) EXT template class ForceFeedbackImpedance<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_FORCE_FEEDBACK_IMPEDANCE, extern)

}  // namespace backdrive::controllers
