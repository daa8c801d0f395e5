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
#include "backdrive/analysis/progressive.hpp"
#include "backdrive/config/error.hpp"
#include "backdrive/task_stage.hpp"
#include "backdrive/telemetry/spsc_ring.hpp"
#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/types.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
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

/// The `task: therapy:` map: a therapy session of the clock game under the
/// progressive algorithm (TherapyTask below; docs/therapy.md).
///
///   therapy:
///     games: 20                 # games (circuits of 2·targets moves) in a session
///     move_time_s: 3.75         # t_m of a first session (a patient record's own value wins)
///     aim_stiffness: 215        # k of a first session [N/m] (likewise)
///     progressive: {t_min_s: 1, t_max_s: 5, k_min: 50, k_max: 400}   # analysis::ProgressiveParams
///     law: channel              # the law a session runs under unless --controller says otherwise
struct TherapySpec {
  static constexpr int kMaxGames = 200;
  std::string file = "(defaults)";
  std::string law = "channel";
  int games = 20;
  double move_time_s = 3.75;
  double aim_stiffness = 215.0;
  analysis::ProgressiveParams progressive{};
  /// Throws ConfigError(file, "task.therapy.KEY", ...).
  void validate() const;
};

struct TaskConfig {
  std::string file = "(defaults)";
  std::string name = "clock";  // clock | hold | excite | therapy
  analysis::ClockSpec clock{};
  ExciteSpec excite{};
  TherapySpec therapy{};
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

/// One move of the clock game as the ClockTask runs it.
template <int TaskDim>
struct ClockMove {
  enum class Phase : std::int8_t {
    kWaiting,   // presented; the reference waits at `from` for the patient to initiate
    kMoving,    // the reference (the back wall) moves on its minimum-jerk profile
    kHolding,   // the reference has arrived; waiting (reach_timeout_s) for the hand to reach
    kResting,   // the rest (dwell_time_s) before the next move
  };
  Phase phase = Phase::kWaiting;
  bool counts = false;        // part of a game (false for the approach start → P1)
  std::int64_t number = -1;   // moves of the games so far (0-based); -1 the approach
  int game = 0;               // 1-based game (circuit of 2·targets moves) it belongs to
  int move_in_game = 0;       // 1 .. 2·targets
  int from_index = 0;         // clock point indices (0: P1)
  int to_index = 0;
  Vector<TaskDim> from = Vector<TaskDim>::Zero();
  Vector<TaskDim> to = Vector<TaskDim>::Zero();
  double move_time_s = 0.0;   // t_m of this move
  double presented_s = 0.0;   // task time it was presented [s]
  double wall_start_s = 0.0;  // task time the reference started [s]
  double rest_start_s = 0.0;  // task time the rest began [s]
  bool initiated = false;     // the patient initiated it (speed above the threshold)
  bool reached = false;       // the hand came within hit_radius_m of `to`
  bool timed_out = false;     // initiation or reach timed out
  double reach_s = 0.0;       // time of the reach, from wall_start_s [s]
};

/// The clock task (000 section III, 004 Fig. 5): a centre P1 and `targets`
/// points on a circle; one game is 2·targets moves, P1 → P2 → P1 → P3 … → P1.
/// Each move:
///   presented (event move_start, the target announced) → the reference waits at
///   the start until the hand's speed along the target axis exceeds
///   initiation_speed_fraction·1.875·l_m/t_m (event initiation) or
///   initiation_timeout_s passes (event timeout) → the reference runs the
///   minimum-jerk profile l_m(10τ³ − 15τ⁴ + 6τ⁵) over t_m (000 eq. 8, corrected)
///   → it holds the target, up to reach_timeout_s for the hand to come within
///   hit_radius_m (event reach, or timeout) → the rest of dwell_time_s.
/// With initiation_speed_fraction = 0 and reach_timeout_s = 0 (the defaults)
/// the clock is time-driven: each move takes t_m + dwell_time_s exactly.
/// The move is handed to the law (TaskReference::move): the back-wall channel
/// builds its slot frame from it and renders the reference as the wall.
/// set_move_time / set_aim_stiffness (the progressive algorithm, TherapyTask)
/// apply from the next move presented.
template <int Dof, int TaskDim>
class ClockTask final : public TaskStage<Dof, TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  using Move = ClockMove<TaskDim>;
  using Phase = typename Move::Phase;
  using typename TaskStage<Dof, TaskDim>::Input;

