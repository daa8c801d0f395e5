// Speed of the --fast pipeline (issue 12's target: >= 500x real time including the log):
// the MANUS demo of backdrive-run -- simulated plant, simple impedance, safety
// supervisor, clock task, telemetry ring, publisher thread and LCM event log --
// in-process.
// Counter `speedup` = simulated seconds / wall seconds. Also the loop's own
// overhead per tick with a trivial device and law (no plant, no telemetry).
#include <Eigen/Geometry>

#include "backdrive/controllers/factory.hpp"

#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/tasks.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/telemetry/publisher.hpp"

#include "bench_registry.hpp"

#include <cstdlib>
#include <filesystem>

namespace {

using namespace backdrive;

void BM_FastDemoWithLog(benchmark::State& state) {
  const double duration_s = static_cast<double>(state.range(0));
  const std::filesystem::path yaml = std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots/manus.yaml";
  const std::filesystem::path log = std::filesystem::temp_directory_path() / "bench_run_fast.lcmlog";
  const auto model = robots::load_five_bar(yaml);
  runtime::RobotFile file = runtime::load_robot_file(yaml);
  file.loop.clock = runtime::ClockMode::kFast;
  file.loop.duration_s = duration_s;
  file.loop.handle_signals = false;
  double total_wall = 0.0;
  for (auto _ : state) {
    const std::int64_t t0 = runtime::monotonic_ns();
    auto device = hal::sim::make_sim_device(model, file.sim);
    auto stages = runtime::make_stages(model, file, "", device->command_latency_ticks());  // as backdrive-run
    telemetry::PublisherOptions po;
    po.lcm_url = "memq://";
    po.log_path = log.string();
    telemetry::Publisher pub(po);
    pub.start();
    runtime::ControlLoop<robots::FiveBar> loop(model, file.loop);
    loop.set_telemetry(&pub.ring());
    stages.attach(loop);
    loop.run(*device, *stages.law);
    pub.stop();
    total_wall += static_cast<double>(runtime::monotonic_ns() - t0) * 1e-9;
  }
  state.counters["speedup"] = duration_s * static_cast<double>(state.iterations()) / total_wall;
  state.counters["ticks_per_s"] =
      benchmark::Counter(duration_s * 1000.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  std::filesystem::remove(log);
}

// The loop's own cost per tick: schedule bookkeeping, estimation, safety,
// statistics, with a device and law that do (almost) nothing.
struct Point {
  static constexpr int kDof = 2;
  static constexpr int kTaskDim = 2;
  ActuatorLimits<2> limits = [] {
    ActuatorLimits<2> l;
    l.tau_peak = Vector2(10.0, 10.0);
    return l;
  }();
};
Vector2 forward_kinematics(const Point&, const Vector2& q) { return q; }
IkResult<2> inverse_kinematics(const Point&, const Vector2& x) { return {x, true}; }
Matrix2 jacobian(const Point&, const Vector2&) { return Matrix2::Identity(); }
Matrix2 jacobian_dot(const Point&, const Vector2&, const Vector2&) { return Matrix2::Zero(); }
Matrix2 mass_matrix(const Point&, const Vector2&) { return Matrix2::Identity(); }
Matrix2 coriolis_matrix(const Point&, const Vector2&, const Vector2&) { return Matrix2::Zero(); }
Vector2 coriolis(const Point&, const Vector2&, const Vector2&) { return Vector2::Zero(); }
Vector2 gravity(const Point&, const Vector2&) { return Vector2::Zero(); }
Vector2 friction(const Point&, const Vector2&, const Vector2&) { return Vector2::Zero(); }
double potential_energy(const Point&, const Vector2&) { return 0.0; }
SingularityInfo singularity(const Point&, const Vector2&) { return {}; }

class NullDevice final : public backdrive::bench::BenchDeviceBase<2, 2> {
 public:
  hal::Status read(MeasurementT& m) noexcept override {
    q_ += Vector2(1e-6, -1e-6);
    m.joint_position = q_;
    return hal::Status::kOk;
  }
  hal::Status write(const CommandT&) noexcept override { return hal::Status::kOk; }

 private:
  Vector2 q_ = Vector2::Zero();
};

void BM_LoopOverheadPerTick(benchmark::State& state) {
  runtime::LoopOptions o;
  o.clock = runtime::ClockMode::kFast;
  o.duration_s = 10.0;
  o.handle_signals = false;
  std::int64_t ticks = 0;
  for (auto _ : state) {
    runtime::ControlLoop<Point> loop(Point{}, o);
    NullDevice dev;
    loop.run(dev, [](const auto& s) { return Vector2(-s.task.velocity); });
    ticks += loop.statistics().ticks;
  }
  state.counters["ns_per_tick"] =
      benchmark::Counter(static_cast<double>(ticks), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
const backdrive::bench::Registrar run_fast([] {
  // 60 s of the demo with its log; speedup = simulated s / wall s (target >= 500).
  // The smoke run (BACKDRIVE_BENCH_SMOKE set, ctest) keeps the name, runs 2 s once.
  const bool smoke = std::getenv("BACKDRIVE_BENCH_SMOKE") != nullptr;
  benchmark::RegisterBenchmark("run_fast/manus/60s_with_log", BM_FastDemoWithLog)
      ->Arg(smoke ? 2 : 60)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(smoke ? 1 : 3);
  benchmark::RegisterBenchmark("loop/null_device/overhead", BM_LoopOverheadPerTick)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
});

}  // namespace
