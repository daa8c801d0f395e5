#pragma once
// A force/torque sensor on the drives' CAN bus (issue 11): its frames, the
// check of their sequence counter, and the receiver the CAN device holds
// (canopen_device.hpp). The yaml is `hal.ft_sensor` (can_hal_config.hpp).
//
// CAN F/T sensors differ (ATI's CAN interface, Bota, Schunk); backdrive reads
// one fixed layout, which a sensor is set to or a small gateway produces
// (docs/can.md, "F/T sensor on CAN"). Every frame is a classic data frame with
// an 11-bit identifier and exactly 8 bytes:
//
//   byte 0-1  X  int16, little-endian, counts (Fx in the force frame, Tx in the torque frame)
//   byte 2-3  Y  int16
//   byte 4-5  Z  int16
//   byte 6    sequence counter: +1 per frame sent, modulo 256 (each frame kind its own)
//   byte 7    status: bit 0 overload (a saturated gauge: the values are not trusted),
//             bit 1 sensor error (the sensor's own fault); bits 2-7 reserved, ignored
//
// The force frame (force_id) carries Fx Fy Fz, scaled by counts_per_N; a 6-axis
// sensor adds the torque frame (torque_id), Tx Ty Tz by counts_per_Nm. The
// sensor sends them on every SYNC, after it (synchronous, like a TPDO).
//
// The receiver's checks, each counted, the faults a kError of the device:
//   - a frame with the sensor's identifier but not 8 data bytes (or a remote
//     frame) is not the sensor's: not taken, counted as malformed;
//   - the counter: a gap of n counts n lost frames (255 → 0 is no gap); a
//     repeat is a duplicate, counted and ignored (a frozen sender repeats);
//   - a SYNC not answered by a fresh frame within timeout_s is a fault ("no
//     frame for 12 ms (timeout 10 ms)"): lost frames running longer than the
//     timeout are that fault;
//   - the overload or sensor error bit is a fault (the force is not trusted).
// Everything here is noexcept and allocation-free but the receiver's
// constructor.

#include "backdrive/hal/can/can_bus.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/types.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

namespace backdrive::hal::canopen {

inline constexpr int kFtFrameBytes = 8;
inline constexpr std::uint8_t kFtStatusOverload = 0x01;
inline constexpr std::uint8_t kFtStatusSensorError = 0x02;
inline constexpr std::uint8_t kFtStatusFaults = kFtStatusOverload | kFtStatusSensorError;

/// One F/T frame's fields.
struct FtFrame {
  std::int16_t counts[3] = {0, 0, 0};  // X, Y, Z
  std::uint8_t sequence = 0;
  std::uint8_t status = 0;
};

/// The fields of `f` when it is a standard data frame with identifier `id` and 8 bytes; false otherwise.
inline bool decode_ft_frame(const can::Frame& f, std::uint32_t id, FtFrame& out) noexcept {
  if (can::standard_id(f) != static_cast<int>(id) || f.len != kFtFrameBytes) return false;
  for (int k = 0; k < 3; ++k) {
    out.counts[k] = static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[2 * k]) |
                                              static_cast<std::uint16_t>(f.data[2 * k + 1] << 8));
  }
  out.sequence = f.data[6];
  out.status = f.data[7];
  return true;
}

inline can::Frame encode_ft_frame(std::uint32_t id, const FtFrame& v) noexcept {
  std::uint8_t d[kFtFrameBytes];
  for (int k = 0; k < 3; ++k) {
    const auto u = static_cast<std::uint16_t>(v.counts[k]);
    d[2 * k] = static_cast<std::uint8_t>(u & 0xFFU);
    d[2 * k + 1] = static_cast<std::uint8_t>(u >> 8);
  }
  d[6] = v.sequence;
  d[7] = v.status;
  return can::make_frame(id, d, kFtFrameBytes);
}