  explicit ClockTask(const analysis::ClockSpec& spec) noexcept : spec_(spec), move_time_s_(spec.move_time_s) {}

  /// The centre: the spec's where it gives one (its first entries), the handle's start elsewhere.
  /// A handle that starts away from the centre (by more than kApproachTolerance_m)
  /// is first brought to P1 by a minimum-jerk move and a rest (a move that is
  /// not part of any game), so the reference never steps.
  void reset(const Input& first) noexcept override {
    start_ = first.task.position.allFinite() ? first.task.position : VecX::Zero();
    centre_ = start_;
    for (int i = 0; i < TaskDim && i < spec_.centre_size; ++i) centre_[i] = spec_.centre[i];
    t0_ = first.time_s;
    moves_done_ = 0;
    finished_ = false;
    stopped_ = false;
    present_pending_ = true;
    approach_ = (start_ - centre_).norm() > kApproachTolerance_m;
  }

  static constexpr double kApproachTolerance_m = 1e-3;

  /// Point `index` (0: P1, the centre; 1..N: P2..).
  VecX point(int index) const noexcept { return analysis::clock_point<TaskDim>(spec_, centre_, index); }
  const VecX& centre() const noexcept { return centre_; }
  int moves_per_game() const noexcept { return 2 * spec_.targets; }

  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    const double t = in.time_s - t0_;
    ref.target_changed = false;
    finished_ = false;
    if (present_pending_) present(approach_ ? -1 : 0, 0.0, ref);
    // A move may end and the next begin within one tick (no waiting, no rest).
    for (int guard = 0; guard < 4; ++guard) {
      if (!advance(in, t, ref)) break;
    }
    fill_reference(t, ref);
  }
  const char* name() const noexcept override { return "clock"; }
  const analysis::ClockSpec& spec() const noexcept { return spec_; }

  /// The move in progress.
  const Move& move() const noexcept { return move_; }
  /// True on the tick a move ended (its record is last_move()).
  bool move_finished() const noexcept { return finished_; }
  const Move& last_move() const noexcept { return last_; }
  /// Moves of the games completed so far.
  std::int64_t moves_done() const noexcept { return moves_done_; }

  /// t_m of the moves presented from now on [s] (> 0).
  void set_move_time(double t_m) noexcept {
    if (std::isfinite(t_m) && t_m > 0.0) move_time_s_ = t_m;
  }
  double move_time() const noexcept { return move_time_s_; }
  /// The aim stiffness handed to the law with each move [N/m] (NaN: the law's own).
  void set_aim_stiffness(double k) noexcept { aim_stiffness_ = k; }
  double aim_stiffness() const noexcept { return aim_stiffness_; }
  /// Present at most `moves` moves of the games (-1: no end); after the last
  /// one's rest the reference holds its target and stopped() is true.
  void set_max_moves(std::int64_t moves) noexcept { max_moves_ = moves; }
  bool stopped() const noexcept { return stopped_; }

 private:
  /// Present move `number` (-1: the approach) at task time `at`.
  void present(std::int64_t number, double at, TaskReference<TaskDim>& ref) noexcept {
    present_pending_ = false;
    Move m;
    m.number = number;
    m.counts = number >= 0;
    m.move_time_s = move_time_s_;
    m.presented_s = at;
    if (number < 0) {
      m.from = start_;
      m.from_index = -1;
      m.to_index = 0;
      m.to = centre_;
    } else {
      // Even moves go out to target (n/2 mod N) + 1, odd ones come back to the centre.
      const int out_index = static_cast<int>((number / 2) % spec_.targets) + 1;
      m.to_index = number % 2 == 0 ? out_index : 0;
      m.from_index = number % 2 == 0 ? 0 : out_index;
      m.from = point(m.from_index);
      m.to = point(m.to_index);
      m.game = static_cast<int>(number / moves_per_game()) + 1;
      m.move_in_game = static_cast<int>(number % moves_per_game()) + 1;
    }
    m.phase = Phase::kWaiting;
    move_ = m;
    traj_ = MinJerkTrajectory<TaskDim>(m.from, m.to, at, m.move_time_s);
    ref.target_changed = true;
    char text[96];  // (add_event keeps the first 63 characters)
    if (m.counts) {
      std::snprintf(text, sizeof text, "P%d from P%d, game %d move %d", m.to_index + 1, m.from_index + 1, m.game,
                    m.move_in_game);
    } else {
      std::snprintf(text, sizeof text, "P1 from the start (approach)");
    }
    ref.add_event(TaskEventKind::kMoveStart, m.to_index + 1, m.from_index + 1, m.move_in_game, text);
    if (spec_.initiation_speed_fraction <= 0.0 || !m.counts) start_wall(at);  // no wait (and none for the approach)
  }

  void start_wall(double at) noexcept {
    move_.phase = Phase::kMoving;
    move_.wall_start_s = at;
    traj_ = MinJerkTrajectory<TaskDim>(move_.from, move_.to, at, move_.move_time_s);
  }

  void begin_rest(double at) noexcept {
    move_.phase = Phase::kResting;
    move_.rest_start_s = at;
  }

  void check_reach(const Input& in, double t, TaskReference<TaskDim>& ref) noexcept {
    if (move_.reached || !move_.counts || !in.task.position.allFinite()) return;
    if ((in.task.position - move_.to).norm() <= spec_.hit_radius_m) {
      move_.reached = true;
      move_.reach_s = t - move_.wall_start_s;
      char text[24];
      std::snprintf(text, sizeof text, "P%d", move_.to_index + 1);
      ref.add_event(TaskEventKind::kReach, move_.to_index + 1, move_.reach_s, 0.0, text);
    }
  }

  /// The hand's speed along the move's target axis [m/s] (0 for no axis or a non-finite velocity).
  double axial_speed(const Input& in) const noexcept {
    const VecX axis = move_.to - move_.from;
    const double l_m = axis.norm();
    return l_m > 0.0 && in.task.velocity.allFinite() ? in.task.velocity.dot(axis) / l_m : 0.0;
  }
  /// The initiation threshold: initiation_speed_fraction of the minimum-jerk peak speed 1.875·l_m/t_m.
  double initiation_threshold() const noexcept {
    return spec_.initiation_speed_fraction * 1.875 * (move_.to - move_.from).norm() / move_.move_time_s;
  }

  /// A patient who starts the move by itself just after the wait timed out
  /// (the hand faster than the threshold along the axis while at or ahead of
  /// the wall, so not pushed by it) did initiate: the scores count it (the
  /// wall had already started on the timeout).
  void check_late_initiation(const Input& in, double t, TaskReference<TaskDim>& ref) noexcept {
    if (move_.initiated || !move_.counts || spec_.initiation_speed_fraction <= 0.0) return;
    if (!in.task.position.allFinite() || !in.task.velocity.allFinite()) return;
    const VecX axis = move_.to - move_.from;
    const double l_m = axis.norm();
    if (!(l_m > 0.0)) return;
    const double speed = axial_speed(in);
    const double x_hand = (in.task.position - move_.from).dot(axis) / l_m;
    const double x_wall = (traj_.sample(t).position - move_.from).dot(axis) / l_m;
    if (speed > initiation_threshold() && x_hand >= x_wall) {
      move_.initiated = true;
      char text[48];
      std::snprintf(text, sizeof text, "P%d (after the timeout)", move_.to_index + 1);
      ref.add_event(TaskEventKind::kInitiation, move_.to_index + 1, t - move_.presented_s, speed, text);
    }
  }

  /// One transition of the move's state, if its condition holds at time t.
  bool advance(const Input& in, double t, TaskReference<TaskDim>& ref) noexcept {
    switch (move_.phase) {
      case Phase::kWaiting: {
        const double speed = axial_speed(in);
        char text[24];
        std::snprintf(text, sizeof text, "P%d", move_.to_index + 1);
        if (speed > initiation_threshold()) {
          move_.initiated = true;
          ref.add_event(TaskEventKind::kInitiation, move_.to_index + 1, t - move_.presented_s, speed, text);
          start_wall(t);
          return true;
        }
        if (t - move_.presented_s >= spec_.initiation_timeout_s) {
          move_.timed_out = true;
          ref.add_event(TaskEventKind::kTimeout, move_.to_index + 1, 0.0, t - move_.presented_s, text);
          start_wall(t);
          return true;
        }
        return false;
      }
      case Phase::kMoving: {
        check_reach(in, t, ref);
        check_late_initiation(in, t, ref);
        const double arrive = move_.wall_start_s + move_.move_time_s;
        if (t < arrive) return false;
        if (spec_.reach_timeout_s <= 0.0 || move_.reached || !move_.counts) {
          begin_rest(arrive);
        } else {
          move_.phase = Phase::kHolding;
        }
        return true;
      }
      case Phase::kHolding: {
        check_reach(in, t, ref);
        if (move_.reached) {
          begin_rest(t);
          return true;
        }
        const double arrive = move_.wall_start_s + move_.move_time_s;
        if (t - arrive >= spec_.reach_timeout_s) {
          move_.timed_out = true;
          char text[24];
          std::snprintf(text, sizeof text, "P%d", move_.to_index + 1);
          ref.add_event(TaskEventKind::kTimeout, move_.to_index + 1, 1.0, t - move_.wall_start_s, text);
          begin_rest(t);
          return true;
        }
        return false;
      }
      case Phase::kResting: {
        if (stopped_) return false;
        check_reach(in, t, ref);
        const double end = move_.rest_start_s + spec_.dwell_time_s;
        if (t < end) return false;
        last_ = move_;
        finished_ = true;
        if (move_.counts) ++moves_done_;
        if (max_moves_ >= 0 && moves_done_ >= max_moves_) {  // the last move: hold its target
          stopped_ = true;
          return false;
        }
        present(move_.counts ? move_.number + 1 : 0, end, ref);
        return true;
      }
    }
    return false;
  }

  void fill_reference(double t, TaskReference<TaskDim>& ref) noexcept {
    if (move_.phase == Phase::kWaiting) {
      ref.x = move_.from;
      ref.xd.setZero();
    } else {
      const MinJerkSample<TaskDim> s = traj_.sample(t);
      ref.x = s.position;
      ref.xd = s.velocity;
    }
    ref.target_point = move_.to_index + 1;
    ref.target = move_.to;
    ref.move.active = true;
    ref.move.from = move_.from;
    ref.move.to = move_.to;
    ref.move.move_time_s = move_.move_time_s;
    ref.move.aim_stiffness = aim_stiffness_;
  }

  analysis::ClockSpec spec_;
  double move_time_s_;
  double aim_stiffness_ = std::numeric_limits<double>::quiet_NaN();
  VecX start_ = VecX::Zero();
  VecX centre_ = VecX::Zero();
  bool approach_ = false;
  bool present_pending_ = true;
  bool finished_ = false;
  bool stopped_ = false;
  std::int64_t max_moves_ = -1;
  std::int64_t moves_done_ = 0;
  double t0_ = 0.0;
  Move move_{};
  Move last_{};
  MinJerkTrajectory<TaskDim> traj_{};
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

