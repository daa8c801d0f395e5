#pragma once
// A simulated robot on a CANopen bus: one SimDrive per joint (node ids and
// scaling from the `hal:` section), backed by the simulated plant of the
// `sim:` section (a SimDevice). backdrive-simdrive runs it on a SocketCAN
// interface; the unit tests run it on the loopback bus.
//
// The plant advances one control cycle per SYNC, in lockstep with the master:
// at each SYNC the drives answer with the state sampled at that SYNC (their
// TPDOs), then the torques the drives apply (the RPDOs received before it,
// ‰ of rated → joint effort by the yaml's scaling) act on the plant for one
// period, and the new state becomes the drives' actual values (6064h, 606Ch,
// 6077h) for the next SYNC. That is the one cycle of latency a drive in
// cyclic synchronous torque mode has; the SimDevice's own latency_ticks is
// set to 0 so that it is not counted twice.
//
// With `hal.ft_sensor` and a bus endpoint for it, the robot plays the F/T
// sensor too (ft_sensor.hpp): at each SYNC, after the drives' TPDOs, the force
// frame (and the torque frame, with torque_id) with the handle force the
// plant's sensor measured at that SYNC (the SimDevice's force_sensor, sensor
// frame), mapped back through `axes` and scaled to counts (clamped to ±32767,
// with the overload bit), and a counter that counts up. A value the plant
// cannot give (a NaN) is sent as 0 with the sensor error bit. Faults for
// tests: drop frames (a counter gap), stop sending (the master's timeout), the
// overload bit.
//
// step() is noexcept and allocation-free.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/ft_sensor.hpp"
#include "backdrive/hal/canopen/sim_drive.hpp"
#include "backdrive/hal/sim/sim_device.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace backdrive::hal::canopen {

template <RobotModel M>
class SimCanRobot {
 public:
  static constexpr int kDof = M::kDof;
  using Sim = sim::SimDevice<M>;

  /// `buses`: one endpoint (or socket) per drive, in joint order. `sensor_bus`: the F/T sensor's
  /// endpoint, played when the config has `hal.ft_sensor` (nullptr: the sensor stays silent).
  /// The SimDevice is configured and activated here.
  SimCanRobot(std::vector<can::CanBus*> buses, const CanHalConfig& cfg, std::unique_ptr<Sim> plant, double period_s,
              can::CanBus* sensor_bus = nullptr)
      : cfg_(cfg), plant_(std::move(plant)), period_s_(period_s), sensor_bus_(cfg.ft_sensor.present ? sensor_bus : nullptr) {
    if (static_cast<int>(cfg_.drives.size()) != kDof || static_cast<int>(buses.size()) != kDof) {
      throw std::invalid_argument("SimCanRobot: " + std::to_string(cfg_.drives.size()) + " drives and " +
                                  std::to_string(buses.size()) + " buses for " + std::to_string(kDof) + " joints");
    }
    if (plant_ == nullptr || !(period_s_ > 0.0)) throw std::invalid_argument("SimCanRobot: a plant and a period > 0");
    if (sensor_bus_ != nullptr) {
      const auto& axes = cfg_.ft_sensor.axes;
      if (static_cast<int>(axes.size()) != M::kTaskDim) {
        throw std::invalid_argument("SimCanRobot: hal.ft_sensor.axes gives " + std::to_string(axes.size()) +
                                    " axes for a task space of " + std::to_string(M::kTaskDim));
      }
    }
    for (int i = 0; i < kDof; ++i) {
      SimDriveOptions o;
      o.node = cfg_.drives[static_cast<std::size_t>(i)].node;
      drives_.push_back(std::make_unique<SimDrive>(*buses[static_cast<std::size_t>(i)], o));
    }
    if (plant_->configure() != Status::kOk || plant_->activate() != Status::kOk) {
      throw std::runtime_error("SimCanRobot: the simulated plant would not start");
    }
    (void)plant_->read(meas_);
    publish_actuals();
  }

  /// Power on every drive (boot-up messages).
  void power_on(double now_s) noexcept {
    for (auto& d : drives_) d->power_on(now_s);
  }

  /// Every drive answers what it received; each SYNC advances the plant one period.
  void step(double now_s) noexcept {
    // The SYNCs seen: the most any operational drive counted (a stopped drive does not freeze the plant).
    std::uint64_t syncs = 0;
    for (auto& d : drives_) {
      d->step(now_s);
      syncs = std::max(syncs, d->syncs());
    }
    if (syncs > syncs_done_ + 1) batched_ += syncs - syncs_done_ - 1;
    while (syncs_done_ < syncs) {
      ++syncs_done_;
      send_sensor_frames();  // the force measured at this SYNC, as the TPDOs carry its joints
      typename Sim::CommandT cmd;
      for (int i = 0; i < kDof; ++i) {
        const auto& d = *drives_[static_cast<std::size_t>(i)];
        cmd.joint_torque[i] = cfg_.drives[static_cast<std::size_t>(i)].joint_effort(d.commanded_torque_per_mille());
      }
      (void)plant_->write(cmd);
      plant_->advance(period_s_);
      (void)plant_->read(meas_);
      publish_actuals();
    }
  }

