#pragma once
// The LCM message types of a backdrive log (telemetry/lcmtypes/*.lcm, generated
// by lcm-gen into build/lcmtypes/include/backdrive_lcm/ and installed beside
// the headers), for programs that decode a log or the bus: the publisher, the
// log tools, the tests. The generated code uses C-style casts and shadowing,
// so it is included here with those warnings silenced and project code keeps
// -Werror. Needs LCM's headers (liblcm-dev): the rest of the library does not.
// LCM 1.3's encoders read a double through an int64_t*: compile code that
// encodes or decodes these types with -fno-strict-aliasing (the project does;
// at -O3 without it GCC has moved a field's store past its encoding).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuseless-cast"  // GCC's only (clang: tests/fuzz)
#endif
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wpedantic"  // nested types compare a void* with a function pointer
#include "backdrive_lcm/lcmt_command.hpp"
#include "backdrive_lcm/lcmt_config.hpp"
#include "backdrive_lcm/lcmt_event.hpp"
#include "backdrive_lcm/lcmt_game.hpp"
#include "backdrive_lcm/lcmt_loop_stats.hpp"
#include "backdrive_lcm/lcmt_robot_state.hpp"
#pragma GCC diagnostic pop

#include <cstdint>
#include <vector>

namespace backdrive::telemetry {

/// Decode one message from `data` (a log event's or a bus message's bytes).
/// false when the bytes are not a whole `Msg` (wrong type, truncated, damaged).
/// LCM 1.3's decoders throw on some damage (a string length of 0 or below, a
/// negative array size: std::length_error or std::bad_alloc from the
/// container): that is false too.
template <class Msg>
bool decode_message(const std::uint8_t* data, std::size_t size, Msg& out) noexcept {
  if (data == nullptr || size == 0 || size > 0x7fffffffU) return false;
  try {
    return out.decode(data, 0, static_cast<int>(size)) == static_cast<int>(size);
  } catch (...) {
    return false;
  }
}
template <class Msg>
bool decode_message(const std::vector<std::uint8_t>& data, Msg& out) noexcept {
  return decode_message(data.data(), data.size(), out);
}

}  // namespace backdrive::telemetry