/// A value [N or N·m] in counts, rounded and clamped to ±32767; `out_of_range` is set when it
/// was clamped or not a number (then 0).
inline std::int16_t ft_counts(double value, double counts_per_unit, bool& out_of_range) noexcept {
  const double c = value * counts_per_unit;
  if (!std::isfinite(c)) {
    out_of_range = true;
    return 0;
  }
  const double r = std::round(c);
  if (r > 32767.0 || r < -32767.0) out_of_range = true;
  return static_cast<std::int16_t>(r > 32767.0 ? 32767.0 : (r < -32767.0 ? -32767.0 : r));
}

/// The sequence counter's check: lost frames (a gap) and duplicates (a repeat).
class FtSequence {
 public:
  enum class Verdict : std::uint8_t { kFirst, kNext, kGap, kDuplicate };
  /// The next frame starts the count afresh (a new activation).
  void restart() noexcept { have_ = false; }
  Verdict accept(std::uint8_t seq) noexcept {
    if (!have_) {
      have_ = true;
      last_ = seq;
      return Verdict::kFirst;
    }
    const auto gap = static_cast<std::uint8_t>(seq - last_ - 1U);  // modulo 256: 255 → 0 is no gap
    if (gap == 255U) {
      ++duplicates_;
      return Verdict::kDuplicate;
    }
    last_ = seq;
    if (gap == 0U) return Verdict::kNext;
    lost_ += gap;
    return Verdict::kGap;
  }
  std::uint64_t lost() const noexcept { return lost_; }
  std::uint64_t duplicates() const noexcept { return duplicates_; }

 private:
  bool have_ = false;
  std::uint8_t last_ = 0;
  std::uint64_t lost_ = 0, duplicates_ = 0;
};

/// The sensor as the CAN device sees it: its frames taken from the bus, the counters, the
/// faults, and the task-space force by `axes` and the scaling.
class FtSensorReceiver {
 public:
  static constexpr int kMaxAxes = 6;

  /// Throws std::invalid_argument for a configuration can_hal_config would have refused.
  explicit FtSensorReceiver(const FtSensorConfig& c) : timeout_s_(c.timeout_s) {
    if (!c.present || c.axes.empty() || c.axes.size() > static_cast<std::size_t>(kMaxAxes) || !(c.counts_per_N > 0.0) ||
        !(c.counts_per_Nm > 0.0) || !(c.timeout_s > 0.0)) {
      throw std::invalid_argument("FtSensorReceiver: not a valid hal.ft_sensor");
    }
    channels_[0].id = c.force_id;
    channels_[0].unit_per_count = 1.0 / c.counts_per_N;
    if (c.torque_id >= 0) {
      channels_[1].id = static_cast<std::uint32_t>(c.torque_id);
      channels_[1].unit_per_count = 1.0 / c.counts_per_Nm;
      n_channels_ = 2;
    }
    n_axes_ = static_cast<int>(c.axes.size());
    for (int i = 0; i < n_axes_; ++i) {
      axes_[i] = c.axes[static_cast<std::size_t>(i)];
      if (axes_[i].source >= 3 && n_channels_ < 2) throw std::invalid_argument("FtSensorReceiver: a torque axis without torque_id");
    }
  }

  /// A new activation: the counters go on, the sequence check and the timeouts start afresh.
  void restart() noexcept {
    for (auto& ch : channels_) {
      ch.sequence.restart();
      ch.owed_since_s = -1.0;
      ch.have = false;
      ch.status = 0;
    }
  }

  /// Takes `f` when it is one of the sensor's frames (true); anything else is left to others.
  bool on_frame(const can::Frame& f, double now_s) noexcept {
    for (int k = 0; k < n_channels_; ++k) {
      Channel& ch = channels_[k];
      if (can::standard_id(f) != static_cast<int>(ch.id)) continue;
      FtFrame v;
      if (!decode_ft_frame(f, ch.id, v)) {
        ++malformed_;
        return false;  // the right identifier but not the layout: not the sensor's frame
      }
      ++frames_;
      if (ch.sequence.accept(v.sequence) == FtSequence::Verdict::kDuplicate) return true;  // not fresh
      ch.last = v;
      ch.status = v.status;
      ch.have = true;
      ch.last_frame_s = now_s;
      ch.owed_since_s = -1.0;
      return true;
    }
    return false;
  }

