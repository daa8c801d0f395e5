#pragma once
// SimDevice: the simulated robot behind the Device interface.
//
// It owns a Plant (the robot's dynamics with its own parameters), an
// Environment (what holds the handle), the sensor models, a seeded RNG and a
// scripted fault schedule. Nothing advances by itself: the caller advances the
// simulation by one tick with advance(dt). Per control tick the loop calls
//
//     read(m)  ->  (estimate, control, safety)  ->  write(cmd)  ->  advance(dt)
//
// in both --fast mode (no sleeping) and real-time mode (the loop sleeps to its
// absolute schedule between ticks; the simulation still advances by the
// nominal period per tick, so both modes compute the same trajectory).
//
// Timing and latency (latency_ticks = L, default 1; measurement_delay_ticks = D,
// default 0). Tick k is the interval [t_k, t_k+1], t_k = k·period:
//   - read() at tick k returns the measurement sampled at the end of tick
//     k−1−D (D = 0: the state at t_k); device_time_ns is that sample's time,
//     advancing by round(dt·1e9) per advance().
//   - the torque written at tick k reaches the amplifier during tick k+L: with
//     L = 1 it is applied while the plant integrates [t_k+1, t_k+2]. (L = 0: it
//     is applied during the advance() that follows the write.)
// So the default round trip command -> measured response is one tick.
//
// Lifecycle: configure() (re)starts the simulation at t = 0 from the initial
// state and seeds everything; activate() enables the amplifiers; deactivate()
// cuts them. A device that is not active applies zero torque whatever it is
// asked: commands written while inactive are discarded, and the plant's
// amplifiers are disabled (τ_motor = 0 at once). A non-finite command is
// refused (zero torque applied, write returns kError). Faults: see faults.hpp.
//
// read(), write() and advance() are noexcept and allocate nothing.

#include "backdrive/device.hpp"
#include "backdrive/hal/sim/environment.hpp"
#include "backdrive/hal/sim/faults.hpp"
#include "backdrive/hal/sim/plant.hpp"
#include "backdrive/hal/sim/random.hpp"
#include "backdrive/hal/sim/sensors.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/shipped.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

namespace backdrive::hal::sim {

/// Everything a SimDevice needs besides the model and the environment.
template <int Dof, int TaskDim>
struct SimDeviceParams {
  static constexpr int kMaxDelayTicks = 32;
  PlantParams<Dof> plant{};
  EncoderParams<Dof> encoder{};
  ForceSensorParams<TaskDim> force_sensor{};
  HandleEncoderParams<TaskDim> handle_encoder{};
  int latency_ticks = 1;            // command path, 0..kMaxDelayTicks
  int measurement_delay_ticks = 0;  // extra measurement age, 0..kMaxDelayTicks
  std::uint64_t seed = 1;
  JointState<Dof> initial_state{};
  std::vector<FaultEvent> faults;
};

/// `PlantT`: the plant behind the device (default: the rigid-body Plant<M> of the
/// robot model; TwoMassPlant for a compliant transmission). M gives the
/// dimensions and, for the default plant, the plant's own model.
template <RobotModel M, class PlantT = Plant<M>>
class SimDevice final : public Device<M::kDof, M::kTaskDim> {
 public:
  static constexpr int kDof = M::kDof;
  static constexpr int kTaskDim = M::kTaskDim;
  using Params = SimDeviceParams<kDof, kTaskDim>;
  using Base = Device<kDof, kTaskDim>;
  using MeasurementT = typename Base::MeasurementT;
  using CommandT = typename Base::CommandT;
  using VecQ = Vector<kDof>;
  using VecX = Vector<kTaskDim>;
  using EnvironmentT = Environment<kTaskDim>;

  /// `env` null: free space. Throws std::invalid_argument on out-of-range delays.
  SimDevice(const M& plant_model, Params params, std::unique_ptr<EnvironmentT> env = nullptr)
    requires std::same_as<PlantT, Plant<M>>
      : params_(std::move(params)), plant_(plant_model, params_.plant), force_sensor_(params_.force_sensor) {
    init(std::move(env));
  }
  /// Around a plant built by the caller (its PlantParams are the plant's own).
  SimDevice(PlantT plant, Params params, std::unique_ptr<EnvironmentT> env = nullptr)
      : params_(std::move(params)), plant_(std::move(plant)), force_sensor_(params_.force_sensor) {
    init(std::move(env));
  }

