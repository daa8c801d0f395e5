#pragma once
// The performance-based progressive therapy algorithm (000 section III, Fig. 5;
// Krebs et al. 2003, "Rehabilitation robotics: performance-based progressive
// robot-assisted therapy", Auton Robot 15:7-20, cited by 000 as [18]).
//
// 000 eq. (8)-(10) define the back-wall channel: a wall at the minimum-jerk
// position y_mj(t) pushes the hand towards the target with stiffness k_bw,
// a spring of stiffness k holds the hand on the target axis and stops it past
// the target. Between games this algorithm moves two of its parameters:
//   t_m  the wall's movement time    falls when the patient reaches the target
//        before the wall, rises when the patient cannot keep up (000 § III)
//   k    the aim stiffness           rises when the patient needs help to aim,
//        falls when the patient aims well (000 § III)
// and never k_bw ("held constant", 000 § III).
//
// Frame. Every sample is given in the move's slot frame: x along the target
// axis from the move's start (0 at the start, l_m at the target), y the
// perpendicular distance from the axis. 000 eq. (10) names the axes the other
// way round (its y is along the target axis, its x across it).
//
// Layers. MoveMetrics accumulates one move sample by sample (called in the
// 1 kHz thread: noexcept, no allocation); finish() turns it into MoveScores.
// ProgressiveAlgorithm collects a game's MoveScores and, at the end of the
// game, computes levels, the step α and the new t_m and k. Nothing after
// construction allocates, locks or throws; only the constructors and
// ProgressiveParams::validate() throw (ConfigError).
//
// NaN safety: a sample with a non-finite number (or dt <= 0) is skipped and
// counted; a move whose scores come out non-finite is invalid and add_move()
// rejects it; t_m and k are always finite and inside [t_min, t_max],
// [k_min, k_max]. docs/therapy.md, "The progressive algorithm", has the rules,
// the numbers and the reasoning for every sign.

#include "backdrive/config/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>

namespace backdrive::analysis {

inline constexpr int kMaxMovesPerGame = 64;   // moves stored per game; more are counted, not used
inline constexpr int kMaxUpdateGames = 32;    // capacity of the update-game list
inline constexpr int kLevelHistoryGames = 3;  // α depends on the sum of the last three levels
inline constexpr int kAlphaTableSize = 2 * kLevelHistoryGames + 1;  // level sums −3 .. +3

struct ProgressiveParams {
  // Bounds of the adapted parameters. Defaults a lab may change: 000 Fig. 5
  // shows t_m between ~2.25 s and ~3.75 s and k between ~155 and ~215 N/m,
  // well inside them.
  double t_min_s = 1.0;   // s
  double t_max_s = 5.0;   // s
  double k_min = 50.0;    // N/m
  double k_max = 400.0;   // N/m

  // A game's mean score inside [−dead_band, +dead_band] is level 0.
  double dead_band = 0.01;
  // Level 0 also holds the parameter (the dead band is a dead band for the
  // update, not only for the level). false: t_m and k move by α·range·mean
  // even inside the dead band.
  bool hold_in_dead_band = true;

  // Speed score s = power_weight·min(mean power, 0) + lead_weight·max(mean lead, 0).
  double power_weight = 0.65;  // 1/W
  double lead_weight = 6.0;    // 1/m
  // Deviation score m = deviation_weight·rms(y) − stiffness_weight·k, then
  // m ← deviation_gain_poor·m if m > 0 (poor aim), deviation_gain_good·m otherwise.
  double deviation_weight = 2.65;     // 1/m
  double stiffness_weight = 8e-5;     // m/N
  double deviation_gain_poor = -8.0;  // both negative: poor aim → m < 0 → k rises
  double deviation_gain_good = -20.0;

  // Step α by the sum of the last three games' levels, index sum + 3 (−3 .. +3).
  std::array<double, kAlphaTableSize> alpha = {1.0, 0.5, 0.25, 0.25, 0.5, 1.0, 2.0};

