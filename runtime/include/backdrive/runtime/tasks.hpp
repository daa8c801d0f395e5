#pragma once
// The task stages of the tick (backdrive::TaskStage, include/backdrive/task_stage.hpp)
// and the `task:` section of a robot yaml:
//
//   task:
//     name: clock                 # clock | hold | excite
//     clock: {...}                # the clock task (include/backdrive/analysis/clock.hpp;
//                                 # its one definition, shared with the tables)
//     excite: {...}               # the excitation for identification (ExciteSpec below)
//
// hold:  x₀ = the handle's position at the first tick, ẋ₀ = 0.
// clock: (start → P1 when the handle starts away from P1), then
//        P1 → P2 → P1 → P3 → … → P1 → P(N+1) → P1 → P2 …, each move a
//        minimum-jerk path (000 eq. 8 corrected, 002 eq. 13) of move_time_s
//        followed by a dwell of dwell_time_s. A target change is reported with
//        its point number (P1 the centre), so the log's events and the tables
//        name the points the same way.
// excite: x₀ = the handle's start + a multisine on each task axis (ExciteTask
//        below), faded in and out, for identification from the log
//        (backdrive-sysid LOG --model ..., docs/identification.md).
//
// update() is noexcept and allocation-free: it runs in the real-time thread.

#include "backdrive/analysis/clock.hpp"
#include "backdrive/config/error.hpp"
#include "backdrive/task_stage.hpp"
#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace backdrive::runtime {

/// The `task: excite:` map: the excitation of the ExciteTask.
///
///   excite:
///     amplitude_m: [0.05, 0.05]   # per task axis (one number: every axis): the bound on |x₀ − start| [m];
///                                 # 0 holds that axis
///     frequency_hz: [0.2, 2.0]    # the band of the sines [Hz]
///     sines: 8                    # sines per axis (1..kMaxSines)
///     phases: schroeder           # schroeder | random (uniform, from `seed`)
///     seed: 1
///     fade_s: 2.0                 # raised-cosine fade-in at the start and fade-out before duration_s
///     duration_s: 60              # then the reference holds the start
///     max_velocity: 0.3           # bound on |ẋ₀| per axis [m/s]: the amplitude is lowered to meet it
struct ExciteSpec {
  static constexpr int kMaxAxes = 3;
  static constexpr int kMaxSines = 32;
  std::string file = "(defaults)";     // where it was read (for errors found when the task is built)
  std::vector<double> amplitude_m{0.05};
  double f_min_hz = 0.2;
  double f_max_hz = 2.0;
  int sines = 8;
  bool random_phases = false;
  std::uint64_t seed = 1;
  double fade_s = 2.0;
  double duration_s = 60.0;
  double max_velocity = 0.3;
  /// Throws ConfigError(file, "task.excite.KEY", ...).
  void validate() const;
};

struct TaskConfig {
  std::string file = "(defaults)";
  std::string name = "clock";  // clock | hold | excite
  analysis::ClockSpec clock{};
  ExciteSpec excite{};
  /// Throws ConfigError(file, "task.name", ...) for an unknown task, and the
  /// excite map's errors when the task is excite.
  void validate() const;
};

std::vector<std::string> task_names();

/// The `task:` section of `yaml_file` (absent: defaults). Throws ConfigError.
TaskConfig load_task_config(const std::filesystem::path& yaml_file);

/// x₀ = the handle's start position.
template <int Dof, int TaskDim>
class HoldTask final : public TaskStage<Dof, TaskDim> {
 public:
  using typename TaskStage<Dof, TaskDim>::Input;
  void reset(const Input& first) noexcept override {
    hold_ = first.task.position.allFinite() ? first.task.position : Vector<TaskDim>::Zero();
    announced_ = false;
  }
  void update(const Input&, TaskReference<TaskDim>& ref) noexcept override {
    ref.x = hold_;
    ref.xd.setZero();
    ref.target = hold_;
    ref.target_point = 1;
    ref.target_changed = !announced_;
    announced_ = true;
  }
  const char* name() const noexcept override { return "hold"; }
  const Vector<TaskDim>& position() const noexcept { return hold_; }

 private:
  Vector<TaskDim> hold_ = Vector<TaskDim>::Zero();
  bool announced_ = false;
};