/// What the therapy task hands to the program between games (off the real-time thread).
struct GameReport {
  analysis::GameResult result;
  double time_s = 0.0;  // task time at the end of the game [s]
  bool last = false;    // the session's last game
};

/// A therapy session (000 section III): the clock game (the one ClockTask, its
/// reference the channel's back wall) scored move by move and adapted game by
/// game by the performance-based progressive algorithm (analysis/progressive.hpp).
/// Each tick of a move (once the wall has started, until its rest) is sampled in
/// the move's slot frame: x = (p − from)·u along the target axis, y the distance
/// from it, the wall x_wall = (x₀ − from)·u, v_x = ṗ·u, f_x = F_e·u (the force
/// the hand applies, the estimator's filtered F_e). After each game the new t_m
/// goes to the clock and the new k to the law (MoveGuidance::aim_stiffness);
/// the game's result is pushed to games() (an SPSC ring the program drains to
/// write the patient record) and logged as a game_end event. After `games`
/// games the reference holds the centre, a session_end event is logged and
/// done() turns true. update() is noexcept and allocation-free.
template <int Dof, int TaskDim>
class TherapyTask final : public TaskStage<Dof, TaskDim> {
 public:
  using VecX = Vector<TaskDim>;
  using Clock = ClockTask<Dof, TaskDim>;
  using typename TaskStage<Dof, TaskDim>::Input;