 private:
  void init(std::unique_ptr<EnvironmentT> env) {
    if (params_.latency_ticks < 0 || params_.latency_ticks > Params::kMaxDelayTicks ||
        params_.measurement_delay_ticks < 0 || params_.measurement_delay_ticks > Params::kMaxDelayTicks) {
      throw std::invalid_argument("sim latency ticks out of range");
    }
    env_ = env ? std::move(env) : std::make_unique<FreeSpace<kTaskDim>>();
    fired_read_.assign(params_.faults.size(), kNotFired);
    fired_plant_.assign(params_.faults.size(), kNotFired);
    restart();
  }

 public:
  // --- Device lifecycle (outside the loop)
  Status configure() override {
    if (active_) return Status::kError;
    restart();
    configured_ = true;
    return Status::kOk;
  }
  Status activate() override {
    if (!configured_) return Status::kError;
    clear_commands();
    active_ = true;
    return Status::kOk;
  }
  Status deactivate() override {
    active_ = false;
    clear_commands();
    plant_.set_amplifier_enabled(false);
    return Status::kOk;
  }
  bool active() const noexcept override { return active_; }

  // --- inside the loop
  Status read(MeasurementT& out) noexcept override {
    if (!configured_) return Status::kError;
    const Sample& s = samples_[index_back(sample_head_, params_.measurement_delay_ticks)];
    const std::int64_t t_ns = s.time_ns;

    if (have_last_ && fault_active_kind(FaultKind::kMissedTick, t_ns, fired_read_)) {
      out = last_out_;  // the exchange is lost: stale measurement, same timestamp
      drop_next_write_ = true;
      return last_status_;
    }

    MeasurementT m;
    m.device_time_ns = t_ns;
    m.joint_position = s.position;
    m.joint_velocity = s.velocity;
    m.has_joint_velocity = params_.encoder.measure_velocity;
    m.motor_torque = s.motor_torque;
    m.force_sensor = s.force_sensor;
    m.rotation_world_sensor = params_.force_sensor.rotation_world_sensor;
    m.has_force = params_.force_sensor.enabled;
    m.estop_pressed = s.estop;
    m.has_handle_position = params_.handle_encoder.enabled;
    if (m.has_handle_position) m.handle_position = s.handle_position;
    if (!m.has_force) m.force_sensor.setZero();

    std::array<bool, kDof> dropout{};
    for (std::size_t i = 0; i < params_.faults.size(); ++i) {
      const FaultEvent& e = params_.faults[i];
      if (!active_at(i, t_ns, fired_read_)) continue;
      switch (e.kind) {
        case FaultKind::kEncoderDropout:
          for (int j = 0; j < kDof; ++j) {
            if (e.joint < 0 || e.joint == j) dropout[static_cast<std::size_t>(j)] = true;
          }
          break;
        case FaultKind::kEncoderStuck:
          for (int j = 0; j < kDof; ++j) {
            if (e.joint < 0 || e.joint == j) m.joint_position(j) = e.value;
          }
          break;
        case FaultKind::kPositionNaN:
          for (int j = 0; j < kDof; ++j) {
            if (e.joint < 0 || e.joint == j) m.joint_position(j) = std::numeric_limits<double>::quiet_NaN();
          }
          break;
        case FaultKind::kForceSpike:
          for (int a = 0; a < kTaskDim; ++a) {
            if (e.joint < 0 || e.joint == a) m.force_sensor(a) += e.value;
          }
          break;
        case FaultKind::kForceNaN:
          for (int a = 0; a < kTaskDim; ++a) {
            if (e.joint < 0 || e.joint == a) m.force_sensor(a) = std::numeric_limits<double>::quiet_NaN();
          }
          break;
        case FaultKind::kEstop:
          m.estop_pressed = true;
          break;
        case FaultKind::kMissedTick:
          break;
      }
    }
    for (int j = 0; j < kDof; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      if (dropout[ju]) {
        if (!frozen_[ju]) {  // freeze at the last reading before the dropout
          frozen_[ju] = true;
          frozen_position_(j) = have_last_ ? last_out_.joint_position(j) : m.joint_position(j);
          frozen_velocity_(j) = have_last_ ? last_out_.joint_velocity(j) : m.joint_velocity(j);
        }
        m.joint_position(j) = frozen_position_(j);
        m.joint_velocity(j) = frozen_velocity_(j);
      } else {
        frozen_[ju] = false;
      }
    }

    out = m;
    last_out_ = m;
    have_last_ = true;
    last_status_ = m.estop_pressed ? Status::kDeactivate : Status::kOk;
    return last_status_;
  }

