#pragma once
// Shared pieces of backdrive-bench (docs/performance.md): the robot files, a
// fixed set of seeded joint configurations per robot, and a device that
// replays a smooth periodic motion (so the tick's cost is the tick's, not a
// plant's, and nothing the safety stage would stop on).

#include "backdrive/device.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"


#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace backdrive::bench {

inline std::filesystem::path robot_yaml(const std::string& file) {
  return std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots" / file;
}

/// The four robots of the suite: benchmark name, robot file.
struct RobotEntry {
  const char* name;
  const char* file;
};
inline constexpr RobotEntry kManus{"manus", "manus.yaml"};
inline constexpr RobotEntry kVertical{"vertical", "vertical.yaml"};
inline constexpr RobotEntry kMotus{"motus", "motus.yaml"};
inline constexpr RobotEntry kManusVertical{"manus_vertical", "manus_vertical.yaml"};

/// Calls f(entry, model) for each of the four robots, their models loaded from the robot files.
template <class F>
void for_each_robot(F&& f) {
  f(kManus, robots::load_five_bar(robot_yaml(kManus.file)));
  f(kVertical, robots::load_screw_module(robot_yaml(kVertical.file)));
  f(kMotus, robots::load_cartesian_belt(robot_yaml(kMotus.file)));
  f(kManusVertical, robots::load_manus_vertical(robot_yaml(kManusVertical.file)));
}

/// Workspace box of a model (every model has one).
template <RobotModel M>
Vector<M::kTaskDim> workspace_centre(const M& m) {
  return 0.5 * (m.workspace_min + m.workspace_max);
}

/// `n` reachable joint configurations with joint velocities, seeded: inverse
/// kinematics of points within the middle 40 % of the workspace box.
template <RobotModel M>
struct Samples {
  std::vector<Vector<M::kDof>> q;
  std::vector<Vector<M::kDof>> qd;
};

template <RobotModel M>
Samples<M> make_samples(const M& m, std::size_t n, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector<M::kTaskDim> c = workspace_centre(m);
  const Vector<M::kTaskDim> half = 0.2 * (m.workspace_max - m.workspace_min);
  Samples<M> s;
  int attempts = 0;
  while (s.q.size() < n && ++attempts < 100000) {
    Vector<M::kTaskDim> x = c;
    for (int i = 0; i < M::kTaskDim; ++i) x[i] += half[i] * u(rng);
    const auto ik = inverse_kinematics(m, x);
    if (!ik.ok) continue;
    Vector<M::kDof> qd;
    for (int i = 0; i < M::kDof; ++i) qd[i] = u(rng);
    s.q.push_back(ik.q);
    s.qd.push_back(qd);
  }
  return s;
}

/// The lifecycle half of a benchmark's device (configure, activate, deactivate).
template <int Dof, int Task>
class BenchDeviceBase : public hal::Device<Dof, Task> {
 public:
  hal::Status configure() override { return hal::Status::kOk; }
  hal::Status activate() override {
    active_ = true;
    return hal::Status::kOk;
  }
  hal::Status deactivate() override {
    active_ = false;
    return hal::Status::kOk;
  }
  bool active() const noexcept override { return active_; }

 private:
  bool active_ = false;
};

/// A device that replays one period (1 s at 1 kHz) of a smooth motion about a
/// reachable configuration, with a sinusoidal handle force of a few newtons.
/// read() copies the next sample; write() keeps the command.
template <RobotModel M>
class ReplayDevice final : public BenchDeviceBase<M::kDof, M::kTaskDim> {
 public:
  using MeasurementT = hal::Measurement<M::kDof, M::kTaskDim>;
  using CommandT = hal::Command<M::kDof>;
  static constexpr std::size_t kSamples = 1000;

  explicit ReplayDevice(const M& m) {
    const auto ik = inverse_kinematics(m, workspace_centre(m));
    const Vector<M::kDof> q0 = ik.q;
    const Vector<M::kTaskDim> x0 = forward_kinematics(m, q0);
    table_.resize(kSamples);
    for (std::size_t k = 0; k < kSamples; ++k) {
      const double ph = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(kSamples);
      // a 5 mm circle (or line) of the handle about x0, mapped through the IK
      Vector<M::kTaskDim> x = x0;
      x[0] += 0.005 * std::sin(ph);
      if (M::kTaskDim > 1) x[1] += 0.005 * (1.0 - std::cos(ph));
      const auto ikk = inverse_kinematics(m, x);
      MeasurementT& s = table_[k];
      s.joint_position = ikk.ok ? ikk.q : q0;
      s.has_force = true;
      for (int i = 0; i < M::kTaskDim; ++i) s.force_sensor[i] = 2.0 * std::sin(ph + i);
      s.device_time_ns = static_cast<std::int64_t>(k) * 1'000'000;
    }
  }
  hal::Status read(MeasurementT& m) noexcept override {
    m = table_[next_];
    next_ = next_ + 1 == kSamples ? 0 : next_ + 1;
    return hal::Status::kOk;
  }
  hal::Status write(const CommandT& c) noexcept override {
    last_ = c;
    return hal::Status::kOk;
  }
  const CommandT& last_command() const noexcept { return last_; }

 private:
  std::vector<MeasurementT> table_;
  std::size_t next_ = 0;
  CommandT last_{};
};

}  // namespace backdrive::bench
