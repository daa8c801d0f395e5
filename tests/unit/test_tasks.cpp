// The task stages of runtime/tasks.hpp: the clock task's sequence and point
// numbers, its approach to P1 from a handle that starts elsewhere (the
// reference never steps), the hold task, the scripted task's refusal of
// an empty function, and the excitation (its bounds, fades and axes'
// frequencies, its yaml map and errors, no allocation in update()).
#include "backdrive/runtime/tasks.hpp"

#include "backdrive/config/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "alloc_counter.hpp"

namespace backdrive {
namespace {

using Input = ControlInput<2, 2>;

analysis::ClockSpec manus_clock() {
  analysis::ClockSpec c;
  c.centre = Vector3(0.0, 0.5792, 0.0);
  c.centre_size = 2;
  c.radius = 0.14;
  c.targets = 8;
  c.move_time_s = 1.5;
  c.dwell_time_s = 1.0;
  return c;
}

struct Step {
  double t;
  TaskReference<2> ref;
};

std::vector<Step> run(runtime::ClockTask<2, 2>& task, const Vector2& start, double seconds) {
  Input in;
  in.task.position = start;
  in.time_s = 0.0;
  task.reset(in);
  std::vector<Step> out;
  for (int k = 0; k * 0.001 < seconds; ++k) {
    in.time_s = k * 0.001;
    TaskReference<2> ref;
    task.update(in, ref);
    out.push_back({in.time_s, ref});
  }
  return out;
}

TEST(ClockTask, FromP1ItGoesToP2ThenBackAndOnClockwise) {
  runtime::ClockTask<2, 2> task(manus_clock());
  const auto steps = run(task, Vector2(0.0, 0.5792), 10.0);
  std::vector<int> announced;
  for (const auto& s : steps) {
    if (s.ref.target_changed) announced.push_back(s.ref.target_point);
  }
  EXPECT_EQ(announced, (std::vector<int>{2, 1, 3, 1}));
  EXPECT_NEAR(steps.front().ref.x.y(), 0.5792, 1e-12);  // no step at the start
  // At the end of the first move the reference is P2, 0.14 m towards the motor axis.
  EXPECT_NEAR(steps[1600].ref.x.y(), 0.5792 - 0.14, 1e-9);
  EXPECT_NEAR(steps[1600].ref.x.x(), 0.0, 1e-9);
}

TEST(ClockTask, AHandleAwayFromP1IsBroughtThereWithoutAStep) {
  runtime::ClockTask<2, 2> task(manus_clock());
  const Vector2 start(0.05, 0.62);
  const auto steps = run(task, start, 6.0);
  EXPECT_NEAR((steps.front().ref.x - start).norm(), 0.0, 1e-12) << "the reference starts at the handle";
  double largest_step = 0.0;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    largest_step = std::max(largest_step, (steps[i].ref.x - steps[i - 1].ref.x).norm());
  }
  // A 1.5 s minimum-jerk move of 0.14 m peaks at 1.875·0.14/1.5 m/s: 0.18 mm per tick.
  EXPECT_LT(largest_step, 2.0e-4);
  std::vector<int> announced;
  for (const auto& s : steps) {
    if (s.ref.target_changed) announced.push_back(s.ref.target_point);
  }
  EXPECT_EQ(announced, (std::vector<int>{1, 2, 1}));
  EXPECT_NEAR((steps[2400].ref.x - Vector2(0.0, 0.5792)).norm(), 0.0, 1e-9) << "at P1 after the approach";
}

TEST(HoldTask, HoldsTheStartPosition) {
  runtime::HoldTask<2, 2> task;
  Input in;
  in.task.position = Vector2(0.1, 0.5);
  task.reset(in);
  in.task.position = Vector2(0.2, 0.6);
  TaskReference<2> ref;
  task.update(in, ref);
  EXPECT_EQ(ref.x, Vector2(0.1, 0.5));
  EXPECT_EQ(ref.target_point, 1);
}

TEST(ScriptedTask, RefusesAnEmptyFunction) {
  EXPECT_THROW((runtime::ScriptedTask<2, 2>(nullptr)), std::invalid_argument);
}

// --- excite

runtime::ExciteSpec manus_excite() {
  runtime::ExciteSpec e;
  e.amplitude_m = {0.06, 0.04};
  e.f_min_hz = 0.2;
  e.f_max_hz = 1.5;
  e.sines = 8;
  e.fade_s = 2.0;
  e.duration_s = 20.0;
  e.max_velocity = 0.5;
  return e;
}

std::vector<Step> run_task(TaskStage<2, 2>& task, const Vector2& start, double seconds, double t0 = 0.0) {
  Input in;
  in.task.position = start;
  in.time_s = t0;
  task.reset(in);
  std::vector<Step> out;
  for (int k = 0; k * 0.001 <= seconds; ++k) {
    in.time_s = t0 + k * 0.001;
    TaskReference<2> ref;
    task.update(in, ref);
    out.push_back({in.time_s - t0, ref});
  }
  return out;
}

TEST(ExciteTask, StaysWithinItsAmplitudeAndVelocityBoundsAndStartsAndEndsAtRest) {
  const Vector2 start(0.01, 0.5792);
  const runtime::ExciteSpec spec = manus_excite();
  runtime::ExciteTask<2, 2> task(spec);
  const auto steps = run_task(task, start, 21.0, 3.0);  // the first tick at t = 3 s: time counts from it
  Vector2 largest = Vector2::Zero(), fastest = Vector2::Zero();
  for (const auto& s : steps) {
    largest = largest.cwiseMax((s.ref.x - start).cwiseAbs());
    fastest = fastest.cwiseMax(s.ref.xd.cwiseAbs());
  }
  for (int a = 0; a < 2; ++a) {
    const double bound = spec.amplitude_m[static_cast<std::size_t>(a)];
    EXPECT_LE(largest[a], bound + 1e-12) << "axis " << a;
    EXPECT_LE(fastest[a], spec.max_velocity + 1e-12) << "axis " << a;
    EXPECT_LE(largest[a], task.amplitude()[a] + 1e-12);
    EXPECT_LE(fastest[a], task.peak_velocity()[a] + 1e-9);
    // One of the two bounds is met within the gain's 1 % margin: the excitation uses what it may.
    EXPECT_GT(std::max(largest[a] / bound, fastest[a] / spec.max_velocity), 0.97) << "axis " << a;
  }
  EXPECT_GT(largest.minCoeff(), 0.02) << "it moves";
  EXPECT_NEAR((steps.front().ref.x - start).norm(), 0.0, 1e-12);
  EXPECT_NEAR(steps.front().ref.xd.norm(), 0.0, 1e-12);
  EXPECT_NEAR((steps.back().ref.x - start).norm(), 0.0, 1e-12) << "after duration_s it holds the start";
  EXPECT_NEAR(steps.back().ref.xd.norm(), 0.0, 1e-12);
  // Faded in: 0.1 s after the start the window is ½(1 − cos(π·0.1/2)) = 0.6 % of its full height.
  EXPECT_LT((steps[100].ref.x - start).cwiseQuotient(task.amplitude()).cwiseAbs().maxCoeff(), 0.01);
}

TEST(ExciteTask, VelocityIsTheDerivativeOfThePositionAndNeverSteps) {
  const Vector2 start(0.0, 0.5792);
  runtime::ExciteTask<2, 2> task(manus_excite());
  const auto steps = run_task(task, start, 20.0);
  double worst = 0.0, largest_step = 0.0;
  for (std::size_t i = 1; i + 1 < steps.size(); ++i) {
    const Vector2 numeric = (steps[i + 1].ref.x - steps[i - 1].ref.x) / 0.002;
    worst = std::max(worst, (numeric - steps[i].ref.xd).norm());
    largest_step = std::max(largest_step, (steps[i].ref.x - steps[i - 1].ref.x).norm());
  }
  EXPECT_LT(worst, 1e-3) << "m/s: the central difference of x agrees with xd";
  EXPECT_LT(largest_step, 0.5 * std::sqrt(2.0) * 1e-3 + 1e-9) << "at most max_velocity per axis and ms";
}

TEST(ExciteTask, AxesGetDistinctFrequenciesInTheBandAndTheTargetIsTheStartOnce) {
  runtime::ExciteTask<2, 2> task(manus_excite());
  std::set<double> all;
  for (int a = 0; a < 2; ++a) {
    for (int k = 0; k < 8; ++k) {
      const double f = task.frequency_hz(a, k);
      EXPECT_GE(f, 0.2 - 1e-12);
      EXPECT_LE(f, 1.5 + 1e-12);
      all.insert(f);
    }
  }
  EXPECT_EQ(all.size(), 16U) << "no frequency shared between the axes";
  // Between the fades of a 60 s run the axes' motions are nearly uncorrelated.
  auto spec = manus_excite();
  spec.duration_s = 60.0;
  runtime::ExciteTask<2, 2> long_task(spec);
  const auto steps = run_task(long_task, Vector2::Zero(), 60.0);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  int announced = 0;
  for (const auto& s : steps) {
    if (s.ref.target_changed) {
      ++announced;
      EXPECT_EQ(s.ref.target_point, 1);
      EXPECT_NEAR(s.ref.target.norm(), 0.0, 1e-12);
    }
    if (s.t < 2.0 || s.t > 58.0) continue;
    sxy += s.ref.xd.x() * s.ref.xd.y();
    sxx += s.ref.xd.x() * s.ref.xd.x();
    syy += s.ref.xd.y() * s.ref.xd.y();
  }
  EXPECT_EQ(announced, 1);
  EXPECT_LT(std::abs(sxy) / std::sqrt(sxx * syy), 0.1);
}

TEST(ExciteTask, DeterministicAndRandomPhasesDependOnTheSeed) {
  auto spec = manus_excite();
  runtime::ExciteTask<2, 2> schroeder(spec);
  runtime::ExciteTask<2, 2> again(spec);
  spec.random_phases = true;
  spec.seed = 7;
  runtime::ExciteTask<2, 2> random7(spec);
  runtime::ExciteTask<2, 2> random7_again(spec);
  spec.seed = 8;
  runtime::ExciteTask<2, 2> random8(spec);
  const auto a = run_task(schroeder, Vector2::Zero(), 10.0);
  const auto b = run_task(again, Vector2::Zero(), 10.0);
  const auto c = run_task(random7, Vector2::Zero(), 10.0);
  const auto c2 = run_task(random7_again, Vector2::Zero(), 10.0);
  const auto d = run_task(random8, Vector2::Zero(), 10.0);
  double ab = 0.0, ac = 0.0, cc = 0.0, cd = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab = std::max(ab, (a[i].ref.x - b[i].ref.x).norm());
    ac = std::max(ac, (a[i].ref.x - c[i].ref.x).norm());
    cc = std::max(cc, (c[i].ref.x - c2[i].ref.x).norm());
    cd = std::max(cd, (c[i].ref.x - d[i].ref.x).norm());
  }
  EXPECT_EQ(ab, 0.0);
  EXPECT_EQ(cc, 0.0);
  EXPECT_GT(ac, 1e-3);
  EXPECT_GT(cd, 1e-3);
}

