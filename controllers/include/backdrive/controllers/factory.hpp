#pragma once
// Build a law by name from the `controller:` section of a robot yaml.
// Names: "simple" (Cartesian simple impedance, 000 eq. 3), "joint" (joint-space
// simple impedance), "force-feedback" (000 eq. 5-7), "nac" (natural admittance).
// Each law added to controllers/ registers its name here.
//
// make_controller wraps every law in the passivity layer (passivity.hpp), so the
// observer's energy is in every ControlOutput; the passivity controller acts only
// when `controller: passivity: controller: 1`. make_supervised additionally wraps
// the result in the safety supervisor (safety_supervisor.hpp) with the limits of
// the model and the `controller: safety:` overrides.

#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/force_feedback_impedance.hpp"
#include "backdrive/controllers/natural_admittance.hpp"
#include "backdrive/controllers/passivity.hpp"
#include "backdrive/controllers/safety_supervisor.hpp"
#include "backdrive/controllers/simple_impedance.hpp"

#include <memory>
#include <string>
#include <vector>

namespace backdrive::controllers {

inline std::vector<std::string> controller_names() { return {"simple", "joint", "force-feedback", "nac"}; }

/// The joint-space law's Params from `controller: joint:`.
template <RobotModel M>
typename JointImpedance<M>::Params joint_params(const ControllerConfig& cfg) {
  typename JointImpedance<M>::Params p;
  p.stiffness = detail::read_vector<M::kDof>(cfg, "joint", "stiffness", p.stiffness);
  p.damping = detail::read_vector<M::kDof>(cfg, "joint", "damping", p.damping);
  p.gravity_compensation = detail::read_scalar(cfg, "joint", "gravity_compensation", 1.0) != 0.0;
  return p;
}

/// Whether law `name`, as configured, adds g(q) to the torque it asks for (the
/// supervisor takes it out before checking the endpoint-force limit).
template <RobotModel M>
bool law_adds_gravity(const std::string& name, const ControllerConfig& cfg) {
  if (name == "simple") return CartesianImpedance<M>::Params::from_config(cfg).gravity_compensation;
  if (name == "joint") return joint_params<M>(cfg).gravity_compensation;
  if (name == "force-feedback") return ForceFeedbackImpedance<M>::Params::from_config(cfg).gravity_compensation;
  if (name == "nac") return NaturalAdmittance<M>::Params::from_config(cfg).gravity_compensation;
  return true;
}

/// The bare law (no passivity layer). Throws ConfigError for an unknown name or invalid parameters.
template <RobotModel M>
std::unique_ptr<Controller<M::kDof, M::kTaskDim>> make_law(const std::string& name, const ControllerConfig& cfg,
                                                          const M& model) {
  if (name == "simple") {
    return std::make_unique<CartesianImpedance<M>>(model, CartesianImpedance<M>::Params::from_config(cfg));
  }
  if (name == "joint") {
    const auto p = joint_params<M>(cfg);
    detail::validate_for_file(p, cfg, "joint");
    return std::make_unique<JointImpedance<M>>(model, p);
  }
  if (name == "force-feedback") {
    return std::make_unique<ForceFeedbackImpedance<M>>(model,
                                                       ForceFeedbackImpedance<M>::Params::from_config(cfg));
  }
  if (name == "nac") {
    return std::make_unique<NaturalAdmittance<M>>(model, NaturalAdmittance<M>::Params::from_config(cfg));
  }
  std::string known;
  for (const auto& n : controller_names()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError(cfg.file, "controller.name", "unknown controller '" + name + "' (known: " + known + ")");
}

/// The law wrapped in the passivity layer (observer always; controller if configured).
template <RobotModel M>
std::unique_ptr<Controller<M::kDof, M::kTaskDim>> make_controller(const std::string& name,
                                                                 const ControllerConfig& cfg,
                                                                 const M& model) {
  return std::make_unique<PassivityLayer<M>>(model, make_law(name, cfg, model), PassivityParams::from_config(cfg));
}

/// The supervisor's limits for law `name` (model limits, then `controller: safety:`).
template <RobotModel M>
SafetyParams<M::kDof, M::kTaskDim> supervisor_params(const std::string& name, const ControllerConfig& cfg,
                                                     const M& model) {
  auto p = SafetyParams<M::kDof, M::kTaskDim>::from_config(cfg, model);
  p.gravity_in_request = law_adds_gravity<M>(name, cfg);
  return p;
}

/// make_controller wrapped in the safety supervisor.
template <RobotModel M>
std::unique_ptr<SafetySupervisor<M>> make_supervised(const std::string& name, const ControllerConfig& cfg,
                                                     const M& model) {
  return std::make_unique<SafetySupervisor<M>>(model, make_controller(name, cfg, model),
                                               supervisor_params(name, cfg, model));
}

}  // namespace backdrive::controllers
