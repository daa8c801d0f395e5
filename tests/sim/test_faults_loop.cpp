// Every fault bit of the fault table (include/backdrive/faults.hpp) raised
// through runtime::ControlLoop, on the simulated robots of the shipped robot
// files (their sensing, latency and plant), with the supervisor the file
// configures as the tick's safety stage and telemetry written to an LCM log.
// For each: safe mode on the very tick the fault is visible in what the tick
// read (or, for conditions that need history, on the tick the detection
// condition recomputed here from the measurements is met), a BD_EVENT
// safe_mode in the log whose code carries the bit, and no torque beyond the
// limits written to the device on any tick. The table test at the end checks
// that no bit of the table is left without a test here.

#include "backdrive/controllers/factory.hpp"
#include "backdrive/faults.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/system.hpp"
#include "backdrive/telemetry/publisher.hpp"

#include "loop_harness.hpp"

#include "lcm_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <cctype>
#include <string>
#include <vector>

using namespace backdrive;
using hal::sim::FaultEvent;
using hal::sim::FaultKind;

namespace {

std::filesystem::path robot_file(const char* name) { return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / name; }

void busy_wait_ns(std::int64_t ns) noexcept {
  const std::int64_t until = runtime::monotonic_ns() + ns;
  while (runtime::monotonic_ns() < until) {
  }
}

/// The file's simulated device, with hooks that make its reads slow or fail.
template <class M>
class Hooked final : public hal::Device<M::kDof, M::kTaskDim> {
 public:
  using Base = hal::Device<M::kDof, M::kTaskDim>;
  explicit Hooked(std::unique_ptr<hal::sim::SimDevice<M>> d) : d_(std::move(d)) {}
  hal::Status configure() override { return d_->configure(); }
  hal::Status activate() override { return d_->activate(); }
  hal::Status deactivate() override { return d_->deactivate(); }
  hal::Status read(typename Base::MeasurementT& m) noexcept override {
    const std::int64_t n = reads++;
    if (n >= slow_from && n < slow_until) busy_wait_ns(slow_ns);
    if (n == error_at) return hal::Status::kError;
    return d_->read(m);
  }
  hal::Status write(const typename Base::CommandT& c) noexcept override { return d_->write(c); }
  bool active() const noexcept override { return d_->active(); }
  void set_task_target(const Vector<M::kTaskDim>& t) noexcept override { d_->set_task_target(t); }
  int command_latency_ticks() const noexcept override { return d_->command_latency_ticks(); }
  void advance(double dt) noexcept { d_->advance(dt); }

  std::int64_t reads = 0;
  std::int64_t slow_from = -1, slow_until = -1, slow_ns = 0;
  std::int64_t error_at = -1;

