#pragma once
// The robot's device on a CANopen bus (issue 11): one DriveMaster per joint
// behind the core Device interface, so the one tick drives a real robot
// exactly as it drives the simulated one.
//
//   construct   the `hal:` section's drives must match the robot's joints, and
//               the cyclic frames must fit the cycle (the bus-load check,
//               with the numbers in the error)
//   activate()  the bring-up of every drive at once (drive_master.hpp),
//               paced by the cycle: RPDOs and a SYNC each cycle. It ends when
//               every drive is operation enabled, or fails on the first drive
//               that fails, stops every other one (disable voltage) and says
//               which drive, which step and why (status_text()); the
//               stop is the disable RPDOs, a SYNC and NMT pre-operational.
//   read()      every frame waiting, offered to every drive; the timeouts; the
//               joints' position and velocity from the TPDOs, scaled by the
//               yaml; with `hal.ft_sensor`, the handle's force from the
//               sensor's frames (ft_sensor.hpp). A drive's fault (a lost
//               heartbeat, an EMCY, a lost PDO, a drive that left operation
//               enabled), a bus-off error frame
//               or a failed send is kError on the tick it is seen, with its
//               text; it stays kError, and every drive's torque goes off. So
//               is the F/T sensor's fault: no fresh frame within its timeout
//               after a SYNC, or its overload or error bit.
//   write()     each drive's RPDO1 (controlword and target torque, ‰ of
//               rated, from the joint torque by the yaml's scaling), then SYNC:
//               the drives apply the torque and answer with their TPDOs,
//               which the next read() takes (one tick of command latency).
//   deactivate() disable voltage to every drive, a SYNC, and NMT
//               pre-operational (which disables them too: the bring-up wrote
//               6007h = 2).
//
// read and write are noexcept, allocation-free and lock-free; their only I/O
// is the bus's. The clock is an interface so that the unit tests can run
// the simulated drives as time passes (a test's clock steps them).

#include "backdrive/config/error.hpp"
#include "backdrive/device.hpp"
#include "backdrive/hal/can/bus_load.hpp"
#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/can/error_frame.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/cia301.hpp"
#include "backdrive/hal/canopen/drive_master.hpp"
#include "backdrive/hal/canopen/ft_sensor.hpp"
#include "backdrive/hal/canopen/pdo.hpp"

#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::hal::canopen {

/// Time for the CAN device: monotonic seconds, and a wait (bring-up only).
class CanClock {
 public:
  virtual ~CanClock() = default;
  virtual double now_s() noexcept = 0;
  /// Outside the loop: let `seconds` pass.
  virtual void wait_s(double seconds) noexcept = 0;
};