  SimDrive& drive(int joint) noexcept { return *drives_[static_cast<std::size_t>(joint)]; }
  Sim& plant() noexcept { return *plant_; }
  /// The joints as the plant's sensors last measured them.
  const typename Sim::MeasurementT& measurement() const noexcept { return meas_; }
  /// Plant cycles run (one per SYNC).
  std::uint64_t cycles() const noexcept { return syncs_done_; }
  /// SYNCs that arrived while an earlier one was still waiting: their TPDOs carried
  /// the same state, and the plant ran those cycles back to back. A count of the
  /// simulator falling behind; zero when it keeps up.
  std::uint64_t batched_syncs() const noexcept { return batched_; }

  /// The F/T sensor's faults (tests, backdrive-simdrive --fault): the frames of the next `syncs`
  /// SYNCs are not sent (their counts are used: a gap); every frame stops; the overload bit is set.
  void ft_drop_frames(int syncs) noexcept { ft_drop_ = syncs > 0 ? syncs : 0; }
  void set_ft_silent(bool silent) noexcept { ft_silent_ = silent; }
  void set_ft_saturated(bool saturated) noexcept { ft_saturated_ = saturated; }
  /// The F/T sensor is played (a config with hal.ft_sensor and an endpoint for it).
  bool plays_ft_sensor() const noexcept { return sensor_bus_ != nullptr; }
  /// The F/T frames sent (force and torque frames), and those the faults withheld.
  std::uint64_t ft_frames_sent() const noexcept { return ft_sent_; }
  std::uint64_t ft_frames_withheld() const noexcept { return ft_withheld_; }

 private:
  void publish_actuals() noexcept {
    for (int i = 0; i < kDof; ++i) {
      const DriveScaling& s = cfg_.drives[static_cast<std::size_t>(i)];
      // A drive estimates velocity from its own encoder; here the plant's, in counts/s.
      const double v = meas_.has_joint_velocity ? meas_.joint_velocity[i] : plant_->plant().state().velocity[i];
      const double counts_per_s = s.direction * v / s.joint_per_motor_rev * s.counts_per_rev;
      const double torque_pm = drives_[static_cast<std::size_t>(i)]->commanded_torque_per_mille();
      drives_[static_cast<std::size_t>(i)]->set_actual(
          s.counts(meas_.joint_position[i]),
          static_cast<std::int32_t>(std::isfinite(counts_per_s) ? std::clamp(counts_per_s, -2.1e9, 2.1e9) : 0.0),
          static_cast<std::int16_t>(torque_pm));
    }
  }

  // One SYNC's frames of the F/T sensor: the plant's sensor-frame force through `axes` back to the sensor's axes.
  void send_sensor_frames() noexcept {
    if (sensor_bus_ == nullptr) return;
    const FtSensorConfig& c = cfg_.ft_sensor;
    double raw[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    bool not_a_number = false;
    for (int i = 0; i < M::kTaskDim; ++i) {
      const FtAxis a = c.axes[static_cast<std::size_t>(i)];
      const double v = meas_.has_force ? meas_.force_sensor[i] : 0.0;
      if (!std::isfinite(v)) not_a_number = true;
      raw[a.source] = a.sign * v;
    }
    const int kinds = c.frames_per_cycle();
    for (int k = 0; k < kinds; ++k) {
      FtFrame f;
      bool clamped = false;
      for (int j = 0; j < 3; ++j) f.counts[j] = ft_counts(raw[3 * k + j], k == 0 ? c.counts_per_N : c.counts_per_Nm, clamped);
      f.sequence = ft_sequence_[k]++;
      const bool overload = (clamped && !not_a_number) || ft_saturated_;
      f.status = static_cast<std::uint8_t>((overload ? kFtStatusOverload : 0U) | (not_a_number ? kFtStatusSensorError : 0U));
      if (ft_silent_ || ft_drop_ > 0) {
        ++ft_withheld_;
        continue;
      }
      const std::uint32_t id = k == 0 ? c.force_id : static_cast<std::uint32_t>(c.torque_id);
      if (sensor_bus_->send(encode_ft_frame(id, f)) == can::BusStatus::kOk) ++ft_sent_;
    }
    if (ft_drop_ > 0 && !ft_silent_) --ft_drop_;
  }

  CanHalConfig cfg_;
  std::unique_ptr<Sim> plant_;
  double period_s_;
  can::CanBus* sensor_bus_ = nullptr;
  std::uint8_t ft_sequence_[2] = {0, 0};
  int ft_drop_ = 0;
  bool ft_silent_ = false, ft_saturated_ = false;
  std::uint64_t ft_sent_ = 0, ft_withheld_ = 0;
  std::vector<std::unique_ptr<SimDrive>> drives_;
  typename Sim::MeasurementT meas_;
  std::uint64_t syncs_done_ = 0;
  std::uint64_t batched_ = 0;
};

}  // namespace backdrive::hal::canopen
