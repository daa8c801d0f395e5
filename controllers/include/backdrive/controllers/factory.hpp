#pragma once
// Build a law by name (the table of laws.hpp) from the `controller:` section of
// a robot yaml, wrapped in the passivity layer (passivity.hpp): the observer's
// energy is in every ControlOutput, and the passivity controller acts when
// `controller: passivity: controller: true`. With `controller: admittance:
// enabled: true` the law sits on the low-level admittance structure of 002
// Fig. 5 (admittance.hpp), inside the passivity layer: law → admittance →
// passivity, so the observer sees the port the hand feels. The safety supervisor is not a
// wrapper: it is the tick's safety stage (make_safety).

#include "backdrive/controllers/admittance.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/laws.hpp"
#include "backdrive/controllers/passivity.hpp"
#include "backdrive/controllers/safety_supervisor.hpp"
#include "backdrive/robots/shipped.hpp"

#include <memory>
#include <string>

namespace backdrive::controllers {

[[noreturn]] inline void unknown_law(const ControllerConfig& cfg, const std::string& name) {
  throw ConfigError(cfg.file, "controller.name", "unknown controller '" + name + "' (known: " + law_name_list() + ")");
}

/// Whether law `name`, as configured, adds g(q) to the torque it asks for (the
/// supervisor takes it out before checking the endpoint-force limit).
template <RobotModel M>
bool law_adds_gravity(const std::string& name, const ControllerConfig& cfg) {
  bool adds = true;
  if (!visit_law(name, [&](auto tag) {
        using Law = typename decltype(tag)::template Type<M>;
        adds = Law::Params::from_config(cfg).gravity_compensation;
      })) {
    unknown_law(cfg, name);
  }
  return adds;
}

/// The bare law (no passivity layer). Throws ConfigError for an unknown name or invalid parameters.
template <RobotModel M>
std::unique_ptr<Controller<M::kDof, M::kTaskDim>> make_law(const std::string& name, const ControllerConfig& cfg,
                                                          const M& model) {
  std::unique_ptr<Controller<M::kDof, M::kTaskDim>> law;
  if (!visit_law(name, [&](auto tag) {
        using Law = typename decltype(tag)::template Type<M>;
        law = std::make_unique<Law>(model, Law::Params::from_config(cfg));
      })) {
    unknown_law(cfg, name);
  }
  return law;
}

/// Whether law `name` supplies energy to the hand by design (an assistive law:
/// its table entry has kSuppliesEnergy = true). The passivity controller would
/// damp out exactly that assistance, so for such a law the layer only observes.
inline bool law_supplies_energy(const std::string& name) {
  bool supplies = false;
  (void)visit_law(name, [&](auto tag) {
    using Tag = decltype(tag);
    if constexpr (requires { Tag::kSuppliesEnergy; }) supplies = Tag::kSuppliesEnergy;
  });
  return supplies;
}

/// The law, on the admittance structure if `controller: admittance: enabled`,
/// wrapped in the passivity layer (observer always; the controller if
/// configured and the law is not assistive, law_supplies_energy).
/// `command_latency_ticks`: the device's (Device::command_latency_ticks()).
template <RobotModel M>
std::unique_ptr<PassivityLayer<M>> make_controller(const std::string& name, const ControllerConfig& cfg,
                                                   const M& model, int command_latency_ticks) {
  PassivityParams pp = PassivityParams::from_config(cfg);
  pp.command_latency_ticks = command_latency_ticks;
  if (law_supplies_energy(name)) pp.controller_enabled = false;
  std::unique_ptr<Controller<M::kDof, M::kTaskDim>> law = make_law(name, cfg, model);
  const auto ap = AdmittanceParams<M::kDof>::from_config(cfg);
  if (ap.enabled) law = std::make_unique<AdmittanceLayer<M>>(model, std::move(law), ap, law_adds_gravity<M>(name, cfg));
  return std::make_unique<PassivityLayer<M>>(model, std::move(law), pp);
}

/// The supervisor's limits for law `name` (model limits, then `controller: safety:`).
template <RobotModel M>
SafetyParams<M::kDof, M::kTaskDim> supervisor_params(const std::string& name, const ControllerConfig& cfg,
                                                     const M& model) {
  auto p = SafetyParams<M::kDof, M::kTaskDim>::from_config(cfg, model);
  p.gravity_in_request = law_adds_gravity<M>(name, cfg);
  return p;
}

/// The tick's safety stage for law `name`.
template <RobotModel M>
std::unique_ptr<SafetySupervisor<M>> make_safety(const std::string& name, const ControllerConfig& cfg,
                                                 const M& model) {
  return std::make_unique<SafetySupervisor<M>>(model, supervisor_params(name, cfg, model));
}

// The factory for the shipped models (robots/shipped.hpp), compiled once in
// libbackdrive with every law, layer and supervisor above:
// controllers/src/shipped_*.cpp expand BACKDRIVE_CONTROLLERS_INSTANCES.
#define BACKDRIVE_CONTROLLERS_INSTANCES_FACTORY(EXT, M)                                                             \
  EXT template bool law_adds_gravity<M>(const std::string&, const ControllerConfig&);                               \
  EXT template std::unique_ptr<Controller<M::kDof, M::kTaskDim>> make_law<M>(const std::string&,                    \
                                                                            const ControllerConfig&, const M&);     \
  EXT template std::unique_ptr<PassivityLayer<M>> make_controller<M>(const std::string&, const ControllerConfig&,   \
                                                                     const M&, int);                                \
  EXT template SafetyParams<M::kDof, M::kTaskDim> supervisor_params<M>(const std::string&, const ControllerConfig&, \
                                                                       const M&);                                   \
  EXT template std::unique_ptr<SafetySupervisor<M>> make_safety<M>(const std::string&, const ControllerConfig&, const M&);
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_CONTROLLERS_INSTANCES_FACTORY, extern)

/// Every controllers-layer instance for model M (one line per header above).
#define BACKDRIVE_CONTROLLERS_INSTANCES(EXT, M)                \
  BACKDRIVE_CONTROLLERS_INSTANCES_SIMPLE_IMPEDANCE(EXT, M)         \
  BACKDRIVE_CONTROLLERS_INSTANCES_FORCE_FEEDBACK_IMPEDANCE(EXT, M) \
  BACKDRIVE_CONTROLLERS_INSTANCES_NATURAL_ADMITTANCE(EXT, M)       \
  BACKDRIVE_CONTROLLERS_INSTANCES_CHANNEL(EXT, M)                  \
  BACKDRIVE_CONTROLLERS_INSTANCES_MINIMAL_INTERVENTION(EXT, M)     \
  BACKDRIVE_CONTROLLERS_INSTANCES_ADMITTANCE(EXT, M)               \
  BACKDRIVE_CONTROLLERS_INSTANCES_PASSIVITY(EXT, M)                \
  BACKDRIVE_CONTROLLERS_INSTANCES_SAFETY_SUPERVISOR(EXT, M)        \
  BACKDRIVE_CONTROLLERS_INSTANCES_FACTORY(EXT, M)

}  // namespace backdrive::controllers