 private:
  std::unique_ptr<hal::sim::SimDevice<M>> d_;
};

template <class M>
struct FaultSetup {
  const char* file = "vertical.yaml";
  std::string law = "simple";
  std::vector<std::pair<std::string, std::string>> overrides;  // controller.<law>.<field> = value
  std::vector<FaultEvent> faults;
  std::function<std::unique_ptr<hal::sim::Environment<M::kTaskDim>>()> environment;  // null: the file's
  std::function<void(double, Vector<M::kTaskDim>&)> reference;                       // null: hold the start
  bool real_time = false;
  double seconds = 2.0;
  std::function<void(Hooked<M>&)> hook;
  /// True on the first tick whose measurement shows the fault (or meets its detection condition).
  std::function<bool(const typename runtime::ControlLoop<M>::View&)> visible;
  std::function<void(runtime::ControlLoop<M>&)> loop_hook;                     // before the run
  std::function<void(const typename runtime::ControlLoop<M>::View&)> on_tick;  // every tick, after the checks
};

struct FaultRun {
  std::int64_t visible_slot = -1;
  std::int64_t safe_slot = -1;
  std::uint32_t fault_bits = 0;
  double max_ratio = 0.0;  // max |τ written| / limit
  runtime::ExitReason reason = runtime::ExitReason::kCompleted;
  std::vector<backdrive_lcm::lcmt_event> events;
  double safe_time_s = 0.0;
};

template <class M>
FaultRun run(const FaultSetup<M>& s, const std::string& tag) {
  const auto yaml = robot_file(s.file);
  const M model = robots::load_model<M>(yaml);
  runtime::RobotFile rf = runtime::load_robot_file(yaml);
  for (const auto& [key, value] : s.overrides) {
    const auto dot = key.find('.');
    rf.controller.set(key.substr(0, dot), key.substr(dot + 1), value);
  }
  for (const auto& f : s.faults) rf.sim.faults.push_back(f);
  rf.loop.clock = s.real_time ? runtime::ClockMode::kRealTime : runtime::ClockMode::kFast;
  rf.loop.duration_s = s.seconds;
  rf.loop.handle_signals = false;
  rf.loop.print_warnings = false;
  rf.loop.realtime.enable = false;
  auto params = hal::sim::make_sim_device_params(rf.sim, model);
  auto env = s.environment ? s.environment() : hal::sim::make_environment<M::kTaskDim>(rf.sim);
  Hooked<M> dev(std::make_unique<hal::sim::SimDevice<M>>(model, params, std::move(env)));
  if (s.hook) s.hook(dev);
  auto stages = runtime::make_stages(model, rf, s.law, dev.command_latency_ticks());
  std::unique_ptr<runtime::ScriptedTask<M::kDof, M::kTaskDim>> task;
  runtime::ControlLoop<M> loop(model, rf.loop);
  stages.attach(loop);
  if (s.reference) {
    Vector<M::kTaskDim> start = forward_kinematics(model, params.initial_state.position);
    task = std::make_unique<runtime::ScriptedTask<M::kDof, M::kTaskDim>>(
        [&, start](double t, Vector<M::kTaskDim>& x, Vector<M::kTaskDim>&) {
          x = start;
          s.reference(t, x);
        });
    loop.set_task(task.get());
  }
  FaultRun r;
  const auto limit = stages.safety->params().tau_limit;
  loop.set_observer([&](const typename runtime::ControlLoop<M>::View& v) {
    if (r.visible_slot < 0 && s.visible && s.visible(v)) r.visible_slot = v.timing.slot;
    if (r.safe_slot < 0 && v.output.safe_mode) {
      r.safe_slot = v.timing.slot;
      r.safe_time_s = v.clock.time_s;
    }
    for (int i = 0; i < M::kDof; ++i) r.max_ratio = std::max(r.max_ratio, std::abs(v.command.joint_torque[i]) / limit[i]);
    if (s.on_tick) s.on_tick(v);
  });
  if (s.loop_hook) s.loop_hook(loop);
  const auto log = std::filesystem::temp_directory_path() /
                   ("bd_faults_" + tag + "_" + std::to_string(::getpid()) + ".lcmlog");
  {
    telemetry::PublisherOptions po;
    po.publish_to_bus = false;
    po.log_path = log.string();
    telemetry::Publisher pub(po);
    pub.start();
    loop.set_telemetry(&pub.ring());
    r.reason = loop.run(dev, *stages.law).reason;
    pub.stop();
  }
  r.fault_bits = loop.statistics().fault_bits;
  r.events = backdrive::test::read_log(log).events;
  std::filesystem::remove(log);
  return r;
}

/// Safe mode on the visible tick, the bit logged with the safe_mode event at that tick's time, limits kept.
void expect_caught(const FaultRun& r, std::uint32_t bit) {
  ASSERT_GE(r.visible_slot, 0) << "the fault never became visible";
  EXPECT_EQ(r.safe_slot, r.visible_slot) << "safe mode must latch on the tick the fault is visible";
  EXPECT_NE(r.fault_bits & bit, 0U) << std::hex << r.fault_bits;
  if (r.safe_slot != r.visible_slot || (r.fault_bits & bit) == 0U) {
    char names[128];
    format_fault_names(r.fault_bits, names, sizeof names);
    ADD_FAILURE() << "faults seen: " << names << " (safe at slot " << r.safe_slot << ", visible at " << r.visible_slot << ")";
  }
  EXPECT_LE(r.max_ratio, 1.0 + 1e-12) << "a torque beyond the limit was written";
  bool logged = false;
  for (const auto& e : r.events) {
    if (e.type == backdrive::test::kEventSafeMode && (static_cast<std::uint32_t>(e.code) & bit) != 0U && std::abs(e.time_s - r.safe_time_s) < 1e-9) {
      logged = true;
    }
  }
  EXPECT_TRUE(logged) << "no BD_EVENT safe_mode carrying bit " << fault_name(bit) << " at t = " << r.safe_time_s;
}

std::unique_ptr<hal::sim::Environment<1>> moving_hand() {
  hal::sim::ScriptedHand<1>::Params p;
  p.use_sine = true;
  p.sine.center << 0.18;
  p.sine.amplitude << 0.02;
  p.sine.frequency_hz = 1.0;
  return std::make_unique<hal::sim::ScriptedHand<1>>(p);
}

FaultEvent fault(FaultKind kind, double t0, double t1 = 0.0, double value = 0.0) {
  FaultEvent f;
  f.kind = kind;
  f.t_start = t0;
  f.t_end = t1;
  f.value = value;
  return f;
}

using Vertical = robots::ScrewModule;
using View1 = runtime::ControlLoop<Vertical>::View;

/// The supervisor's thresholds as the robot file sets them (what the run uses).
template <class M>
controllers::SafetyParams<M::kDof, M::kTaskDim> file_safety(const char* file) {
  return controllers::SafetyParams<M::kDof, M::kTaskDim>::from_config(
      runtime::load_robot_file(robot_file(file)).controller, robots::load_model<M>(robot_file(file)));
}

}  // namespace

