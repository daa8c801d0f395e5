#pragma once
// Build a law by name from the `controller:` section of a robot yaml.
// Names: "simple" (Cartesian simple impedance), "joint" (joint-space simple impedance).
// Each law added to controllers/ registers its name here.

#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/simple_impedance.hpp"

#include <memory>
#include <string>
#include <vector>

namespace backdrive::controllers {

inline std::vector<std::string> controller_names() { return {"simple", "joint"}; }

/// Throws ConfigError for an unknown name or invalid parameters.
template <RobotModel M>
std::unique_ptr<Controller<M::kDof, M::kTaskDim>> make_controller(const std::string& name,
                                                                 const ControllerConfig& cfg,
                                                                 const M& model) {
  if (name == "simple") {
    return std::make_unique<CartesianImpedance<M>>(model,
                                                   CartesianImpedance<M>::Params::from_config(cfg));
  }
  if (name == "joint") {
    typename JointImpedance<M>::Params p;
    p.stiffness = detail::to_vector<M::kDof>(read_numbers(cfg, "joint", "stiffness", M::kDof,
        std::vector<double>(M::kDof, 50.0)));
    p.damping = detail::to_vector<M::kDof>(read_numbers(cfg, "joint", "damping", M::kDof,
        std::vector<double>(M::kDof, 2.0)));
    try {
      return std::make_unique<JointImpedance<M>>(model, p);
    } catch (const ConfigError& e) {
      throw ConfigError(cfg.file, "controller.joint." + e.element(), e.problem());
    }
  }
  std::string known;
  for (const auto& n : controller_names()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError(cfg.file, "controller.name", "unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace backdrive::controllers