  // Games (1-based within a session) after which t_m and k are updated.
  std::array<int, kMaxUpdateGames> update_games = {1, 2, 3, 4, 5, 8, 11, 14, 17};
  int update_game_count = 9;

  // Display scores (not used by the adaptation).
  double aim_reference_m = 0.02;  // aiming = 1 − rms(y)/aim_reference_m, clamped to 0..1
  double hit_radius_m = 0.01;     // reaching: the hand came within this distance of the target

  /// Throws ConfigError(file, "task.therapy.progressive.FIELD", problem) for
  /// the first out-of-range field.
  void validate(const std::string& file = "(progressive parameters)") const {
    const auto fail = [&file](const char* field, const std::string& problem) {
      throw ConfigError(file, std::string("task.therapy.progressive.") + field, problem);
    };
    const auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(t_min_s) || t_min_s <= 0.0) fail("t_min_s", "expected a finite time > 0 s");
    if (!finite(t_max_s) || t_max_s <= t_min_s) fail("t_max_s", "expected a finite time > t_min_s");
    if (!finite(k_min) || k_min <= 0.0) fail("k_min", "expected a finite stiffness > 0 N/m");
    if (!finite(k_max) || k_max <= k_min) fail("k_max", "expected a finite stiffness > k_min");
    if (!finite(dead_band) || dead_band < 0.0) fail("dead_band", "expected a finite number >= 0");
    if (!finite(power_weight) || power_weight < 0.0)
      fail("power_weight", "expected a finite weight >= 0");
    if (!finite(lead_weight) || lead_weight < 0.0)
      fail("lead_weight", "expected a finite weight >= 0");
    if (!finite(deviation_weight) || deviation_weight < 0.0)
      fail("deviation_weight", "expected a finite weight >= 0");
    if (!finite(stiffness_weight) || stiffness_weight < 0.0)
      fail("stiffness_weight", "expected a finite weight >= 0");
    if (!finite(deviation_gain_poor) || deviation_gain_poor >= 0.0)
      fail("deviation_gain_poor",
           "expected a finite gain < 0 (a positive gain would lower k for poor aim)");
    if (!finite(deviation_gain_good) || deviation_gain_good >= 0.0)
      fail("deviation_gain_good",
           "expected a finite gain < 0 (a positive gain would raise k for good aim)");
    for (double a : alpha)
      if (!finite(a) || a <= 0.0)
        fail("alpha", "expected 7 finite steps > 0 (level sums -3 .. +3)");
    if (update_game_count < 0 || update_game_count > kMaxUpdateGames)
      fail("update_games", "expected at most " + std::to_string(kMaxUpdateGames) + " games");
    for (int i = 0; i < update_game_count; ++i) {
      if (update_games[i] < 1) fail("update_games", "expected game numbers >= 1");
      if (i > 0 && update_games[i] <= update_games[i - 1])
        fail("update_games", "expected strictly increasing game numbers");
    }
    if (!finite(aim_reference_m) || aim_reference_m <= 0.0)
      fail("aim_reference_m", "expected a finite distance > 0 m");
    if (!finite(hit_radius_m) || hit_radius_m <= 0.0)
      fail("hit_radius_m", "expected a finite distance > 0 m");
  }

  /// Whether t_m and k are updated after game `game` (1-based).
  bool is_update_game(int game) const noexcept {
    const int n = std::clamp(update_game_count, 0, kMaxUpdateGames);
    for (int i = 0; i < n; ++i)
      if (update_games[i] == game) return true;
    return false;
  }

  /// α for a sum of levels (clamped to −3 .. +3).
  double alpha_for(int level_sum) const noexcept {
    const int i =
        std::clamp(level_sum, -kLevelHistoryGames, kLevelHistoryGames) + kLevelHistoryGames;
    return alpha[static_cast<std::size_t>(i)];
  }
};