TEST(ExciteTask, ASpecThatDoesNotFitIsRefusedWithFileAndElement) {
  auto spec = manus_excite();
  spec.file = "robots/x.yaml";
  spec.amplitude_m = {0.05, 0.05, 0.05};
  try {
    runtime::ExciteTask<2, 2> task(spec);
    FAIL() << "three amplitudes for a two-axis handle were accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "robots/x.yaml");
    EXPECT_EQ(e.element(), "task.excite.amplitude_m");
  }
  spec.amplitude_m = {0.05};
  spec.fade_s = 15.0;  // more than half of the 20 s
  try {
    runtime::ExciteTask<2, 2> task(spec);
    FAIL() << "a fade longer than half the run was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.element(), "task.excite.fade_s");
  }
}

class ExciteYaml : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& text) {
    const auto p = std::filesystem::temp_directory_path() /
                   ("backdrive_excite_" + std::to_string(files_.size()) + "_" +
                    std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".yaml");
    std::ofstream(p) << text;
    files_.push_back(p);
    return p;
  }
  void TearDown() override {
    for (const auto& p : files_) std::filesystem::remove(p);
  }
  std::vector<std::filesystem::path> files_;
};

TEST_F(ExciteYaml, TheMapIsReadAndTheTaskBuiltFromIt) {
  const auto p = write(
      "task:\n  name: excite\n  excite:\n    amplitude_m: [0.03, 0.02]\n    frequency_hz: [0.5, 2.5]\n"
      "    sines: 5\n    phases: random\n    seed: 3\n    fade_s: 1.0\n    duration_s: 12\n    max_velocity: 0.4\n");
  const runtime::TaskConfig cfg = runtime::load_task_config(p);
  EXPECT_EQ(cfg.name, "excite");
  EXPECT_EQ(cfg.excite.amplitude_m, (std::vector<double>{0.03, 0.02}));
  EXPECT_DOUBLE_EQ(cfg.excite.f_min_hz, 0.5);
  EXPECT_DOUBLE_EQ(cfg.excite.f_max_hz, 2.5);
  EXPECT_EQ(cfg.excite.sines, 5);
  EXPECT_TRUE(cfg.excite.random_phases);
  EXPECT_EQ(cfg.excite.seed, 3U);
  EXPECT_DOUBLE_EQ(cfg.excite.fade_s, 1.0);
  EXPECT_DOUBLE_EQ(cfg.excite.duration_s, 12.0);
  EXPECT_DOUBLE_EQ(cfg.excite.max_velocity, 0.4);
  EXPECT_EQ(cfg.excite.file, p.string());
  auto task = runtime::make_task<2, 2>(cfg);
  EXPECT_STREQ(task->name(), "excite");
  EXPECT_THROW((runtime::make_task<3, 3>(cfg)), ConfigError) << "two amplitudes for three axes";
  const auto one = runtime::make_task<1, 1>(
      runtime::load_task_config(write("task:\n  name: excite\n  excite:\n    amplitude_m: 0.05\n")));
  EXPECT_STREQ(one->name(), "excite");
}

