#pragma once
// From a robot file to a running system, wired the same way for every program
// (backdrive-run, the experiments, a lab's own executable, tests):
//
//   const auto file = runtime::load_robot_file("robots/manus.yaml");   // every section, checked
//   const auto model = robots::load_model<robots::FiveBar>(file.path);
//   auto device = hal::sim::make_sim_device(model, file.sim);         // or a real device
//   auto stages = runtime::make_stages(model, file, "simple", device->command_latency_ticks());
//   runtime::ControlLoop<robots::FiveBar> loop(model, file.loop);
//   stages.attach(loop);                                              // task and safety stages
//   loop.run(*device, *stages.law);                                   // or a lab's own callback
//
// Everything that can fail does so here, outside the loop, with a ConfigError
// naming the file and the element, before any torque is written.

#include "backdrive/config/error.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/factory.hpp"
#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/shipped.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/loop_options.hpp"
#include "backdrive/runtime/tasks.hpp"
#include "backdrive/telemetry/publisher.hpp"
#include "backdrive/telemetry/telemetry_config.hpp"

#include <filesystem>
#include <memory>
#include <string>

namespace backdrive::runtime {

/// Every section of a robot file, read and checked.
struct RobotFile {
  std::filesystem::path path;
  robots::RobotInfo info;
  controllers::ControllerConfig controller;
  hal::sim::SimConfig sim;
  LoopOptions loop;
  TaskConfig task;
  telemetry::PublisherOptions telemetry;
};

/// Reads robot, controller, sim, loop, task and telemetry sections (the model
/// itself: robots::load_model / load_robot). Throws ConfigError.
RobotFile load_robot_file(const std::filesystem::path& yaml_file);

/// The stages of one run: the law in its passivity layer, the safety
/// supervisor configured for that law, the task stage.
template <RobotModel M>
struct Stages {
  std::string law_name;
  std::unique_ptr<controllers::PassivityLayer<M>> law;
  std::unique_ptr<controllers::SafetySupervisor<M>> safety;
  std::unique_ptr<TaskStage<M::kDof, M::kTaskDim>> task;

  /// Hand the task and safety stages to a loop (the law goes to run()).
  void attach(ControlLoop<M>& loop) const noexcept {
    loop.set_task(task.get());
    loop.set_safety(safety.get());
  }
};

/// Build the stages for law `law_name` (empty: the file's controller.name).
/// `command_latency_ticks`: the device's (Device::command_latency_ticks()).
template <RobotModel M>
Stages<M> make_stages(const M& model, const RobotFile& file, const std::string& law_name, int command_latency_ticks) {
  Stages<M> s;
  s.law_name = law_name.empty() ? file.controller.name : law_name;
  s.law = controllers::make_controller(s.law_name, file.controller, model, command_latency_ticks);
  s.safety = controllers::make_safety(s.law_name, file.controller, model);
  s.task = make_task<M::kDof, M::kTaskDim>(file.task);
  return s;
}

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(EXT, M) EXT template struct Stages<M>; \
  EXT template Stages<M> make_stages<M>(const M&, const RobotFile&, const std::string&, int);
// Not for the rigid handle: its 6 task axes have no task stage (tasks.hpp's
// tasks are planar or 3-D), so make_stages does not compile for it.
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(extern, ::backdrive::robots::FiveBar)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(extern, ::backdrive::robots::ScrewModule)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(extern, ::backdrive::robots::CartesianBelt)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(extern, ::backdrive::robots::ManusVertical)

}  // namespace backdrive::runtime