/// CLOCK_MONOTONIC.
class MonotonicCanClock final : public CanClock {
 public:
  double now_s() noexcept override {
    ::timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  void wait_s(double seconds) noexcept override {
    if (!(seconds > 0.0)) return;
    ::timespec ts{};
    ts.tv_sec = static_cast<time_t>(seconds);
    ts.tv_nsec = static_cast<long>((seconds - static_cast<double>(ts.tv_sec)) * 1e9);
    while (::nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
  }
};

/// The frames one control cycle puts on the bus for `drives` drives: a SYNC,
/// each drive's RPDO1 (4 bytes), TPDO1 (8) and TPDO2 (4), and the worst
/// cycle's heartbeats (every drive's in the same cycle, 1 byte each); and
/// `ft_sensor_frames` frames of an F/T sensor (8 bytes each, ft_sensor.hpp).
inline can::CycleTraffic cyclic_traffic(int drives, int ft_sensor_frames = 0) noexcept {
  can::CycleTraffic t;
  t.frames[0] += 1;  // SYNC
  for (const PdoLayout& p : kCyclicTorquePdos) t.frames[p.bytes()] += drives;  // pdo.hpp's layout
  t.frames[1] += drives;  // heartbeats
  t.frames[kFtFrameBytes] += ft_sensor_frames;
  return t;
}

template <int Dof, int TaskDim>
class CanopenDevice final : public Device<Dof, TaskDim> {
 public:
  using MeasurementT = Measurement<Dof, TaskDim>;
  using CommandT = Command<Dof>;

  /// Throws ConfigError when the drives do not match the joints, the F/T sensor's axes the task
  /// space, or the cycle's frames do not fit the bus.
  CanopenDevice(can::CanBus& bus, const CanHalConfig& config, double cycle_s, CanClock& clock)
      : bus_(bus), cfg_(config), cycle_s_(cycle_s), clock_(clock) {
    if (static_cast<int>(cfg_.drives.size()) != Dof) {
      throw ConfigError(cfg_.file, "hal.drives",
                        "gives " + std::to_string(cfg_.drives.size()) + " drives; the robot has " +
                            std::to_string(Dof) + " joints (one drive per joint, in joint order)");
    }
    if (!(cycle_s_ > 0.0)) throw ConfigError(cfg_.file, "loop.rate_hz", "the control cycle must be > 0 s");
    const int sensor_frames = cfg_.ft_sensor.frames_per_cycle();
    if (cfg_.ft_sensor.present) {
      if (static_cast<int>(cfg_.ft_sensor.axes.size()) != TaskDim) {
        throw ConfigError(cfg_.file, "hal.ft_sensor.axes",
                          "gives " + std::to_string(cfg_.ft_sensor.axes.size()) + " axes; the robot's task space has " +
                              std::to_string(TaskDim) + " components (one sensor axis per component, in order)");
      }
      sensor_.emplace(cfg_.ft_sensor);
    }
    load_ = can::cycle_load(cyclic_traffic(Dof, sensor_frames), cfg_.bitrate, cycle_s_, cfg_.max_bus_load);
    if (!load_.fits) {
      char msg[600];
      std::snprintf(msg, sizeof msg,
                    "%d drives%s at %.0f Hz on one classic bus at %.0f kbit/s: the cyclic frames take %.0f us of "
                    "each %.0f us cycle in the worst case (%.0f %%, %.0f us without stuffing), above max_bus_load "
                    "%.0f %%. Options: a lower loop rate, CAN FD, the drives on two buses, or fewer frames per cycle "
                    "(docs/can.md, Bus load)",
                    Dof,
                    sensor_frames == 0 ? "" : (sensor_frames == 1 ? " and the F/T sensor's frame" : " and the F/T sensor's 2 frames"),
                    1.0 / cycle_s_, cfg_.bitrate / 1e3, 1e6 * load_.worst_case_s, 1e6 * cycle_s_,
                    100.0 * load_.worst_case_fraction, 1e6 * load_.nominal_s, 100.0 * cfg_.max_bus_load);
      throw ConfigError(cfg_.file, "hal.drives", msg);
    }
    for (const DriveScaling& d : cfg_.drives) {
      DriveMasterConfig m;
      m.node = d.node;
      m.sdo_timeout_s = cfg_.sdo_timeout_s;
      m.bootup_timeout_s = cfg_.bootup_timeout_s;
      m.enable_timeout_s = cfg_.enable_timeout_s;
      m.heartbeat_ms = cfg_.heartbeat_ms;
      m.heartbeat_timeout_s = cfg_.heartbeat_timeout_s;
      m.pdo_timeout_s = cfg_.pdo_timeout_s;
      m.max_torque_per_mille = d.max_torque_per_mille;
      m.reset_faults_at_bring_up = cfg_.reset_faults_at_bring_up;
      drives_.push_back(std::make_unique<DriveMaster>(bus_, m));
    }
  }

  Status configure() override { return Status::kOk; }

  Status activate() override {
    text_[0] = '\0';
    active_ = false;
    stopped_ = false;
    bus_errors_ = {};
    if (sensor_) sensor_->restart();
    const double t0 = clock_.now_s();
    for (auto& d : drives_) d->begin(t0);
    // Every step's own timeout ends the bring-up well before this bound; it guards the loop itself.
    // (each SDO step, and each segment of 1008h, may take up to its timeout)
    const double sdo_steps = detail::bring_up_sdo_steps() + static_cast<double>(SdoClient::kMaxData) / 7.0 + 1.0;
    const double bound_s = cfg_.bootup_timeout_s + sdo_steps * cfg_.sdo_timeout_s + 1.0 + cfg_.enable_timeout_s + 1.0;
    for (;;) {
      const double now = clock_.now_s();
      if (drain(now) != can::BusStatus::kOk) {
        set_text("CANopen bring-up: the bus failed (%s); every drive is told to disable", interface_state());
        shutdown(now, "stopped: the bus failed during bring-up");
        return Status::kError;
      }
      int ready = 0;
      for (auto& d : drives_) {
        d->poll(now);
        if (d->phase() == DriveMaster::Phase::kFailed || d->phase() == DriveMaster::Phase::kFault) {
          set_text("CANopen bring-up failed: %s; every drive is told to disable", d->text());
          shutdown(now, "stopped: another drive failed its bring-up");
          return Status::kError;
        }
        if (d->operational()) ++ready;
      }
      if (ready == Dof) {
        active_ = true;
        return Status::kOk;
      }
      if (now - t0 > bound_s) {
        set_text("CANopen bring-up did not finish within %.1f s; every drive is told to disable", bound_s);
        shutdown(now, "stopped: the bring-up ran out of time");
        return Status::kError;
      }
      for (auto& d : drives_) (void)d->write_cycle(0);
      send_sync(now);
      clock_.wait_s(cycle_s_);
    }
  }

  Status deactivate() override {
    shutdown(clock_.now_s(), "stopped: the device was deactivated");
    active_ = false;
    return Status::kOk;
  }

  Status read(MeasurementT& out) noexcept override {
    const double now = clock_.now_s();
    out.device_time_ns = static_cast<std::int64_t>(now * 1e9);
    if (drain(now) != can::BusStatus::kOk && text_[0] == '\0') {
      set_text("CAN bus error on %s (the interface failed or went down)", interface_state());
    }
    for (int i = 0; i < Dof; ++i) {
      DriveMaster& d = *drives_[static_cast<std::size_t>(i)];
      d.poll(now);
      if (!d.operational() && text_[0] == '\0' && active_) set_text("%s", d.text()[0] != '\0' ? d.text() : "a drive is not operational");
      const DriveScaling& s = cfg_.drives[static_cast<std::size_t>(i)];
      out.joint_position[i] = s.joint_position(d.position());
      out.joint_velocity[i] = s.joint_velocity(d.velocity());
      out.motor_torque[i] = s.joint_effort(static_cast<double>(d.torque_actual()));
    }
    out.has_joint_velocity = true;
    bool sensor_fault = false;
    if (sensor_) {
      // The sensor's own frame; a mount turned against the task axes is `axes` (a fixed rotation in 90° steps).
      sensor_->task_force(out.force_sensor);
      out.rotation_world_sensor.setIdentity();
      out.has_force = true;
      char why[sizeof text_];
      if (active_ && text_[0] == '\0' && !sensor_->check(now, why, sizeof why)) {
        set_text("%s", why);
        sensor_fault = true;
      }
    } else {
      out.force_sensor.setZero();
      out.has_force = false;
    }
    if (text_[0] != '\0' && active_ && !stopped_) {
      // One drive lost is the robot lost: every drive's torque goes off (this tick's write sends the SYNC).
      stop_all(now, sensor_fault ? "stopped: the F/T sensor faulted" : "stopped: another drive faulted");
      stopped_ = true;
    }
    return (active_ && text_[0] == '\0') ? Status::kOk : Status::kError;
  }

  Status write(const CommandT& cmd) noexcept override {
    if (!active_) return Status::kOk;  // not active: nothing is sent, the drives stay disabled
    bool ok = true;
    for (int i = 0; i < Dof; ++i) {
      const std::int16_t pm = cfg_.drives[static_cast<std::size_t>(i)].per_mille(cmd.joint_torque[i]);
      ok = drives_[static_cast<std::size_t>(i)]->write_cycle(pm) == can::BusStatus::kOk && ok;
    }
    ok = send_sync(clock_.now_s()) && ok;
    if (!ok) {
      ++send_failures_;
      if (text_[0] == '\0') {
        set_text("CAN send failed on %s: %s", interface_state(),
                 bus_errors_.bus_off ? "bus-off" : "the transmit queue is full or the interface failed");
      }
    }
    return ok ? Status::kOk : Status::kError;
  }

  bool active() const noexcept override { return active_; }
  const char* status_text() const noexcept override { return text_; }

  /// The cycle's frames on the bus (the bus-load check's numbers).
  const can::CycleLoad& bus_load() const noexcept { return load_; }
  const DriveMaster& drive(int joint) const noexcept { return *drives_[static_cast<std::size_t>(joint)]; }
  const can::CanBus& bus() const noexcept { return bus_; }
  /// The bus's state from its error frames (bus-off, error passive, counts).
  const can::BusErrorState& bus_errors() const noexcept { return bus_errors_; }
  /// Frames received.
  std::uint64_t frames_received() const noexcept { return frames_received_; }
  /// Frames received that no drive's master took (another node's, or garbage): counted, ignored.
  std::uint64_t foreign_frames() const noexcept { return foreign_frames_; }
  /// write() calls in which a frame could not be sent (a full transmit queue or a bus error).
  std::uint64_t send_failures() const noexcept { return send_failures_; }
  /// The F/T sensor of `hal.ft_sensor`, or nullptr.
  const FtSensorReceiver* ft_sensor() const noexcept { return sensor_ ? &*sensor_ : nullptr; }
  /// The F/T sensor's frames taken (0 without one).
  std::uint64_t sensor_frames() const noexcept { return sensor_ ? sensor_->frames() : 0; }
  /// The F/T sensor's frames its sequence counter says were lost.
  std::uint64_t sensor_lost_frames() const noexcept { return sensor_ ? sensor_->lost_frames() : 0; }
  /// The F/T sensor's frames that repeated its last counter (ignored).
  std::uint64_t sensor_duplicate_frames() const noexcept { return sensor_ ? sensor_->duplicate_frames() : 0; }

 private:
  // Everything waiting on the bus, offered to every drive (each ignores the others' frames).
  can::BusStatus drain(double now) noexcept {
    can::Frame f{};
    for (int n = 0; n < kMaxFramesPerDrain; ++n) {
      const can::BusStatus s = bus_.receive(f);
      if (s == can::BusStatus::kEmpty) return can::BusStatus::kOk;
      if (s != can::BusStatus::kOk) return s;
      ++frames_received_;
      if (can::is_error_frame(f)) {  // the controller's own report (SocketCAN error frames)
        bus_errors_.apply(can::decode_error_frame(f));
        if (bus_errors_.bus_off && text_[0] == '\0') set_text("CAN bus-off on %s (error frame)", interface_state());
        continue;
      }
      if (sensor_ && sensor_->on_frame(f, now)) continue;  // the F/T sensor's frame
      bool claimed = false;
      for (auto& d : drives_) claimed = d->on_frame(f, now) || claimed;
      if (!claimed) ++foreign_frames_;
    }
    return can::BusStatus::kOk;  // the rest waits for the next tick
  }
  // SYNC: the drives apply their RPDOs and each owes a TPDO1.
  bool send_sync(double now) noexcept {
    const bool sent = bus_.send(sync_frame()) == can::BusStatus::kOk;
    if (sent) {
      for (auto& d : drives_) d->note_sync(now);
      if (sensor_) sensor_->note_sync(now);
    }
    return sent;
  }
  // Every drive disabled, and told so in a way a real drive acts on: the disable
  // RPDOs, the SYNC that applies them, and NMT pre-operational (6007h = 2 then
  // disables voltage too).
  void shutdown(double now, const char* why) noexcept {
    stop_all(now, why);
    (void)bus_.send(sync_frame());
    for (auto& d : drives_) (void)bus_.send(nmt_frame(NmtCommand::kEnterPreOperational, d->node()));
  }
  void stop_all(double now, const char* why) noexcept {
    for (auto& d : drives_) d->stop(now, why);
  }
  const char* interface_state() const noexcept { return cfg_.can_interface.c_str(); }
  // A text longer than the buffer is cut, by design (a drive's own text is up to as long as this one).
  template <class... A>
  void set_text(const char* fmt, A... args) noexcept {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-truncation"
    std::snprintf(text_, sizeof text_, fmt, args...);
#pragma GCC diagnostic pop
  }

  // A flood (cangen) cannot hold a tick: at most this many frames are taken per read.
  static constexpr int kMaxFramesPerDrain = 256;

  can::CanBus& bus_;
  CanHalConfig cfg_;
  double cycle_s_;
  CanClock& clock_;
  can::CycleLoad load_;
  std::vector<std::unique_ptr<DriveMaster>> drives_;
  std::optional<FtSensorReceiver> sensor_;
  bool active_ = false;
  bool stopped_ = false;  // every drive stopped after a fault in operation
  can::BusErrorState bus_errors_;
  std::uint64_t frames_received_ = 0, foreign_frames_ = 0, send_failures_ = 0;
  char text_[384] = {};  // a drive's text (256) and the device's words around it
};

}  // namespace backdrive::hal::canopen