/// A game's level from its mean score: +1 above the dead band, −1 below it, 0 inside.
inline int progressive_level(double mean_score, double dead_band) noexcept {
  if (!std::isfinite(mean_score)) return 0;
  if (mean_score > dead_band) return 1;
  if (mean_score < -dead_band) return -1;
  return 0;
}

/// One sample of a move, in the move's slot frame (see the top of this file).
struct MoveSample {
  double dt = 0.0;      // s since the previous sample (the sample's weight)
  double x = 0.0;       // m along the target axis, 0 at the start, l_m at the target
  double y = 0.0;       // m, perpendicular distance from the axis (sign free)
  double x_wall = 0.0;  // m, the back wall's position along the axis (000 y_mj)
  double v_x = 0.0;     // m/s, the hand's axial velocity
  double f_x = 0.0;     // N, axial force the HAND applies to the handle (000 F_e),
                        //    positive towards the target
  bool initiated = false;    // the patient initiated this move (velocity threshold passed)
  bool wall_moving = false;  // the wall is still travelling (t < t_m)
};

/// What one move gives the algorithm and the display.
struct MoveScores {
  bool valid = false;  // false: no usable sample, bad l_m or k, or a non-finite result
  // Adaptation scores (Krebs 2003).
  double speed = 0.0;          // s = 0.65·min(mean power, 0) + 6.0·max(mean lead, 0)
  double deviation = 0.0;      // m after the −8 / −20 gain
  double deviation_raw = 0.0;  // m = 2.65·rms(y) − 8e-5·k before it
  // Display scores, 0..1 (000 § III: the four bars).
  double initiated = 0.0;         // 1: the patient initiated the move
  double moving_to_target = 0.0;  // share of the wall's travel time the hand led the wall
  double aiming = 0.0;            // 1 − rms(y)/aim_reference_m, clamped
  double reaching = 0.0;          // 1: the hand came within hit_radius_m of the target
  // The metrics behind them.
  double mean_power_w = 0.0;  // time mean over the move of v_x·f_x, counted while x <= x_wall
  double mean_lead_m = 0.0;   // time mean over the move of x − x_wall, counted while x > x_wall
  double rms_y_m = 0.0;       // sqrt(time mean of y²)
  double max_x_m = 0.0;
  double reach_fraction = 0.0;  // max x / l_m, clamped 0..1
  double duration_s = 0.0;      // Σ dt of the samples used
  double k = 0.0;               // aim stiffness the deviation score was computed with, N/m
  int samples = 0;              // samples used
  int skipped_samples = 0;      // non-finite samples (or dt <= 0) ignored
};

/// Per-sample accumulator of one move. begin(), sample() per tick, finish().
class MoveMetrics {
 public:
  /// Throws ConfigError if `params` is out of range.
  explicit MoveMetrics(const ProgressiveParams& params = {}) : p_(params) { p_.validate(); }

  /// Starts a move of length l_m [m]; a non-finite or non-positive l_m makes
  /// the move invalid (every sample is skipped).
  void begin(double l_m) noexcept {
    l_m_ = l_m;
    l_m_ok_ = std::isfinite(l_m) && l_m > 0.0;
    duration_ = 0.0;
    power_dt_ = 0.0;
    lead_dt_ = 0.0;
    y2_dt_ = 0.0;
    wall_time_ = 0.0;
    wall_lead_time_ = 0.0;
    max_x_ = 0.0;
    samples_ = 0;
    skipped_ = 0;
    initiated_ = false;
    reached_ = false;
  }

