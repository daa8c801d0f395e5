// The simulated plant: one 1 ms control period at its internal rate (RK4,
// sim.internal_rate_hz of the robot file), with the file's sensors and what
// holds the handle (manus, motus: the simulated patient; vertical,
// manus_vertical: the file's environment, none):
//   plant/ROBOT/step_1ms    read → write (a small torque) → advance(1 ms)
#include "bench_registry.hpp"

#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/runtime/system.hpp"

namespace backdrive::bench {
namespace {

template <RobotModel M>
void register_plant(const RobotEntry& robot, const M& m) {
  const runtime::RobotFile file = runtime::load_robot_file(robot_yaml(robot.file));
  const std::string name = std::string("plant/") + robot.name + "/step_1ms";
  benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& st) {
    auto dev = hal::sim::make_sim_device(m, file.sim);
    if (dev->configure() != hal::Status::kOk || dev->activate() != hal::Status::kOk) {
      st.SkipWithError("the simulated device does not start");
      return;
    }
    hal::Measurement<M::kDof, M::kTaskDim> meas;
    hal::Command<M::kDof> cmd;
    // hold the start: a weak joint-space spring on the measured position
    (void)dev->read(meas);
    const Vector<M::kDof> q0 = meas.joint_position;
    for (auto _ : st) {
      (void)dev->read(meas);
      cmd.joint_torque = 0.01 * (q0 - meas.joint_position) + gravity(m, meas.joint_position);
      (void)dev->write(cmd);
      dev->advance(0.001);
    }
    st.counters["internal_rate_hz"] = file.sim.internal_rate_hz;
    st.counters["environment_" + file.sim.environment.type] = 1.0;
  })->Unit(benchmark::kNanosecond);
}

const Registrar plants([] {
  for_each_robot([](const RobotEntry& robot, const auto& model) { register_plant(robot, model); });
});

}  // namespace
}  // namespace backdrive::bench