  Status write(const CommandT& cmd) noexcept override {
    if (drop_next_write_) {  // missed tick: this command never reaches the device
      drop_next_write_ = false;
      return Status::kOk;
    }
    if (!active_) {
      pending_ = VecQ::Zero();
      return Status::kOk;
    }
    if (!cmd.joint_torque.allFinite()) {
      pending_ = VecQ::Zero();
      return Status::kError;
    }
    pending_ = cmd.joint_torque;
    return Status::kOk;
  }

  /// Steps plant and environment through one tick of length dt [s] (the
  /// nominal control period), then samples the sensors.
  void advance(double dt) noexcept {
    if (!(dt > 0.0)) return;
    cmd_head_ = (cmd_head_ + 1) % kRing;
    commands_[cmd_head_] = pending_;
    const VecQ& delayed = commands_[index_back(cmd_head_, params_.latency_ticks)];
    const bool estop = fault_active_kind(FaultKind::kEstop, time_ns_, fired_plant_);
    const bool enabled = active_ && !estop;
    plant_.set_amplifier_enabled(enabled);
    applied_ = enabled ? delayed : VecQ::Zero();
    plant_.step(applied_, *env_, time_s(), dt);
    time_ns_ += static_cast<std::int64_t>(std::llround(dt * 1e9));
    ++ticks_;
    take_sample(dt);
  }

  // --- outside the loop
  /// Replaces the environment (reset with the device's environment seed).
  void set_environment(std::unique_ptr<EnvironmentT> env) {
    env_ = env ? std::move(env) : std::make_unique<FreeSpace<kTaskDim>>();
    env_->reset(derive_seed(params_.seed, kEnvStream));
  }
  /// Initial state used by the next configure().
  void set_initial_state(const JointState<kDof>& s) { params_.initial_state = s; }
  void set_seed(std::uint64_t seed) { params_.seed = seed; }

  /// Forwards the task stage's target to the environment (ActivePatient reaches for it). RT-safe.
  void set_task_target(const VecX& target_world) noexcept override { env_->set_target(target_world, time_s()); }
  /// The configured command latency (sim.latency_ticks).
  int command_latency_ticks() const noexcept override { return params_.latency_ticks; }

  // --- inspection (ground truth, for tests, experiments and telemetry)
  const PlantT& plant() const noexcept { return plant_; }
  EnvironmentT& environment() noexcept { return *env_; }
  const EnvironmentT& environment() const noexcept { return *env_; }
  /// Simulated time [s] = device time of the newest sample.
  double time_s() const noexcept { return static_cast<double>(time_ns_) * 1e-9; }
  std::int64_t device_time_ns() const noexcept { return time_ns_; }
  std::uint64_t ticks() const noexcept { return ticks_; }
  /// Torque that reached the amplifier (before saturation) in the last advance.
  const VecQ& applied_command() const noexcept { return applied_; }
  const Params& params() const noexcept { return params_; }
  bool configured() const noexcept { return configured_; }

 private:
  static constexpr int kRing = Params::kMaxDelayTicks + 1;
  static constexpr std::int64_t kNotFired = std::numeric_limits<std::int64_t>::min();
  static constexpr std::uint64_t kEnvStream = 1;
  static constexpr std::uint64_t kSensorStream = 2;

  struct Sample {
    std::int64_t time_ns = 0;
    VecQ position = VecQ::Zero();
    VecQ velocity = VecQ::Zero();
    VecQ motor_torque = VecQ::Zero();
    VecX force_sensor = VecX::Zero();
    VecX handle_position = VecX::Zero();
    bool estop = false;
  };

  static int index_back(int head, int back) noexcept { return ((head - back) % kRing + kRing) % kRing; }

