// The laws, the safety stage and the one tick, per robot:
//   law/ROBOT/LAW               one update of the bare law (every law of controllers/laws.hpp
//                               the robot file configures)
//   law/ROBOT/LAW+passivity     the same inside the passivity layer (observer; controller if configured)
//   safety/ROBOT/supervisor     the safety stage's admit + apply
//   tick/ROBOT/full             runtime::Tick::step, the one tick: read (a replayed motion) →
//                               estimate → task → admit → law in its passivity layer → safety →
//                               write → telemetry enqueue (popped again each iteration); the
//                               task is `hold` (the replayed hand does not chase clock targets)
// Inputs come from the tick's own estimator over a replayed smooth motion
// (bench_common.hpp), so every law sees a plausible, continuous state.
#include "bench_registry.hpp"

#include "backdrive/controllers/factory.hpp"
#include "backdrive/runtime/estimator.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/runtime/tick.hpp"

#include <memory>

namespace backdrive::bench {
namespace {

/// Fails the benchmark with `why` and the names of `faults`.
void fail_with_faults(benchmark::State& st, const char* why, std::uint32_t faults) {
  char names[128];
  format_fault_names(faults, names, sizeof names);
  const std::string msg = std::string(why) + ": " + names;
  st.SkipWithError(msg.c_str());
}

template <RobotModel M>
struct Inputs {
  std::vector<ControlInput<M::kDof, M::kTaskDim>> in;
  std::vector<hal::Measurement<M::kDof, M::kTaskDim>> raw;
};

/// ReplayDevice::kSamples inputs from the estimator (the file's filter cut-offs).
template <RobotModel M>
std::shared_ptr<Inputs<M>> make_inputs(const M& m, const runtime::RobotFile& file) {
  auto out = std::make_shared<Inputs<M>>();
  ReplayDevice<M> dev(m);
  runtime::Estimator<M> est(m, runtime::EstimatorOptions{file.loop.velocity_cutoff_hz, file.loop.force_cutoff_hz});
  ControlInput<M::kDof, M::kTaskDim> in;
  for (std::size_t k = 0; k < 2 * ReplayDevice<M>::kSamples; ++k) {  // one period to settle the filters
    hal::Measurement<M::kDof, M::kTaskDim> meas;
    (void)dev.read(meas);
    est.estimate(meas, k == 0 ? 0.0 : 0.001, in);
    if (k == 0) in.x_ref = in.task.position;
    in.time_s = 0.001 * static_cast<double>(k);
    if (k >= ReplayDevice<M>::kSamples) {
      out->in.push_back(in);
      out->raw.push_back(meas);
    }
  }
  return out;
}

template <RobotModel M>
void register_laws(const RobotEntry& robot, const M& m) {
  const runtime::RobotFile file = runtime::load_robot_file(robot_yaml(robot.file));
  const auto inputs = make_inputs(m, file);
  const std::size_t n = inputs->in.size();
  for (const auto& info : controllers::law_table()) {
    const std::string law = info.name;
    try {
      (void)controllers::make_law(law, file.controller, m);
    } catch (const ConfigError&) {
      continue;  // the robot file does not configure this law
    }
    const std::string pre = std::string("law/") + robot.name + "/" + law;
    // one update per iteration of the law `make()` builds, over the replayed inputs
    auto reg = [&](const std::string& name, auto make) {
      benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& st) {
        auto c = make();
        c->reset(inputs->in[0]);
        std::size_t i = 0;
        for (auto _ : st) {
          benchmark::DoNotOptimize(c->update(inputs->in[i]));
          i = i + 1 == n ? 0 : i + 1;
        }
      })->Unit(benchmark::kNanosecond);
    };
    reg(pre, [=] { return controllers::make_law(law, file.controller, m); });
    reg(pre + "+passivity", [=] { return controllers::make_controller(law, file.controller, m, 1); });
  }

  benchmark::RegisterBenchmark((std::string("safety/") + robot.name + "/supervisor").c_str(), [=](benchmark::State& st) {
    auto safety = controllers::make_safety(file.controller.name, file.controller, m);
    auto law = controllers::make_law(file.controller.name, file.controller, m);
    law->reset(inputs->in[0]);
    std::vector<ControlOutput<M::kDof, M::kTaskDim>> outs;
    for (const auto& in : inputs->in) outs.push_back(law->update(in));
    safety->reset();
    std::size_t i = 0;
    TickTiming timing;
    std::int64_t refused = 0;
    std::uint32_t faults = kFaultNone;
    for (auto _ : st) {
      const SafetyContext<M::kDof, M::kTaskDim> ctx{inputs->in[i], inputs->raw[i], hal::Status::kOk, timing};
      ControlOutput<M::kDof, M::kTaskDim> out = outs[i];
      if (!safety->admit(ctx)) ++refused;
      safety->apply(ctx, out);
      faults |= out.fault_bits;
      benchmark::DoNotOptimize(out);
      ++timing.slot;
      i = i + 1 == n ? 0 : i + 1;
    }
    if (refused > 0 || faults != kFaultNone) fail_with_faults(st, "the safety stage stopped the replayed motion", faults);
  })->Unit(benchmark::kNanosecond);

  benchmark::RegisterBenchmark((std::string("tick/") + robot.name + "/full").c_str(), [=](benchmark::State& st) {
    ReplayDevice<M> dev(m);
    runtime::RobotFile held = file;  // hold the start: the replayed hand does not follow a clock target
    held.task.name = "hold";
    auto stages = runtime::make_stages(m, held, "", dev.command_latency_ticks());
    runtime::Tick<M> tick(m, runtime::EstimatorOptions{file.loop.velocity_cutoff_hz, file.loop.force_cutoff_hz});
    tick.set_stages(stages.task.get(), stages.law.get(), stages.safety.get());
    telemetry::TelemetryRing ring(1024);
    runtime::TelemetryOut sink;
    sink.attach(&ring, false);
    tick.set_telemetry(&sink);
    tick.reset();
    TickTiming timing;
    runtime::TickClock clock;
    std::int64_t not_run = 0;
    std::uint32_t faults = kFaultNone;
    telemetry::Record r;
    for (auto _ : st) {
      const runtime::TickReport rep = tick.step(dev, timing, clock);
      if (!rep.law_ran || rep.safe_mode) ++not_run;
      faults |= rep.fault_bits;
      while (ring.try_pop(r)) benchmark::DoNotOptimize(r);
      ++timing.slot;
      clock.time_s += 0.001;
      clock.utime += 1000;
    }
    st.counters["dropped"] = static_cast<double>(sink.dropped());
    if (not_run > 0 || faults != kFaultNone) {
      fail_with_faults(st, "a replayed tick stopped the law (the benchmark would time a stopped tick)", faults);
    }
  })->Unit(benchmark::kNanosecond);
}

const Registrar laws([] {
  for_each_robot([](const RobotEntry& robot, const auto& model) { register_laws(robot, model); });
});

}  // namespace
}  // namespace backdrive::bench
