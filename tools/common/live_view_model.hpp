#pragma once
// What backdrive-view shows, built from a run's LCM messages alone (the bus or
// a log played onto it), with no drawing in it so that a test can check it:
//
//   patient screen  the clock task's targets (from BD_CONFIG's robot file, its
//                   task section; P1 at the handle's start when the file gives
//                   no centre), the hand (BD_STATE x), the current target (the
//                   last BD_EVENT target), the guidance (the law's reference
//                   x_ref: the channel's back wall), and after games 5, 10, 15
//                   and 20 the four score bars (BD_GAME; 000 section III)
//   therapist panel strip charts of |F|, stiffness and support (BD_STATE), t_m
//                   and k over the games (BD_GAME), the loop's latency and
//                   overruns (BD_LOOP_STATS), faults, safe mode and the last
//                   events (BD_EVENT)
//
// Channels are matched after the run's prefix (--channel-prefix).

#include "backdrive/types.hpp"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace backdrive::tools {

struct GameScores {
  int game = 0;
  int games = 0;
  double time_s = 0.0;
  double t_m_s = 0.0, k_N_per_m = 0.0, t_m_after_s = 0.0, k_after_N_per_m = 0.0;
  double initiation = 0.0, moving = 0.0, aiming = 0.0, reaching = 0.0;
};

struct StripSample {
  double time_s = 0.0;
  double force_N = 0.0;      // |F| on the handle
  double stiffness = 0.0;    // the first axis' stiffness the law applied [N/m]
  double support_N = 0.0;    // |support force|
};

class LiveViewModel {
 public:
  static constexpr std::size_t kMaxStrip = 60000;  // samples in the strip charts (60 s at 1 kHz)
  static constexpr std::size_t kMaxGames = 1000;
  explicit LiveViewModel(std::string channel_prefix = "", double strip_seconds = 20.0);

  /// One message as it came (its channel with the prefix). Messages that do not
  /// decode are counted and otherwise ignored. Returns true when it changed the view.
  bool on_message(const std::string& channel, const std::uint8_t* data, std::size_t size);

  // --- the run
  bool have_config() const noexcept { return have_config_; }
  const std::string& robot() const noexcept { return robot_; }
  const std::string& controller() const noexcept { return controller_; }
  const std::string& task() const noexcept { return task_; }
  std::int64_t states() const noexcept { return states_; }
  std::int64_t undecodable() const noexcept { return undecodable_; }
  double time_s() const noexcept { return time_s_; }

  // --- the patient screen (world frame, x and y; a 1-axis robot has y = 0)
  /// The clock's points P1 (the centre) .. P9; empty until both the config and a first state are in.
  const std::vector<Vector2>& targets() const noexcept { return targets_; }
  int current_target() const noexcept { return current_target_; }  // point number (1 = P1), 0 = none yet
  Vector2 current_target_position() const noexcept { return target_position_; }
  Vector2 hand() const noexcept { return hand_; }
  Vector2 reference() const noexcept { return reference_; }
  int task_dim() const noexcept { return task_dim_; }
  /// The world rectangle to draw: the targets and the hand's path so far, with a margin.
  void bounds(Vector2& lo, Vector2& hi) const noexcept;
  /// The scores to show now: the last game if it is a 5th (5, 10, 15, 20) or the
  /// session's last, for `show_s` seconds of run time after it; nullptr otherwise.
  const GameScores* scores_to_show(double show_s = 6.0) const noexcept;

  // --- the therapist panel
  const std::deque<StripSample>& strip() const noexcept { return strip_; }
  const std::vector<GameScores>& games() const noexcept { return games_; }
  bool safe_mode() const noexcept { return safe_mode_; }
  std::uint32_t fault_bits() const noexcept { return fault_bits_; }
  int phase() const noexcept { return phase_; }
  double wakeup_latency_max_us() const noexcept { return latency_max_us_; }
  double wakeup_latency_p999_us() const noexcept { return latency_p999_us_; }
  std::int64_t overruns() const noexcept { return overruns_; }
  std::int64_t missed_ticks() const noexcept { return missed_ticks_; }
  std::int64_t telemetry_dropped() const noexcept { return telemetry_dropped_; }
  const std::deque<std::string>& events() const noexcept { return events_; }  // newest last

 private:
  void on_config(const std::string& config_text, const std::string& options_json);
  void place_targets();

  std::string prefix_;
  double strip_seconds_;
  bool have_config_ = false;
  std::string robot_, controller_, task_;
  // the clock's geometry from the robot file (centre given or not)
  bool clock_task_ = false;
  double radius_ = 0.0;
  int n_targets_ = 0;
  double p2_direction_ = 0.0;
  bool clockwise_ = true;
  bool centre_given_ = false;
  Vector2 centre_ = Vector2::Zero();
  bool have_start_ = false;
  std::vector<Vector2> targets_;
  int current_target_ = 0;
  Vector2 target_position_ = Vector2::Zero();
  Vector2 hand_ = Vector2::Zero();
  Vector2 reference_ = Vector2::Zero();
  Vector2 path_lo_ = Vector2::Zero(), path_hi_ = Vector2::Zero();
  int task_dim_ = 0;
  std::int64_t states_ = 0;
  std::int64_t undecodable_ = 0;
  double time_s_ = 0.0;
  std::deque<StripSample> strip_;
  std::vector<GameScores> games_;
  bool safe_mode_ = false;
  std::uint32_t fault_bits_ = 0;
  int phase_ = 0;
  double latency_max_us_ = 0.0, latency_p999_us_ = 0.0;
  std::int64_t overruns_ = 0, missed_ticks_ = 0, telemetry_dropped_ = 0;
  std::deque<std::string> events_;
};

}  // namespace backdrive::tools
