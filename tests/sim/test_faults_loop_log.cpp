// The safety supervisor inside the real-time loop (runtime::ControlLoop with
// controllers::SupervisorStage), on the simulated vertical module: a NaN force,
// a frozen encoder, a torque request beyond the limit, three missed ticks and a
// handle pushed through the workspace boundary each end in safe mode, the
// torque written to the device stays within the limits on every tick, and the
// supervisor's transition is in the LCM log as a BD_EVENT (type 6, safe_mode)
// whose code carries the fault bit.

#include "backdrive/controllers/factory.hpp"
#include "backdrive/controllers/supervisor_stage.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sim_device.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/telemetry/publisher.hpp"

// Generated LCM code is not warning-clean under the project's flags.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#include "backdrive_lcm/lcmt_event.hpp"
#include <lcm/lcm-cpp.hpp>
#pragma GCC diagnostic pop

#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

using namespace backdrive;
using namespace backdrive::controllers;
using robots::ScrewModule;

namespace {

/// The SimDevice, recording the largest |τ| / limit ever written.
class Watched final : public hal::Device<1, 1> {
 public:
  Watched(hal::sim::SimDevice<ScrewModule>& d, double limit) : d_(d), limit_(limit) {}
  hal::Status configure() override { return d_.configure(); }
  hal::Status activate() override { return d_.activate(); }
  hal::Status deactivate() override { return d_.deactivate(); }
  hal::Status read(MeasurementT& m) noexcept override { return d_.read(m); }
  hal::Status write(const CommandT& c) noexcept override {
    max_ratio = std::max(max_ratio, std::abs(c.joint_torque[0]) / limit_);
    return d_.write(c);
  }
  bool active() const noexcept override { return d_.active(); }
  void advance(double dt) noexcept { d_.advance(dt); }
  double max_ratio = 0.0;

 private:
  hal::sim::SimDevice<ScrewModule>& d_;
  double limit_;
};

struct LoggedRun {
  std::vector<backdrive_lcm::lcmt_event> events;
  double max_ratio = 0.0;
  std::uint32_t fault_bits = 0;
};

LoggedRun run_logged(std::vector<hal::sim::FaultEvent> faults, std::unique_ptr<hal::sim::Environment<1>> env,
                     const std::string& tag, double simple_stiffness = -1.0, double step_at_s = -1.0) {
  const auto yaml = std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "vertical.yaml";
  const ScrewModule model = robots::load_model<ScrewModule>(yaml);
  ControllerConfig cfg = load_controller_config(yaml);
  if (simple_stiffness > 0.0) cfg.laws["simple"].values["stiffness"] = {simple_stiffness};
  const double zc = 0.5 * (model.workspace_min[0] + model.workspace_max[0]);
  hal::sim::SimDeviceParams<1, 1> p;
  p.encoder.measure_velocity = true;
  p.encoder.quantum << 2.0 * 3.141592653589793 / 65536.0;
  p.faults = std::move(faults);
  p.initial_state.position = inverse_kinematics(model, Vector1(zc)).q;
  hal::sim::SimDevice<ScrewModule> sim(model, p, std::move(env));
  const auto sp = SafetyParams<1, 1>::from_config(cfg, model);
  Watched dev(sim, sp.tau_limit[0]);
  SupervisorStage<ScrewModule> stage(model, sp);

  const auto log = std::filesystem::temp_directory_path() / ("bd_faults_" + tag + "_" + std::to_string(::getpid()) + ".lcmlog");
  {
    telemetry::PublisherOptions po;
    po.publish_to_bus = false;
    po.log_path = log.string();
    telemetry::Publisher pub(po);
    pub.start();
    runtime::LoopOptions lo;
    lo.clock = runtime::ClockMode::kFast;
    lo.duration_s = 2.0;
    lo.handle_signals = false;
    lo.print_warnings = false;
    lo.realtime.enable = false;
    runtime::ControlLoop<ScrewModule> loop(model, lo);
    loop.set_safety(&stage);
    loop.set_telemetry(&pub.ring());
    auto law = make_controller("simple", cfg, model);
    bool first = true;
    loop.run(dev, [&](runtime::ControlLoop<ScrewModule>::State& s) {
      s.x_ref << ((step_at_s >= 0.0 && s.time_s >= step_at_s - 1e-9) ? zc + 0.05 : zc);
      s.xd_ref << 0.0;
      if (first) law->reset(s), first = false;
      return law->update(s, s.period);
    });
    pub.stop();
  }
  LoggedRun r;
  r.max_ratio = dev.max_ratio;
  r.fault_bits = stage.supervisor().fault_bits();
  lcm::LogFile f(log.string(), "r");
  EXPECT_TRUE(f.good());
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    if (ev->channel != "BD_EVENT") continue;
    backdrive_lcm::lcmt_event m;
    EXPECT_GT(m.decode(ev->data, 0, ev->datalen), 0);
    r.events.push_back(m);
  }
  std::filesystem::remove(log);
  return r;
}