  void restart() {
    plant_.reset(params_.initial_state);
    plant_.set_amplifier_enabled(false);
    env_->reset(derive_seed(params_.seed, kEnvStream));
    rng_.seed(derive_seed(params_.seed, kSensorStream));
    force_sensor_.reset();
    std::fill(fired_read_.begin(), fired_read_.end(), kNotFired);
    std::fill(fired_plant_.begin(), fired_plant_.end(), kNotFired);
    time_ns_ = 0;
    ticks_ = 0;
    active_ = false;
    have_last_ = false;
    drop_next_write_ = false;
    last_status_ = Status::kOk;
    for (auto& f : frozen_) f = false;
    frozen_position_.setZero();
    frozen_velocity_.setZero();
    clear_commands();
    applied_ = VecQ::Zero();
    // The t = 0 sample: the environment's force at the initial handle state.
    const VecX f0 = env_->force_world(0.0, plant_.handle());
    Sample s0 = make_sample(f0, 0.0);
    for (auto& s : samples_) s = s0;
    sample_head_ = 0;
  }

  void clear_commands() noexcept {
    pending_ = VecQ::Zero();
    for (auto& c : commands_) c = VecQ::Zero();
    cmd_head_ = 0;
  }

  Sample make_sample(const VecX& force_world, double dt) noexcept {
    Sample s;
    s.time_ns = time_ns_;
    const JointState<kDof>& x = plant_.state();
    s.position = quantize<kDof>(x.position, params_.encoder.quantum);
    s.velocity = x.velocity;
    if (params_.encoder.measure_velocity) {
      for (int i = 0; i < kDof; ++i) {
        if (params_.encoder.velocity_noise_std(i) > 0.0) s.velocity(i) += params_.encoder.velocity_noise_std(i) * rng_.gaussian();
      }
    } else {
      s.velocity.setZero();
    }
    s.motor_torque = plant_.motor_torque();
    if (params_.handle_encoder.enabled) {
      s.handle_position = quantize<kTaskDim>(plant_.handle().position, params_.handle_encoder.quantum);
    }
    s.force_sensor = params_.force_sensor.enabled ? force_sensor_.sample(force_world, dt, rng_) : VecX::Zero();
    s.estop = fault_active_kind(FaultKind::kEstop, time_ns_, fired_plant_);
    return s;
  }

  void take_sample(double dt) noexcept {
    const Sample s = make_sample(plant_.last_force_env_world(), dt);
    sample_head_ = (sample_head_ + 1) % kRing;
    samples_[sample_head_] = s;
  }

  // Event i active on the sample at t_ns; one-tick events latch the sample they fired on.
  bool active_at(std::size_t i, std::int64_t t_ns, std::vector<std::int64_t>& fired) const noexcept {
    const FaultEvent& e = params_.faults[i];
    const double t = static_cast<double>(t_ns) * 1e-9;
    constexpr double eps = 1e-12;
    if (e.t_end > e.t_start) return t >= e.t_start - eps && t < e.t_end - eps;
    if (fired[i] != kNotFired) return fired[i] == t_ns;
    if (t >= e.t_start - eps) {
      fired[i] = t_ns;
      return true;
    }
    return false;
  }
  bool fault_active_kind(FaultKind k, std::int64_t t_ns, std::vector<std::int64_t>& fired) const noexcept {
    bool any = false;
    for (std::size_t i = 0; i < params_.faults.size(); ++i) {
      if (params_.faults[i].kind == k && active_at(i, t_ns, fired)) any = true;
    }
    return any;
  }

  Params params_;
  PlantT plant_;
  std::unique_ptr<EnvironmentT> env_;
  ForceSensor<kTaskDim> force_sensor_;
  SimRng rng_;
  std::vector<std::int64_t> fired_read_;
  std::vector<std::int64_t> fired_plant_;

  std::array<VecQ, kRing> commands_{};
  int cmd_head_ = 0;
  VecQ pending_ = VecQ::Zero();
  VecQ applied_ = VecQ::Zero();
  std::array<Sample, kRing> samples_{};
  int sample_head_ = 0;

  std::int64_t time_ns_ = 0;
  std::uint64_t ticks_ = 0;
  bool configured_ = false;
  bool active_ = false;
  bool drop_next_write_ = false;
  bool have_last_ = false;
  MeasurementT last_out_{};
  Status last_status_ = Status::kOk;
  std::array<bool, kDof> frozen_{};
  VecQ frozen_position_ = VecQ::Zero();
  VecQ frozen_velocity_ = VecQ::Zero();
};

// Compiled once in libbackdrive for the shipped models (robots/shipped.hpp).
#define BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(EXT, M) EXT template class SimDevice<M>;
BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(BACKDRIVE_HAL_INSTANCES_SIM_DEVICE, extern)

}  // namespace backdrive::hal::sim