  TherapyTask(const analysis::ClockSpec& clock, const TherapySpec& spec)
      : clock_(clock), spec_(spec), metrics_(spec.progressive), progressive_(spec.progressive), games_(64) {
    spec_.validate();
    clock_.set_max_moves(static_cast<std::int64_t>(spec_.games) * clock_.moves_per_game());
    start_move_time_s_ = spec_.move_time_s;
    start_aim_stiffness_ = spec_.aim_stiffness;
  }

  /// Where this session starts (a patient record's t_m and k); before the run.
  void set_start(double move_time_s, double aim_stiffness) noexcept {
    start_move_time_s_ = move_time_s;
    start_aim_stiffness_ = aim_stiffness;
  }

  void reset(const Input& first) noexcept override {
    clock_.reset(first);
    progressive_.reset(start_move_time_s_, start_aim_stiffness_);
    clock_.set_move_time(progressive_.t_m());
    clock_.set_aim_stiffness(progressive_.k());
    tracked_move_ = kNone;
    last_time_ = first.time_s;
    done_.store(false, std::memory_order_release);
    announced_done_ = false;
  }

  void update(const Input& in, TaskReference<TaskDim>& ref) noexcept override {
    clock_.update(in, ref);
    const double dt = in.time_s - last_time_;
    last_time_ = in.time_s;
    if (clock_.move_finished() && clock_.last_move().counts && clock_.last_move().number == tracked_move_) {
      end_move(in, ref);
    }
    const ClockMove<TaskDim>& m = clock_.move();
    if (m.counts && m.number != tracked_move_ && !clock_.stopped()) {
      tracked_move_ = m.number;
      metrics_.begin((m.to - m.from).norm());
      move_k_ = clock_.aim_stiffness();
    }
    using Phase = typename ClockMove<TaskDim>::Phase;
    const bool in_move = m.counts && m.number == tracked_move_ && !clock_.stopped() &&
                         (m.phase == Phase::kMoving || m.phase == Phase::kHolding);
    if (in_move && dt > 0.0) sample(in, ref, m, dt);
    if (clock_.stopped() && !announced_done_) {
      announced_done_ = true;
      ref.add_event(TaskEventKind::kSessionEnd, spec_.games, 0.0, 0.0, "the session's games are done");
      done_.store(true, std::memory_order_release);
    }
  }
  const char* name() const noexcept override { return "therapy"; }