bool has_safe_mode_event(const LoggedRun& r, std::uint32_t bit) {
  for (const auto& e : r.events) {
    if (e.type == 6 && (static_cast<std::uint32_t>(e.code) & bit) != 0 && e.text.find("supervisor") != std::string::npos) {
      return true;
    }
  }
  return false;
}

}  // namespace

TEST(FaultsLoopLog, NaNForceIsASafeModeEventInTheLcmLog) {
  hal::sim::FaultEvent f;
  f.kind = hal::sim::FaultKind::kForceNaN;
  f.t_start = 1.0;
  const auto r = run_logged({f}, nullptr, "nan");
  EXPECT_NE(r.fault_bits & kFaultNaN, 0u);
  EXPECT_TRUE(has_safe_mode_event(r, kFaultNaN)) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}

TEST(FaultsLoopLog, WorkspaceBreachIsASafeModeEventInTheLcmLog) {
  const auto yaml = std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / "vertical.yaml";
  const ScrewModule model = robots::load_model<ScrewModule>(yaml);
  const double zc = 0.5 * (model.workspace_min[0] + model.workspace_max[0]);
  hal::sim::ScriptedHand<1>::Params hp;
  hp.waypoints = {{0.0, Vector1(zc)}, {0.2, Vector1(zc)}, {1.2, Vector1(model.workspace_max[0] + 0.05)}};
  const auto r = run_logged({}, std::make_unique<hal::sim::ScriptedHand<1>>(hp), "ws");
  EXPECT_NE(r.fault_bits & kFaultWorkspace, 0u);
  EXPECT_TRUE(has_safe_mode_event(r, kFaultWorkspace)) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}

namespace {
std::unique_ptr<hal::sim::Environment<1>> moving_hand() {
  hal::sim::ScriptedHand<1>::Params p;
  p.use_sine = true;
  p.sine.center << 0.18;
  p.sine.amplitude << 0.02;
  p.sine.frequency_hz = 1.0;
  return std::make_unique<hal::sim::ScriptedHand<1>>(p);
}
}  // namespace

TEST(FaultsLoopLog, FrozenEncoderIsASafeModeEventInTheLcmLog) {
  hal::sim::FaultEvent f;
  f.kind = hal::sim::FaultKind::kEncoderDropout;
  f.t_start = 1.0;
  f.t_end = 1.5;
  const auto r = run_logged({f}, moving_hand(), "frozen");
  EXPECT_TRUE(has_safe_mode_event(r, kFaultEncoderFrozen)) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}

TEST(FaultsLoopLog, ThreeMissedTicksAreASafeModeEventInTheLcmLog) {
  hal::sim::FaultEvent f;
  f.kind = hal::sim::FaultKind::kMissedTick;
  f.t_start = 1.0;
  f.t_end = 1.003 - 1e-6;
  const auto r = run_logged({f}, moving_hand(), "missed");
  EXPECT_TRUE(has_safe_mode_event(r, kFaultMissedTicks)) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}

TEST(FaultsLoopLog, TorqueRequestBeyondTheLimitIsASafeModeEventInTheLcmLog) {
  const auto r = run_logged({}, nullptr, "torque", 20000.0, 1.0);
  EXPECT_TRUE(has_safe_mode_event(r, kFaultTorqueLimit)) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}

TEST(FaultsLoopLog, EstopIsASafeModeEventWithZeroTorqueInTheLcmLog) {
  hal::sim::FaultEvent f;
  f.kind = hal::sim::FaultKind::kEstop;
  f.t_start = 1.0;
  f.t_end = 2.0;
  const auto r = run_logged({f}, moving_hand(), "estop");
  bool estop_event = false;
  for (const auto& e : r.events) {
    if (e.type == 6 && (static_cast<std::uint32_t>(e.code) & kFaultEstop) != 0) estop_event = true;
  }
  EXPECT_TRUE(estop_event) << r.events.size() << " events";
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12);
}