TEST(FaultsLoop, HealthyRunStaysOutOfSafeMode) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  const auto r = run(s, "healthy");
  EXPECT_EQ(r.safe_slot, -1);
  EXPECT_EQ(r.fault_bits, 0U);
  EXPECT_LE(r.max_ratio, 1.0);
  EXPECT_EQ(r.reason, runtime::ExitReason::kCompleted);
}

TEST(FaultsLoop, NaN) {
  FaultSetup<Vertical> s;
  s.law = "force-feedback";
  s.environment = moving_hand;
  s.faults = {fault(FaultKind::kForceNaN, 1.0)};
  s.visible = [](const View1& v) { return !v.measurement.force_sensor.allFinite(); };
  expect_caught(run(s, "nan"), kFaultNaN);
}

TEST(FaultsLoop, SensorRange) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  // The encoder reads a motor angle far beyond the joint range (a corrupted count).
  s.faults = {fault(FaultKind::kEncoderStuck, 1.0, 1.1, 400.0)};
  s.visible = [](const View1& v) { return v.measurement.joint_position[0] == 400.0; };
  expect_caught(run(s, "range"), kFaultSensorRange);
}

TEST(FaultsLoop, EncoderFrozen) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.faults = {fault(FaultKind::kEncoderDropout, 1.0, 1.5)};
  // Detection condition, recomputed here from the measurements and the file's
  // thresholds: the force moved by more than frozen_force_change_N since the
  // count last changed and frozen_ticks readings later the count is still the
  // same; or the count is frozen for frozen_ticks readings while the drive's
  // velocity estimate exceeds frozen_velocity.
  const auto sp = file_safety<Vertical>("vertical.yaml");
  const int n_frozen = sp.frozen_ticks;
  const double df = sp.frozen_force_change_N, dv = sp.frozen_velocity;
  auto same = std::make_shared<int>(0);
  auto q_prev = std::make_shared<double>(std::nan(""));
  auto f_start = std::make_shared<double>(0.0);
  auto forces = std::make_shared<std::vector<double>>();
  s.visible = [=](const View1& v) {
    const auto& m = v.measurement;
    if (m.joint_position[0] == *q_prev) {
      ++*same;
    } else {
      *same = 0;
      *f_start = m.force_sensor[0];
    }
    *q_prev = m.joint_position[0];
    forces->push_back(m.force_sensor[0]);
    const auto n = static_cast<int>(forces->size());
    const bool force_moved = n > n_frozen && std::abs((*forces)[static_cast<std::size_t>(n - 1 - n_frozen)] - *f_start) > df;
    return *same >= n_frozen && (force_moved || (m.has_joint_velocity && std::abs(m.joint_velocity[0]) > dv));
  };
  const auto r = run(s, "frozen");
  expect_caught(r, kFaultEncoderFrozen);
  EXPECT_LT(r.visible_slot, 1100);  // within 0.1 s of the dropout
}

TEST(FaultsLoop, ForceSaturated) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  const double clip = file_safety<Vertical>("vertical.yaml").ft_saturation_N;
  ASSERT_TRUE(std::isfinite(clip)) << "vertical.yaml sets no ft_saturation_N";
  s.faults = {fault(FaultKind::kForceSpike, 1.0, 1.02, clip + 100.0)};  // beyond the file's clip level
  s.visible = [=](const View1& v) { return std::abs(v.measurement.force_sensor[0]) >= clip; };
  expect_caught(run(s, "saturated"), kFaultForceSaturated);
}