  /// Adds one sample; returns false (and counts it) if it was skipped.
  bool sample(const MoveSample& s) noexcept {
    const bool finite = std::isfinite(s.dt) && std::isfinite(s.x) && std::isfinite(s.y) &&
                        std::isfinite(s.x_wall) && std::isfinite(s.v_x) && std::isfinite(s.f_x);
    if (!l_m_ok_ || !finite || s.dt <= 0.0) {
      ++skipped_;
      return false;
    }
    const bool ahead = s.x > s.x_wall;
    const double power_dt = ahead ? 0.0 : s.v_x * s.f_x * s.dt;
    const double lead_dt = ahead ? (s.x - s.x_wall) * s.dt : 0.0;
    const double y2_dt = s.y * s.y * s.dt;
    if (!std::isfinite(power_dt) || !std::isfinite(lead_dt) || !std::isfinite(y2_dt)) {
      ++skipped_;
      return false;
    }
    duration_ += s.dt;
    power_dt_ += power_dt;
    lead_dt_ += lead_dt;
    y2_dt_ += y2_dt;
    if (s.wall_moving) {
      wall_time_ += s.dt;
      if (ahead) wall_lead_time_ += s.dt;
    }
    max_x_ = samples_ == 0 ? s.x : std::max(max_x_, s.x);
    if (std::hypot(l_m_ - s.x, s.y) <= p_.hit_radius_m) reached_ = true;
    initiated_ = initiated_ || s.initiated;
    ++samples_;
    return true;
  }

  /// The move's scores with aim stiffness k [N/m] in force during the move.
  /// `target_reached`: the game's own hit test, OR-ed with the hit-radius test.
  MoveScores finish(double k, bool target_reached = false) const noexcept {
    MoveScores r;
    r.samples = samples_;
    r.skipped_samples = skipped_;
    r.k = k;
    if (samples_ == 0 || !(duration_ > 0.0) || !std::isfinite(k) || k < 0.0) return r;
    r.duration_s = duration_;
    r.mean_power_w = power_dt_ / duration_;
    r.mean_lead_m = lead_dt_ / duration_;
    r.rms_y_m = std::sqrt(y2_dt_ / duration_);
    r.max_x_m = max_x_;
    r.reach_fraction = std::clamp(max_x_ / l_m_, 0.0, 1.0);
    // Speed: lead > 0 (ahead of the wall) raises s, which lowers t_m; power < 0
    // (pushed by the wall: the hand force opposes the motion) lowers s, which raises t_m.
    r.speed = p_.power_weight * std::min(r.mean_power_w, 0.0) +
              p_.lead_weight * std::max(r.mean_lead_m, 0.0);
    // Deviation: m > 0 when rms(y) exceeds what the stiffness k should allow;
    // both gains are negative, so poor aim gives m < 0 (k rises), good aim m >= 0 (k falls).
    r.deviation_raw = p_.deviation_weight * r.rms_y_m - p_.stiffness_weight * k;
    r.deviation = r.deviation_raw > 0.0 ? p_.deviation_gain_poor * r.deviation_raw
                                        : p_.deviation_gain_good * r.deviation_raw;
    r.initiated = initiated_ ? 1.0 : 0.0;
    r.moving_to_target = wall_time_ > 0.0 ? std::clamp(wall_lead_time_ / wall_time_, 0.0, 1.0)
                                          : r.reach_fraction;
    r.aiming = std::clamp(1.0 - r.rms_y_m / p_.aim_reference_m, 0.0, 1.0);
    r.reaching = (reached_ || target_reached) ? 1.0 : 0.0;
    r.valid = std::isfinite(r.speed) && std::isfinite(r.deviation) &&
              std::isfinite(r.moving_to_target) && std::isfinite(r.aiming);
    return r;
  }

  int samples() const noexcept { return samples_; }
  int skipped_samples() const noexcept { return skipped_; }
  double duration_s() const noexcept { return duration_; }

 private:
  ProgressiveParams p_;
  double l_m_ = 0.0;
  bool l_m_ok_ = false;
  double duration_ = 0.0;     // Σ dt
  double power_dt_ = 0.0;     // Σ v_x·f_x·dt while x <= x_wall
  double lead_dt_ = 0.0;      // Σ (x − x_wall)·dt while x > x_wall
  double y2_dt_ = 0.0;        // Σ y²·dt
  double wall_time_ = 0.0;    // Σ dt while the wall moves
  double wall_lead_time_ = 0.0;  // Σ dt while the wall moves and x > x_wall
  double max_x_ = 0.0;
  int samples_ = 0;
  int skipped_ = 0;
  bool initiated_ = false;
  bool reached_ = false;
};

