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
// step() is noexcept and allocation-free.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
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

  /// `buses`: one endpoint (or socket) per drive, in joint order. The SimDevice is configured and activated here.
  SimCanRobot(std::vector<can::CanBus*> buses, const CanHalConfig& cfg, std::unique_ptr<Sim> plant, double period_s)
      : cfg_(cfg), plant_(std::move(plant)), period_s_(period_s) {
    if (static_cast<int>(cfg_.drives.size()) != kDof || static_cast<int>(buses.size()) != kDof) {
      throw std::invalid_argument("SimCanRobot: " + std::to_string(cfg_.drives.size()) + " drives and " +
                                  std::to_string(buses.size()) + " buses for " + std::to_string(kDof) + " joints");
    }
    if (plant_ == nullptr || !(period_s_ > 0.0)) throw std::invalid_argument("SimCanRobot: a plant and a period > 0");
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

  CanHalConfig cfg_;
  std::unique_ptr<Sim> plant_;
  double period_s_;
  std::vector<std::unique_ptr<SimDrive>> drives_;
  typename Sim::MeasurementT meas_;
  std::uint64_t syncs_done_ = 0;
  std::uint64_t batched_ = 0;
};

}  // namespace backdrive::hal::canopen