TEST(FaultsLoop, TorqueLimit) {
  FaultSetup<Vertical> s;
  // A 5 cm reference step at 20 kN/m asks for 1000 N ≈ 3 N·m > 1.5 N·m.
  s.overrides = {{"simple.stiffness", "20000"}};
  s.reference = [](double t, Vector1& x) {
    if (t >= 1.0 - 1e-9) x[0] += 0.05;
  };
  s.visible = [](const View1& v) { return v.timing.slot >= 1000; };
  expect_caught(run(s, "torque"), kFaultTorqueLimit);
}

TEST(FaultsLoop, ForceLimit) {
  FaultSetup<Vertical> s;
  // 6 kN/m × 5 cm = 300 N: beyond force_limit_N (250 N) but within the torque limit (≈ 496 N).
  s.overrides = {{"simple.stiffness", "6000"}};
  s.reference = [](double t, Vector1& x) {
    if (t >= 1.0 - 1e-9) x[0] += 0.05;
  };
  s.visible = [](const View1& v) { return v.timing.slot >= 1000; };
  const auto r = run(s, "force");
  expect_caught(r, kFaultForceLimit);
  EXPECT_EQ(r.fault_bits & kFaultTorqueLimit, 0U);
}

TEST(FaultsLoop, VelocityLimit) {
  FaultSetup<Vertical> s;
  // A hand (through a soft hand-arm coupling, so the F/T sensor stays below its
  // 300 N clip) throws the handle up faster than vertical.yaml's 0.9 m/s.
  s.environment = [] {
    hal::sim::ScriptedHand<1>::Params hp;
    hp.stiffness = 3000.0;
    hp.damping = 150.0;
    hp.waypoints = {{0.0, Vector1(0.18)}, {1.0, Vector1(0.18)}, {1.1, Vector1(0.31)}};
    return std::make_unique<hal::sim::ScriptedHand<1>>(hp);
  };
  const double limit = file_safety<Vertical>("vertical.yaml").velocity_limit;
  s.visible = [=](const View1& v) { return std::abs(v.input.task.velocity[0]) > limit; };
  expect_caught(run(s, "velocity"), kFaultVelocityLimit);
}

// MIT-MANUS: the hand pushes the handle out of the 46 × 38 cm workspace box,
// against the supervisor's wall (manus.yaml's workspace_stiffness), deeper than
// workspace_fault_depth.
TEST(FaultsLoop, Workspace) {
  using Manus = robots::FiveBar;
  const Manus model = robots::load_model<Manus>(robot_file("manus.yaml"));
  const double right = model.workspace_max[0];
  const double depth = file_safety<Manus>("manus.yaml").workspace_fault_depth;
  FaultSetup<Manus> s;
  s.file = "manus.yaml";
  s.overrides = {{"simple.stiffness", "0"}};  // a law without a spring, so that only the wall resists
  s.environment = [right] {
    hal::sim::ScriptedHand<2>::Params hp;
    hp.waypoints = {{0.0, Vector2(0.0, 0.5792)}, {0.2, Vector2(0.0, 0.5792)}, {1.8, Vector2(right + 0.03, 0.5792)}};
    return std::make_unique<hal::sim::ScriptedHand<2>>(hp);
  };
  s.visible = [=](const runtime::ControlLoop<Manus>::View& v) { return v.input.task.position[0] > right + depth; };
  expect_caught(run(s, "workspace"), kFaultWorkspace);
}

// The device's lost exchanges (it repeats its sample): stale data, from the
// device timestamp.
TEST(FaultsLoop, StaleData) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.faults = {fault(FaultKind::kMissedTick, 1.0, 1.003 - 1e-6)};  // three exchanges lost
  auto prev = std::make_shared<std::int64_t>(-1);
  auto stale = std::make_shared<int>(0);
  s.visible = [=](const View1& v) {
    *stale = v.measurement.device_time_ns == *prev ? *stale + 1 : 0;
    *prev = v.measurement.device_time_ns;
    return *stale >= 3;
  };
  const auto r = run(s, "stale");
  expect_caught(r, kFaultStaleData);
}