  /// A SYNC went out: each frame is owed from now, unless one is owed already.
  void note_sync(double now_s) noexcept {
    for (int k = 0; k < n_channels_; ++k) {
      if (channels_[k].owed_since_s < 0.0) channels_[k].owed_since_s = now_s;
    }
  }

  /// True while the sensor is healthy; otherwise false and why in `text`.
  bool check(double now_s, char* text, std::size_t n) const noexcept {
    for (int k = 0; k < n_channels_; ++k) {
      const Channel& ch = channels_[k];
      const char* kind = k == 0 ? "force" : "torque";
      if (ch.owed_since_s >= 0.0 && now_s - ch.owed_since_s > timeout_s_) {
        std::snprintf(text, n, "F/T sensor: no frame for %.0f ms (timeout %.0f ms; %s frame %03Xh, %llu frames lost before)",
                      1e3 * (now_s - ch.owed_since_s), 1e3 * timeout_s_, kind, static_cast<unsigned>(ch.id),
                      static_cast<unsigned long long>(lost_frames()));
        return false;
      }
      if ((ch.status & kFtStatusOverload) != 0U) {
        std::snprintf(text, n, "F/T sensor: saturated (overload bit of the %s frame %03Xh, status %02Xh)", kind,
                      static_cast<unsigned>(ch.id), static_cast<unsigned>(ch.status));
        return false;
      }
      if ((ch.status & kFtStatusSensorError) != 0U) {
        std::snprintf(text, n, "F/T sensor: the sensor reports an error (%s frame %03Xh, status %02Xh)", kind,
                      static_cast<unsigned>(ch.id), static_cast<unsigned>(ch.status));
        return false;
      }
    }
    return true;
  }

  /// Task-space component i from the latest frames [N or N·m, sensor frame]; 0 before the first frame.
  double component(int i) const noexcept {
    if (i < 0 || i >= n_axes_) return 0.0;
    const FtAxis a = axes_[i];
    const Channel& ch = channels_[a.source / 3];
    return ch.have ? a.sign * ch.unit_per_count * static_cast<double>(ch.last.counts[a.source % 3]) : 0.0;
  }
  /// The components of the task space (`axes`' length).
  int components() const noexcept { return n_axes_; }
  /// Every component of `out` (a fixed-size Eigen vector) from the latest frames.
  template <class Vec>
  void task_force(Vec& out) const noexcept {
    for (int i = 0; i < static_cast<int>(out.size()); ++i) out[i] = component(i);
  }

  /// The sensor's frames taken (duplicates among them).
  std::uint64_t frames() const noexcept { return frames_; }
  /// Frames the sequence counters say never arrived.
  std::uint64_t lost_frames() const noexcept {
    std::uint64_t n = 0;
    for (int k = 0; k < n_channels_; ++k) n += channels_[k].sequence.lost();
    return n;
  }
  /// Frames that repeated the last counter (ignored).
  std::uint64_t duplicate_frames() const noexcept {
    std::uint64_t n = 0;
    for (int k = 0; k < n_channels_; ++k) n += channels_[k].sequence.duplicates();
    return n;
  }
  /// Frames with the sensor's identifier but not its layout (not taken).
  std::uint64_t malformed_frames() const noexcept { return malformed_; }
  /// The frames the sensor sends per SYNC (1, or 2 with a torque frame).
  int frames_per_sync() const noexcept { return n_channels_; }

 private:
  struct Channel {
    std::uint32_t id = 0;
    double unit_per_count = 1.0;
    FtSequence sequence;
    FtFrame last;
    std::uint8_t status = 0;
    bool have = false;
    double last_frame_s = 0.0;
    double owed_since_s = -1.0;  // the first SYNC not yet answered; < 0: none owed
  };
  double timeout_s_;
  Channel channels_[2];
  int n_channels_ = 1;
  FtAxis axes_[kMaxAxes];
  int n_axes_ = 0;
  std::uint64_t frames_ = 0, malformed_ = 0;
};

}  // namespace backdrive::hal::canopen