TEST_F(ExciteYaml, BadEntriesAreRefusedWithFileAndElement) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"task:\n  excite:\n    amplitude: [0.05]\n", "task.excite.amplitude"},
      {"task:\n  excite:\n    amplitude_m: [2.0]\n", "task.excite.amplitude_m"},
      {"task:\n  excite:\n    frequency_hz: [3.0, 1.0]\n", "task.excite.frequency_hz"},
      {"task:\n  excite:\n    sines: 0\n", "task.excite.sines"},
      {"task:\n  excite:\n    phases: chirp\n", "task.excite.phases"},
      {"task:\n  excite:\n    duration_s: 10\n    fade_s: 6\n", "task.excite.fade_s"},
      {"task:\n  excite:\n    max_velocity: 0\n", "task.excite.max_velocity"},
  };
  for (const auto& [text, element] : cases) {
    const auto p = write(text);
    try {
      (void)runtime::load_task_config(p);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), p.string()) << text;
      EXPECT_EQ(e.element().rfind(element, 0), 0U) << text << e.what();  // the element, or an entry of it
    }
  }
}

TEST(ExciteTask, UpdateAllocatesNothing) {
  runtime::ExciteTask<2, 2> task(manus_excite());
  Input in;
  in.task.position = Vector2(0.0, 0.5792);
  task.reset(in);
  TaskReference<2> ref;
  namespace alloc = backdrive::test::alloc;
  alloc::this_thread = true;
  const long before = alloc::count.load();
  double sum = 0.0;
  for (int k = 0; k < 20000; ++k) {
    in.time_s = k * 0.001;
    task.update(in, ref);
    sum += ref.x.x();
  }
  const long during = alloc::count.load() - before;
  alloc::this_thread = false;
  EXPECT_EQ(during, 0) << "allocations in 20,000 updates";
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace backdrive