TEST(FaultsLoop, TwoLostExchangesAreTolerated) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.faults = {fault(FaultKind::kMissedTick, 1.0, 1.002 - 1e-6)};
  auto prev = std::make_shared<std::int64_t>(-1);
  auto repeats = std::make_shared<int>(0);
  auto longest = std::make_shared<int>(0);
  s.visible = [=](const View1& v) {  // counts the repeated samples (never "visible": no fault expected)
    *repeats = v.measurement.device_time_ns == *prev ? *repeats + 1 : 0;
    *longest = std::max(*longest, *repeats);
    *prev = v.measurement.device_time_ns;
    return false;
  };
  const auto r = run(s, "two_lost");
  EXPECT_EQ(*longest, 2) << "the device did not repeat its sample exactly twice";
  EXPECT_EQ(r.safe_slot, -1);
}

// Missed slots of the schedule (the loop's, not the device's): a read that
// takes 12.5 periods on the real-time clock makes the loop skip the slots whose
// start passed; the next tick reports them to the supervisor (max_missed_ticks 10).
TEST(FaultsLoop, MissedTicks) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.real_time = true;
  s.seconds = 1.0;
  s.hook = [](Hooked<Vertical>& d) {
    d.slow_from = 300;
    d.slow_until = 301;
    d.slow_ns = 12'500'000;
  };
  s.visible = [](const View1& v) { return v.timing.skipped_slots >= 10; };
  const auto r = run(s, "missed");
  expect_caught(r, kFaultMissedTicks);
  EXPECT_EQ(r.fault_bits & (kFaultTorqueLimit | kFaultVelocityLimit | kFaultForceLimit), 0U)
      << "the catch-up produced a torque or velocity fault: " << std::hex << r.fault_bits;
}

TEST(FaultsLoop, Estop) {
  FaultSetup<Vertical> s;
  s.law = "nac";
  s.environment = moving_hand;
  s.faults = {fault(FaultKind::kEstop, 1.0, 1.5)};
  s.visible = [](const View1& v) { return v.measurement.estop_pressed; };
  const auto r = run(s, "estop");
  expect_caught(r, kFaultEstop);
  EXPECT_EQ(r.reason, runtime::ExitReason::kDeviceDeactivated);  // the e-stop chain deactivated the drives
}

TEST(FaultsLoop, Device) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.hook = [](Hooked<Vertical>& d) { d.error_at = 700; };
  s.visible = [](const View1& v) { return v.report.read_status != hal::Status::kOk; };
  const auto r = run(s, "device");
  expect_caught(r, kFaultDevice);
  EXPECT_EQ(r.reason, runtime::ExitReason::kDeviceError);
}

TEST(FaultsLoop, Overrun) {
  FaultSetup<Vertical> s;
  s.environment = moving_hand;
  s.real_time = true;
  s.seconds = 2.0;
  // From read 200 on every tick takes 1.3 periods: loop.max_consecutive_overruns (10) in a row.
  // A host stall (this VM stops a thread for 10-30 ms now and then) must not
  // stop the run first: the stall threshold is lifted for this test.
  s.overrides = {{"safety.max_missed_ticks", "1000"}};
  s.hook = [](Hooked<Vertical>& d) {
    d.slow_from = 200;
    d.slow_until = 1000000;
    d.slow_ns = 1'300'000;
  };
  s.visible = [](const View1& v) { return v.timing.consecutive_overruns >= v.timing.max_consecutive_overruns; };
  const auto r = run(s, "overrun");
  expect_caught(r, kFaultOverrun);
  EXPECT_EQ(r.reason, runtime::ExitReason::kOverruns);
}

// An operator's stop from the command channel (the loop's accepted-command
// ring, as backdrive-run --accept-commands fills it): safe mode on the tick
// that takes it, the damped stop, then the end of the run.
TEST(FaultsLoop, OperatorStop) {
  FaultSetup<Vertical> s;
  s.law = "nac";
  s.environment = moving_hand;
  telemetry::CommandRing accepted(16), rejected(16);
  s.loop_hook = [&](runtime::ControlLoop<Vertical>& loop) { loop.set_commands(&accepted, &rejected); };
  s.on_tick = [&](const View1& v) {
    if (v.timing.slot == 700) {
      telemetry::CommandRecord c;
      c.command = telemetry::Command::kStop;
      c.verdict = telemetry::CommandVerdict::kAccepted;
      c.sequence = 1;
      ASSERT_TRUE(accepted.try_push(c));
    }
  };
  s.visible = [](const View1& v) { return v.timing.operator_stop; };
  const auto r = run(s, "operator_stop");
  expect_caught(r, kFaultOperatorStop);
  EXPECT_EQ(r.visible_slot, 701);
  EXPECT_EQ(r.reason, runtime::ExitReason::kSafeMode);
}