/// What end_game() reports.
struct GameResult {
  int game = 0;             // 1-based within the session
  int moves = 0;            // moves used (valid, within capacity)
  int moves_rejected = 0;   // invalid or non-finite MoveScores
  int moves_dropped = 0;    // valid moves beyond kMaxMovesPerGame
  double mean_speed = 0.0;
  double mean_deviation = 0.0;
  int speed_level = 0;      // −1, 0, +1
  int deviation_level = 0;
  int speed_level_sum = 0;  // over the last three games (this one included)
  int deviation_level_sum = 0;
  double alpha_speed = 0.0;
  double alpha_deviation = 0.0;
  bool updated = false;     // an update game with at least one move: t_m and k were recomputed
  double t_m_before = 0.0, t_m_after = 0.0;  // s
  double k_before = 0.0, k_after = 0.0;      // N/m
  // The four display scores, means over the game's moves (0..1).
  double initiated = 0.0;
  double moving_to_target = 0.0;
  double aiming = 0.0;
  double reaching = 0.0;
};

/// The session: collects moves, ends games, adapts t_m and k.
class ProgressiveAlgorithm {
 public:
  /// Throws ConfigError if `params` is out of range. t_m and k start at the
  /// middle of their bounds until reset().
  explicit ProgressiveAlgorithm(const ProgressiveParams& params = {}) : p_(params) {
    p_.validate();
    t_m_ = 0.5 * (p_.t_min_s + p_.t_max_s);
    k_ = 0.5 * (p_.k_min + p_.k_max);
  }

  /// Starts a session at t_m [s] and k [N/m]: clamps them into their bounds
  /// (a non-finite value keeps the current one) and sets the game counter and
  /// the level history to zero. Returns false if a value was clamped or kept.
  bool reset(double t_m, double k) noexcept {
    bool as_given = true;
    if (std::isfinite(t_m)) {
      const double c = std::clamp(t_m, p_.t_min_s, p_.t_max_s);
      as_given = as_given && c == t_m;
      t_m_ = c;
    } else {
      as_given = false;
    }
    if (std::isfinite(k)) {
      const double c = std::clamp(k, p_.k_min, p_.k_max);
      as_given = as_given && c == k;
      k_ = c;
    } else {
      as_given = false;
    }
    games_ = 0;
    history_count_ = 0;
    history_next_ = 0;
    speed_history_ = {};
    deviation_history_ = {};
    clear_game();
    return as_given;
  }

  /// Adds a move to the current game. Returns false if it was rejected
  /// (invalid or non-finite) or dropped (the game already holds kMaxMovesPerGame).
  bool add_move(const MoveScores& m) noexcept {
    const bool finite = std::isfinite(m.speed) && std::isfinite(m.deviation) &&
                        std::isfinite(m.initiated) && std::isfinite(m.moving_to_target) &&
                        std::isfinite(m.aiming) && std::isfinite(m.reaching);
    if (!m.valid || !finite) {
      ++rejected_;
      return false;
    }
    if (count_ >= kMaxMovesPerGame) {
      ++dropped_;
      return false;
    }
    moves_[static_cast<std::size_t>(count_++)] = m;
    return true;
  }

