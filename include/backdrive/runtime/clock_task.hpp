#pragma once
// The task layer's reference: the clock task of 004 (a centre and 8 targets on
// a circle of 0.14 m), centre → target j → centre → target j+1 …, each move a
// minimum-jerk path (000 eq. 8 corrected, 002 eq. 13) followed by a dwell.
// Targets start at 12 o'clock (+y) and go clockwise; on a one-axis robot they
// are the circle's projection on that axis (+r, +0.71r, 0, −0.71r, −r, …).
// The `task:` section of a robot yaml:
//
//   task:
//     name: clock                 # clock | hold (x_ref = the handle's start position)
//     clock:
//       centre: [0.0, 0.6]        # world frame, m; absent: the handle's position at start
//       radius: 0.14              # m
//       targets: 8
//       move_time_s: 1.5          # minimum-jerk movement time
//       dwell_time_s: 1.0         # rest at each target and at the centre
//
// update() is noexcept and allocation-free: it runs in the real-time thread.

#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/types.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::runtime {

struct TaskConfig {
  std::string file = "(defaults)";
  std::string name = "clock";          // clock | hold
  std::vector<double> centre;          // empty: the handle's start position
  double radius_m = 0.14;
  int targets = 8;
  double move_time_s = 1.5;
  double dwell_time_s = 1.0;
  /// Throws ConfigError(file, "task.ELEMENT", problem).
  void validate() const;
};

std::vector<std::string> task_names();

/// The `task:` section of `yaml_file` (absent: defaults). Throws ConfigError.
TaskConfig load_task_config(const std::filesystem::path& yaml_file);

template <int TaskDim>
class ClockTask {
 public:
  using VecX = Vector<TaskDim>;
  struct Reference {
    VecX x = VecX::Zero();    // x₀
    VecX xd = VecX::Zero();   // ẋ₀
    bool target_changed = false;  // a new movement started this tick
    int target_index = 0;     // 0: centre, 1..N: targets
    VecX target = VecX::Zero();
  };

  explicit ClockTask(const TaskConfig& cfg) noexcept : cfg_(cfg), hold_(cfg.name == "hold") {}

  /// Fix the centre (the configured one if any, else `handle_start`). Outside or
  /// at the first tick; no allocation.
  void start(const VecX& handle_start) noexcept {
    centre_ = handle_start;
    if (static_cast<int>(cfg_.centre.size()) == TaskDim) {
      for (int i = 0; i < TaskDim; ++i) centre_[i] = cfg_.centre[static_cast<std::size_t>(i)];
    }
    segment_ = -1;
    started_ = true;
  }

  const VecX& centre() const noexcept { return centre_; }

  /// Target j (1..N) of the clock, or the centre for j = 0.
  VecX target(int j) const noexcept {
    if (j <= 0) return centre_;
    const double theta = std::numbers::pi / 2.0 - 2.0 * std::numbers::pi * (j - 1) / cfg_.targets;
    VecX x = centre_;
    if constexpr (TaskDim == 1) {
      x[0] += cfg_.radius_m * std::sin(theta);
    } else {
      x[0] += cfg_.radius_m * std::cos(theta);
      x[1] += cfg_.radius_m * std::sin(theta);
    }
    return x;
  }

  Reference update(double t) noexcept {
    Reference r;
    if (!started_ || hold_) {
      r.x = centre_;
      r.target = centre_;
      r.target_changed = started_ && segment_ < 0;
      segment_ = 0;
      return r;
    }
    const double cycle = cfg_.move_time_s + cfg_.dwell_time_s;
    const auto seg = static_cast<std::int64_t>(std::floor(std::max(0.0, t) / cycle));
    // Even segments go out to target (seg/2 mod N) + 1, odd ones come back to the centre.
    const int out_index = static_cast<int>((seg / 2) % cfg_.targets) + 1;
    const int to_index = seg % 2 == 0 ? out_index : 0;
    const int from_index = seg % 2 == 0 ? 0 : out_index;
    if (seg != segment_) {
      segment_ = seg;
      move_ = MinJerkTrajectory<TaskDim>(target(from_index), target(to_index),
                                         static_cast<double>(seg) * cycle, cfg_.move_time_s);
      r.target_changed = true;
    }
    const MinJerkSample<TaskDim> s = move_.sample(t);
    r.x = s.position;
    r.xd = s.velocity;
    r.target_index = to_index;
    r.target = move_.goal();
    return r;
  }

 private:
  TaskConfig cfg_;
  bool hold_ = false;
  bool started_ = false;
  VecX centre_ = VecX::Zero();
  std::int64_t segment_ = -1;
  MinJerkTrajectory<TaskDim> move_{};
};

}  // namespace backdrive::runtime