  /// The games' results, in order (the program pops them off the real-time thread).
  telemetry::SpscRing<GameReport>& games() noexcept { return games_; }
  /// True once the session's last game is over (any thread).
  bool done() const noexcept { return done_.load(std::memory_order_acquire); }
  const Clock& clock() const noexcept { return clock_; }
  const TherapySpec& spec() const noexcept { return spec_; }
  double move_time() const noexcept { return progressive_.t_m(); }
  double aim_stiffness() const noexcept { return progressive_.k(); }

 private:
  static constexpr std::int64_t kNone = -2;

  void sample(const Input& in, const TaskReference<TaskDim>& ref, const ClockMove<TaskDim>& m, double dt) noexcept {
    const VecX axis = m.to - m.from;
    const double l_m = axis.norm();
    if (!(l_m > 0.0)) return;
    const VecX u = axis / l_m;
    const VecX rel = in.task.position - m.from;
    analysis::MoveSample s;
    s.dt = dt;
    s.x = rel.dot(u);
    s.y = (rel - s.x * u).norm();
    s.x_wall = (ref.x - m.from).dot(u);
    s.v_x = in.task.velocity.dot(u);
    s.f_x = in.force_world.dot(u);  // 000 F_e: the hand on the handle
    s.initiated = m.initiated;
    s.wall_moving = m.phase == ClockMove<TaskDim>::Phase::kMoving;
    metrics_.sample(s);  // a non-finite sample is skipped and counted
  }