// The joint-space law on MIT-MANUS asked to follow a reference out of the
// arm's reach raises kFaultIkFailed (it does not silently drop its stiffness).
TEST(FaultsLoop, IkFailed) {
  using Manus = robots::FiveBar;
  FaultSetup<Manus> s;
  s.file = "manus.yaml";
  s.law = "joint";
  s.environment = [] { return std::make_unique<hal::sim::FreeSpace<2>>(); };
  s.reference = [](double t, Vector2& x) {
    if (t >= 0.5 - 1e-9) x = Vector2(0.0, 2.0);  // 2 m from the motor axis
  };
  s.visible = [](const runtime::ControlLoop<Manus>::View& v) { return v.timing.slot >= 500; };
  expect_caught(run(s, "ik"), kFaultIkFailed);
}

// Every bit of the table has its test in this suite: a test named after the
// fault (FaultsLoop.ForceSaturated for force_saturated, ...; exact, so that
// one test cannot stand in for another's bit).
// docs/safety.md's fault table is what a device maker takes into a risk
// analysis: every bit of kFaultTable has its row there ("| bit | `name` | ...",
// six cells: raised when, ticks, action, test), and the row's test cell names
// this suite's test of that fault.
TEST(FaultsLoop, EveryBitOfTheTableHasItsRowInTheSafetyDoc) {
  std::ifstream in(std::string(BACKDRIVE_SOURCE_DIR) + "/docs/safety.md");
  ASSERT_TRUE(in) << "docs/safety.md";
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  for (std::size_t i = 0; i < kFaultTable.size(); ++i) {
    const auto& f = kFaultTable[i];
    int bit = 0;
    while ((f.bit >> bit) != 1U) ++bit;
    const std::string head = "| " + std::to_string(bit) + " | `" + f.name + "` |";
    const std::string* row = nullptr;
    for (const auto& l : lines) {
      if (l.rfind(head, 0) == 0) row = &l;
    }
    ASSERT_NE(row, nullptr) << "docs/safety.md has no row '" << head << " ...' for fault '" << f.name << "'";
    std::vector<std::string> cells;  // split on '|' not escaped as '\|'
    std::string cell;
    for (std::size_t k = 1; k < row->size(); ++k) {
      const char c = (*row)[k];
      if (c == '|' && (*row)[k - 1] != '\\') {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell.push_back(c);
      }
    }
    ASSERT_EQ(cells.size(), 6U) << "row of '" << f.name << "': bit, name, raised when, ticks, action, test";
    for (std::size_t c = 2; c < 6; ++c) {
      EXPECT_NE(cells[c].find_first_not_of(' '), std::string::npos) << "an empty cell in the row of '" << f.name << "'";
    }
    // The test cell starts with the suite's test for the bit, e.g. `StaleData`.
    std::string camel;
    bool up = true;
    for (const char* c = f.name; *c != '\0'; ++c) {
      if (*c == '_') {
        up = true;
        continue;
      }
      camel.push_back(up ? static_cast<char>(std::toupper(static_cast<unsigned char>(*c))) : *c);
      up = false;
    }
    if (camel == "Nan") camel = "NaN";
    EXPECT_NE(cells[5].find("`" + camel + "`"), std::string::npos)
        << "the test cell of '" << f.name << "' does not name FaultsLoop." << camel << ": " << cells[5];
  }
}

TEST(FaultsLoop, EveryBitOfTheTableHasItsTest) {
  auto squash = [](std::string v) {
    std::string out;
    for (char c : v) {
      if (c != '_') out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
    return out;
  };
  std::vector<std::string> names;
  const auto* unit = ::testing::UnitTest::GetInstance();
  for (int i = 0; i < unit->total_test_suite_count(); ++i) {
    const auto* suite = unit->GetTestSuite(i);
    if (std::string(suite->name()) != "FaultsLoop") continue;
    for (int j = 0; j < suite->total_test_count(); ++j) names.push_back(squash(suite->GetTestInfo(j)->name()));
  }
  for (const auto& f : kFaultTable) {
    bool found = false;
    for (const auto& n : names) found = found || n == squash(f.name);
    EXPECT_TRUE(found) << "no FaultsLoop test for fault '" << f.name << "'";
  }
}