/// A reference from a function of time, f(t, x₀, ẋ₀) (ẋ₀ starts at zero): the
/// task stage of experiments and tests that script the reference (a hold, a
/// step). The function runs in the real-time thread: it must not allocate,
/// lock or throw (a capture-by-value lambda does none of these).
template <int Dof, int TaskDim>
class ScriptedTask final : public TaskStage<Dof, TaskDim> {
 public:
  using typename TaskStage<Dof, TaskDim>::Input;
  using Fn = std::function<void(double t, Vector<TaskDim>& x, Vector<TaskDim>& xd)>;
  explicit ScriptedTask(Fn f) : f_(std::move(f)) {
    if (!f_) throw std::invalid_argument("runtime::ScriptedTask: no reference function");
  }
  void reset(const Input&) noexcept override {}
  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    ref.xd.setZero();
    f_(in.time_s, ref.x, ref.xd);
    ref.target = ref.x;
  }
  const char* name() const noexcept override { return "scripted"; }

 private:
  Fn f_;
};

template <int Dof, int TaskDim>
class ClockTask final : public TaskStage<Dof, TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  using typename TaskStage<Dof, TaskDim>::Input;

  explicit ClockTask(const analysis::ClockSpec& spec) noexcept : spec_(spec) {}

  /// The centre: the spec's where it gives one (its first entries), the handle's start elsewhere.
  /// A handle that starts away from the centre (by more than kApproachTolerance_m)
  /// is first brought to P1 by a minimum-jerk move and a dwell, so the
  /// reference never steps.
  void reset(const Input& first) noexcept override {
    start_ = first.task.position.allFinite() ? first.task.position : VecX::Zero();
    centre_ = start_;
    for (int i = 0; i < TaskDim && i < spec_.centre_size; ++i) centre_[i] = spec_.centre[i];
    approach_ = (start_ - centre_).norm() > kApproachTolerance_m;
    segment_ = kNoSegment;
    t0_ = first.time_s;
  }

  static constexpr double kApproachTolerance_m = 1e-3;

  /// Point `index` (0: P1, the centre; 1..N: P2..).
  VecX point(int index) const noexcept { return analysis::clock_point<TaskDim>(spec_, centre_, index); }
  const VecX& centre() const noexcept { return centre_; }

  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    const double cycle = spec_.move_time_s + spec_.dwell_time_s;
    double t = in.time_s - t0_;
    ref.target_changed = false;
    if (approach_ && t < cycle) {  // the start → P1 move
      if (segment_ != kApproachSegment) {
        segment_ = kApproachSegment;
        move_ = MinJerkTrajectory<TaskDim>(start_, centre_, 0.0, spec_.move_time_s);
        ref.target_changed = true;
      }
      const MinJerkSample<TaskDim> s = move_.sample(t);
      ref.x = s.position;
      ref.xd = s.velocity;
      ref.target_point = 1;
      ref.target = centre_;
      return;
    }
    if (approach_) t -= cycle;
    const auto seg = static_cast<std::int64_t>(std::floor(std::max(0.0, t) / cycle));
    // Even segments go out to target (seg/2 mod N) + 1, odd ones come back to the centre.
    const int out_index = static_cast<int>((seg / 2) % spec_.targets) + 1;
    const int to_index = seg % 2 == 0 ? out_index : 0;
    const int from_index = seg % 2 == 0 ? 0 : out_index;
    if (seg != segment_) {
      segment_ = seg;
      move_ = MinJerkTrajectory<TaskDim>(point(from_index), point(to_index), static_cast<double>(seg) * cycle,
                                         spec_.move_time_s);
      ref.target_changed = true;
    }
    const MinJerkSample<TaskDim> s = move_.sample(t);
    ref.x = s.position;
    ref.xd = s.velocity;
    ref.target_point = to_index + 1;
    ref.target = move_.goal();
  }
  const char* name() const noexcept override { return "clock"; }
  const analysis::ClockSpec& spec() const noexcept { return spec_; }

 private:
  static constexpr std::int64_t kNoSegment = -1;
  static constexpr std::int64_t kApproachSegment = -2;
  analysis::ClockSpec spec_;
  VecX start_ = VecX::Zero();
  VecX centre_ = VecX::Zero();
  bool approach_ = false;
  std::int64_t segment_ = kNoSegment;
  double t0_ = 0.0;
  MinJerkTrajectory<TaskDim> move_{};
};