  /// Ends the current game: levels, α, and (after an update game) new t_m and k.
  GameResult end_game() noexcept {
    GameResult g;
    g.game = ++games_;
    g.moves = count_;
    g.moves_rejected = rejected_;
    g.moves_dropped = dropped_;
    g.t_m_before = g.t_m_after = t_m_;
    g.k_before = g.k_after = k_;

    if (count_ > 0) {
      double s = 0.0, m = 0.0, ini = 0.0, mov = 0.0, aim = 0.0, rea = 0.0;
      for (int i = 0; i < count_; ++i) {
        const MoveScores& mv = moves_[static_cast<std::size_t>(i)];
        s += mv.speed;
        m += mv.deviation;
        ini += std::clamp(mv.initiated, 0.0, 1.0);
        mov += std::clamp(mv.moving_to_target, 0.0, 1.0);
        aim += std::clamp(mv.aiming, 0.0, 1.0);
        rea += std::clamp(mv.reaching, 0.0, 1.0);
      }
      const double n = static_cast<double>(count_);
      g.mean_speed = s / n;
      g.mean_deviation = m / n;
      g.initiated = ini / n;
      g.moving_to_target = mov / n;
      g.aiming = aim / n;
      g.reaching = rea / n;
      // A sum of finite scores can still overflow: such a game gives no level and no update.
      if (!std::isfinite(g.mean_speed)) g.mean_speed = 0.0;
      if (!std::isfinite(g.mean_deviation)) g.mean_deviation = 0.0;
    }
    g.speed_level = progressive_level(g.mean_speed, p_.dead_band);
    g.deviation_level = progressive_level(g.mean_deviation, p_.dead_band);

    // Level history of the last three games, this one included.
    speed_history_[static_cast<std::size_t>(history_next_)] = g.speed_level;
    deviation_history_[static_cast<std::size_t>(history_next_)] = g.deviation_level;
    history_next_ = (history_next_ + 1) % kLevelHistoryGames;
    history_count_ = std::min(history_count_ + 1, kLevelHistoryGames);
    for (int i = 0; i < history_count_; ++i) {
      g.speed_level_sum += speed_history_[static_cast<std::size_t>(i)];
      g.deviation_level_sum += deviation_history_[static_cast<std::size_t>(i)];
    }
    g.alpha_speed = p_.alpha_for(g.speed_level_sum);
    g.alpha_deviation = p_.alpha_for(g.deviation_level_sum);

    if (count_ > 0 && p_.is_update_game(g.game)) {
      g.updated = true;
      // t_m ← clamp(t_m − α·(t_max − t_min)·mean s): ahead of the wall → faster wall.
      if (!(p_.hold_in_dead_band && g.speed_level == 0))
        t_m_ = step(t_m_, g.alpha_speed * (p_.t_max_s - p_.t_min_s) * g.mean_speed, p_.t_min_s,
                    p_.t_max_s);
      // k ← clamp(k − α·(k_max − k_min)·mean m): poor aim (m < 0) → stiffer channel.
      if (!(p_.hold_in_dead_band && g.deviation_level == 0))
        k_ = step(k_, g.alpha_deviation * (p_.k_max - p_.k_min) * g.mean_deviation, p_.k_min,
                  p_.k_max);
      // k_bw is not a parameter here: 000 holds it constant.
    }
    g.t_m_after = t_m_;
    g.k_after = k_;
    clear_game();
    return g;
  }

  double t_m() const noexcept { return t_m_; }  // s, the wall's movement time for the next game
  double k() const noexcept { return k_; }      // N/m, the aim stiffness for the next game
  int games() const noexcept { return games_; }  // games ended in this session
  int moves_in_game() const noexcept { return count_; }
  const ProgressiveParams& params() const noexcept { return p_; }

 private:
  static double step(double value, double decrement, double lo, double hi) noexcept {
    const double next = value - decrement;  // ±inf (an overflowing step) clamps to a bound
    if (std::isnan(next)) return value;
    return std::clamp(next, lo, hi);
  }

  void clear_game() noexcept {
    count_ = 0;
    rejected_ = 0;
    dropped_ = 0;
  }

  ProgressiveParams p_;
  double t_m_ = 0.0;
  double k_ = 0.0;
  int games_ = 0;
  std::array<MoveScores, kMaxMovesPerGame> moves_{};
  int count_ = 0;
  int rejected_ = 0;
  int dropped_ = 0;
  std::array<int, kLevelHistoryGames> speed_history_{};
  std::array<int, kLevelHistoryGames> deviation_history_{};
  int history_count_ = 0;
  int history_next_ = 0;
};

}  // namespace backdrive::analysis
