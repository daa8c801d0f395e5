// The whole backdrive-run tick on MANUS allocates nothing: simulated plant and
// patient, clock task, simple impedance, safety supervisor, telemetry ring
// (publisher thread + log running). Global operator new counts the allocations
// made on the real-time thread between the first and the last of 10,000 ticks.
#include <Eigen/Geometry>

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/supervisor_stage.hpp"
#include "backdrive/hal/sim/sim_config.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/clock_task.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/telemetry/publisher.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "alloc_counter.hpp"

namespace backdrive {
namespace {

TEST(RunAlloc, ManusDemoTicksAllocateNothing) {
  const std::filesystem::path yaml = std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots/manus.yaml";
  const auto log = std::filesystem::temp_directory_path() / "bd_run_alloc.lcmlog";
  const auto model = robots::load_five_bar(yaml);
  const auto ctrl_cfg = controllers::load_controller_config(yaml);
  auto device = hal::sim::make_sim_device(model, hal::sim::load_sim_config(yaml));
  auto law = controllers::make_controller(ctrl_cfg.name, ctrl_cfg, model);
  controllers::SupervisorStage<robots::FiveBar> safety(model,
                                                       controllers::SafetyParams<2, 2>::from_config(ctrl_cfg, model));
  runtime::ClockTask<2> task(runtime::load_task_config(yaml));
  telemetry::PublisherOptions po;
  po.lcm_url = "memq://";
  po.log_path = log.string();
  telemetry::Publisher pub(po);
  pub.start();
  auto lo = runtime::load_loop_options(yaml);
  lo.clock = runtime::ClockMode::kFast;
  lo.duration_s = 10.0;
  lo.handle_signals = false;
  runtime::ControlLoop<robots::FiveBar> loop(model, lo);
  loop.set_telemetry(&pub.ring());
  loop.set_safety(&safety);
  long at_first = 0;
  long during = -1;
  std::int64_t n = 0;
  int targets = 0;
  loop.run(*device, [&](runtime::ControlLoop<robots::FiveBar>::State& s) {
    if (n++ == 0) {
      task.start(s.task.position);
      backdrive::test::alloc::this_thread = true;
      at_first = backdrive::test::alloc::count.load();
    }
    const auto ref = task.update(s.time_s);
    if (ref.target_changed) {
      ++targets;
      device->set_target(ref.target);
      loop.emit_target(ref.target_index, ref.target);
    }
    s.x_ref = ref.x;
    s.xd_ref = ref.xd;
    auto out = law->update(s, s.period);
    during = backdrive::test::alloc::count.load() - at_first;
    return out;
  });
  backdrive::test::alloc::this_thread = false;
  pub.stop();
  std::filesystem::remove(log);
  EXPECT_EQ(n, 10000);
  EXPECT_GE(targets, 3);
  EXPECT_EQ(during, 0) << "allocations on the real-time thread during 10,000 ticks of the MANUS demo";
}

}  // namespace
}  // namespace backdrive