  void end_move(const Input& in, TaskReference<TaskDim>& ref) noexcept {
    const ClockMove<TaskDim>& last = clock_.last_move();
    progressive_.add_move(metrics_.finish(std::isfinite(move_k_) ? move_k_ : progressive_.k(), last.reached));
    tracked_move_ = kNone;
    if (last.move_in_game != clock_.moves_per_game()) return;
    GameReport g;
    g.result = progressive_.end_game();
    g.time_s = in.time_s;
    g.last = last.game >= spec_.games;
    clock_.set_move_time(progressive_.t_m());
    clock_.set_aim_stiffness(progressive_.k());
    (void)games_.try_push(g);  // 64 games of room: the program drains it every few ms
    char text[64];
    std::snprintf(text, sizeof text, "game %d: t_m %.3f s, k %.1f N/m", g.result.game, g.result.t_m_after,
                  g.result.k_after);
    ref.add_event(TaskEventKind::kGameEnd, g.result.game, g.result.t_m_after, g.result.k_after, text);
    GameSummary& s = ref.game;  // BD_GAME
    ref.game_ended = true;
    s.time_s = g.time_s;
    s.game = g.result.game;
    s.games = spec_.games;
    s.moves = g.result.moves;
    s.t_m_s = g.result.t_m_before;
    s.k_N_per_m = g.result.k_before;
    s.t_m_after_s = g.result.t_m_after;
    s.k_after_N_per_m = g.result.k_after;
    s.updated = g.result.updated;
    s.speed_level = g.result.speed_level;
    s.deviation_level = g.result.deviation_level;
    s.initiation = g.result.initiated;
    s.moving = g.result.moving_to_target;
    s.aiming = g.result.aiming;
    s.reaching = g.result.reaching;
  }

  Clock clock_;
  TherapySpec spec_;
  analysis::MoveMetrics metrics_;
  analysis::ProgressiveAlgorithm progressive_;
  telemetry::SpscRing<GameReport> games_;
  double start_move_time_s_ = 0.0;
  double start_aim_stiffness_ = 0.0;
  std::int64_t tracked_move_ = kNone;
  double move_k_ = 0.0;
  double last_time_ = 0.0;
  std::atomic<bool> done_{false};
  bool announced_done_ = false;
};

/// The task stage `cfg.name` names.
template <int Dof, int TaskDim>
std::unique_ptr<TaskStage<Dof, TaskDim>> make_task(const TaskConfig& cfg) {
  cfg.validate();
  if (cfg.name == "hold") return std::make_unique<HoldTask<Dof, TaskDim>>();
  if (cfg.name == "excite") return std::make_unique<ExciteTask<Dof, TaskDim>>(cfg.excite);
  if (cfg.name == "therapy") return std::make_unique<TherapyTask<Dof, TaskDim>>(cfg.clock, cfg.therapy);
  return std::make_unique<ClockTask<Dof, TaskDim>>(cfg.clock);
}

}  // namespace backdrive::runtime