/// The excitation for identification (`task: excite:`, ExciteSpec): on each task
/// axis a a multisine about the handle's start,
///
///   x₀,a(t) = start_a + g_a·w(t)·s_a(t),   s_a(t) = Σ_k sin(2π f_a,k t + φ_a,k),   t from the first tick,
///
/// - frequencies: sines·TaskDim points on a linear grid over [f_min, f_max],
///   dealt to the axes in turn (axis a gets grid points a, a + TaskDim, ...):
///   no two axes share a frequency, so their motions are uncorrelated over
///   the run and a fit can tell the axes' parameters apart;
/// - phases: Schroeder's, φ_k = −π k(k−1)/N for k = 1..N (a low crest
///   factor: a large motion for the amplitude bound), or uniform in [0, 2π)
///   from the seed;
/// - w(t): ½(1 − cos(π t/fade_s)) up to fade_s, 1, and the mirror image over
///   the last fade_s before duration_s (the reference starts and ends at the
///   start position with zero velocity: it never steps);
/// - g_a: the largest gain with |g_a·w·s_a| ≤ amplitude_a and
///   |d/dt (g_a·w·s_a)| ≤ max_velocity over the whole run, found at
///   construction on a 1 ms grid with a 1 % margin (amplitude() tells the
///   bound on |x₀ − start| that results).
/// After duration_s the reference holds the start. The target is the start
/// (P1), announced once: a simulated patient holds the handle there while the
/// law moves it. update() is noexcept and allocation-free (fixed arrays).
template <int Dof, int TaskDim>
class ExciteTask final : public TaskStage<Dof, TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  using typename TaskStage<Dof, TaskDim>::Input;
  static_assert(TaskDim <= ExciteSpec::kMaxAxes, "ExciteTask: at most kMaxAxes task axes");

  /// Throws ConfigError(spec.file, "task.excite...") when the spec does not fit a TaskDim-axis handle.
  explicit ExciteTask(const ExciteSpec& spec) : spec_(spec) {
    spec_.validate();
    const auto n_amp = spec_.amplitude_m.size();
    if (n_amp != 1 && n_amp != static_cast<std::size_t>(TaskDim)) {
      throw ConfigError(spec_.file, "task.excite.amplitude_m",
                        "expected 1 or " + std::to_string(TaskDim) + " numbers (one per task axis), got " +
                            std::to_string(n_amp));
    }
    const int n = spec_.sines;
    const int grid = n * TaskDim;
    std::uint64_t state = spec_.seed;
    for (int a = 0; a < TaskDim; ++a) {
      bound_[static_cast<std::size_t>(a)] = spec_.amplitude_m[n_amp == 1 ? 0 : static_cast<std::size_t>(a)];
      for (int k = 0; k < n; ++k) {
        const int j = a + k * TaskDim;  // grid point
        const double f = grid > 1 ? spec_.f_min_hz + (spec_.f_max_hz - spec_.f_min_hz) * j / (grid - 1)
                                  : spec_.f_min_hz;
        omega_[idx(a, k)] = 2.0 * std::numbers::pi * f;
        const double kk = k + 1.0;
        phase_[idx(a, k)] = spec_.random_phases ? 2.0 * std::numbers::pi * uniform(state)
                                                : -std::numbers::pi * kk * (kk - 1.0) / n;
      }
    }
    // The gains: the peaks of w·s_a and of its derivative over the run, on a 1 ms grid.
    std::array<double, ExciteSpec::kMaxAxes> peak_x{}, peak_v{};
    const auto steps = static_cast<long>(std::ceil(spec_.duration_s / kGridStep_s));
    for (long i = 0; i <= steps; ++i) {
      const double t = std::min(static_cast<double>(i) * kGridStep_s, spec_.duration_s);
      double w = 0.0, wd = 0.0;
      window(t, w, wd);
      for (int a = 0; a < TaskDim; ++a) {
        double s = 0.0, sd = 0.0;
        sum(a, t, s, sd);
        const auto au = static_cast<std::size_t>(a);
        peak_x[au] = std::max(peak_x[au], std::abs(w * s));
        peak_v[au] = std::max(peak_v[au], std::abs(wd * s + w * sd));
      }
    }
    for (int a = 0; a < TaskDim; ++a) {
      const auto au = static_cast<std::size_t>(a);
      double g = 0.0;
      if (bound_[au] > 0.0 && peak_x[au] > 0.0) {
        g = bound_[au] / (kMargin * peak_x[au]);
        if (peak_v[au] > 0.0) g = std::min(g, spec_.max_velocity / (kMargin * peak_v[au]));
      }
      gain_[au] = g;
      amplitude_[a] = g * peak_x[au];
      peak_velocity_[a] = g * peak_v[au];
    }
  }

  void reset(const Input& first) noexcept override {
    start_ = first.task.position.allFinite() ? first.task.position : VecX::Zero();
    t0_ = first.time_s;
    announced_ = false;
  }

  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    const double t = in.time_s - t0_;
    ref.x = start_;
    ref.xd.setZero();
    ref.target = start_;
    ref.target_point = 1;
    ref.target_changed = !announced_;
    announced_ = true;
    if (!(t > 0.0) || !(t < spec_.duration_s)) return;
    double w = 0.0, wd = 0.0;
    window(t, w, wd);
    for (int a = 0; a < TaskDim; ++a) {
      const double g = gain_[static_cast<std::size_t>(a)];
      if (g == 0.0) continue;
      double s = 0.0, sd = 0.0;
      sum(a, t, s, sd);
      ref.x[a] += g * w * s;
      ref.xd[a] = g * (wd * s + w * sd);
    }
  }
  const char* name() const noexcept override { return "excite"; }

  /// The bound on |x₀ − start| per axis that the gains give [m] (at most the spec's amplitude).
  const VecX& amplitude() const noexcept { return amplitude_; }
  /// The largest |ẋ₀| per axis over the run [m/s] (at most max_velocity).
  const VecX& peak_velocity() const noexcept { return peak_velocity_; }
  /// Sine k (0-based) of axis a: its frequency [Hz].
  double frequency_hz(int axis, int k) const noexcept { return omega_[idx(axis, k)] / (2.0 * std::numbers::pi); }
  const ExciteSpec& spec() const noexcept { return spec_; }

 private:
  static constexpr double kGridStep_s = 1e-3;
  static constexpr double kMargin = 1.01;
  static constexpr std::size_t kSlots = static_cast<std::size_t>(ExciteSpec::kMaxAxes * ExciteSpec::kMaxSines);

  static std::size_t idx(int axis, int k) noexcept {
    return static_cast<std::size_t>(axis * ExciteSpec::kMaxSines + k);
  }
  // A uniform number in [0, 1) from splitmix64 (the same numbers on every platform).
  static double uniform(std::uint64_t& state) noexcept {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  void window(double t, double& w, double& wd) const noexcept {
    const double fade = spec_.fade_s;
    const double end = spec_.duration_s;
    w = 1.0;
    wd = 0.0;
    if (fade <= 0.0) return;
    const double u = std::min(t, end - t);  // time from the nearer end
    if (u >= fade) return;
    if (u <= 0.0) {
      w = 0.0;
      return;
    }
    const double c = std::numbers::pi / fade;
    w = 0.5 * (1.0 - std::cos(c * u));
    wd = 0.5 * c * std::sin(c * u) * (t <= end - t ? 1.0 : -1.0);
  }
  void sum(int a, double t, double& s, double& sd) const noexcept {
    s = 0.0;
    sd = 0.0;
    for (int k = 0; k < spec_.sines; ++k) {
      const double om = omega_[idx(a, k)];
      const double arg = om * t + phase_[idx(a, k)];
      s += std::sin(arg);
      sd += om * std::cos(arg);
    }
  }

  ExciteSpec spec_;
  std::array<double, kSlots> omega_{};
  std::array<double, kSlots> phase_{};
  std::array<double, ExciteSpec::kMaxAxes> bound_{};
  std::array<double, ExciteSpec::kMaxAxes> gain_{};
  VecX amplitude_ = VecX::Zero();
  VecX peak_velocity_ = VecX::Zero();
  VecX start_ = VecX::Zero();
  double t0_ = 0.0;
  bool announced_ = false;
};

/// The task stage `cfg.name` names.
template <int Dof, int TaskDim>
std::unique_ptr<TaskStage<Dof, TaskDim>> make_task(const TaskConfig& cfg) {
  cfg.validate();
  if (cfg.name == "hold") return std::make_unique<HoldTask<Dof, TaskDim>>();
  if (cfg.name == "excite") return std::make_unique<ExciteTask<Dof, TaskDim>>(cfg.excite);
  return std::make_unique<ClockTask<Dof, TaskDim>>(cfg.clock);
}

}  // namespace backdrive::runtime
