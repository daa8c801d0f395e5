#pragma once
// How long classic CAN frames hold the bus, and whether one control cycle's
// frames fit in it (issue 11: "an 8-byte classic frame takes 111-135 µs at
// 1 Mbit/s, so at most about 7 frames fit in each 1 ms cycle").
//
// A classic data frame with an 11-bit identifier and n data bytes is
//   1 SOF + 11 id + 1 RTR + 1 IDE + 1 r0 + 4 DLC + 8n data + 15 CRC = 34 + 8n
// bits over which the controller stuffs one bit after every five equal ones,
// then 1 CRC delimiter + 1 ACK + 1 ACK delimiter + 7 EOF + 3 interframe space
// = 13 bits that are not stuffed. Without stuffing: 47 + 8n bits (111 for
// n = 8). The worst case adds ⌊(34 + 8n − 1)/4⌋ stuff bits (Davis, Burns,
// Bril, Lukkien, "Controller Area Network (CAN) schedulability analysis:
// refuted, revisited and revised", Real-Time Systems 35, 2007, eq. 3): 135
// bits for n = 8. With a 29-bit identifier the stuffed part is 54 + 8n bits.

#include <cstdint>

namespace backdrive::hal::can {

struct FrameBits {
  int nominal = 0;     // no stuff bits [bits]
  int worst_case = 0;  // the most stuff bits the frame can need [bits]
};

/// The bits one classic data frame occupies, interframe space included.
constexpr FrameBits classic_frame_bits(int data_bytes, bool extended_id = false) noexcept {
  const int n = data_bytes < 0 ? 0 : (data_bytes > 8 ? 8 : data_bytes);
  const int stuffed = (extended_id ? 54 : 34) + 8 * n;
  return {stuffed + 13, stuffed + 13 + (stuffed - 1) / 4};
}

/// One control cycle's traffic: how many classic frames of each length.
struct CycleTraffic {
  int frames[9] = {};  // frames[n]: frames with n data bytes, standard identifiers
};

struct CycleLoad {
  double nominal_s = 0.0;     // the frames' time on the bus without stuffing [s]
  double worst_case_s = 0.0;  // with the worst-case stuffing [s]
  double worst_case_fraction = 0.0;  // worst_case_s over the cycle period
  bool fits = false;          // worst_case_fraction ≤ max_fraction
};

/// The bus time of one cycle's frames at `bitrate` [bit/s] against a cycle of `period_s`,
/// allowed at most `max_fraction` of it (headroom for SDO, EMCY, heartbeats and arbitration).
inline CycleLoad cycle_load(const CycleTraffic& t, double bitrate, double period_s, double max_fraction) noexcept {
  CycleLoad l;
  if (!(bitrate > 0.0) || !(period_s > 0.0)) return l;
  long nominal = 0, worst = 0;
  for (int n = 0; n <= 8; ++n) {
    const FrameBits b = classic_frame_bits(n);
    nominal += static_cast<long>(t.frames[n]) * b.nominal;
    worst += static_cast<long>(t.frames[n]) * b.worst_case;
  }
  l.nominal_s = static_cast<double>(nominal) / bitrate;
  l.worst_case_s = static_cast<double>(worst) / bitrate;
  l.worst_case_fraction = l.worst_case_s / period_s;
  l.fits = l.worst_case_fraction <= max_fraction;
  return l;
}

}  // namespace backdrive::hal::can
