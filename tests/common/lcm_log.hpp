#pragma once
// Reading a backdrive LCM log back in a test: the generated message types
// (behind the pragmas they need under the project's warnings) and one reader
// that decodes BD_STATE and BD_EVENT in log order. Tests of the log format
// itself (channel order, timestamps, BD_CONFIG, prefixes) read lcm::LogFile
// directly; everything that only wants what the loop logged uses this.

#include "backdrive/telemetry/lcm_messages.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#include <lcm/lcm-cpp.hpp>
#pragma GCC diagnostic pop

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace backdrive::test {

/// BD_EVENT types (telemetry::EventType).
inline constexpr int kEventTarget = 3;
inline constexpr int kEventSafeMode = 6;

struct DecodedLog {
  bool opened = false;
  int undecodable = 0;  // BD_STATE / BD_EVENT messages that did not decode
  std::vector<backdrive_lcm::lcmt_robot_state> states;
  std::vector<backdrive_lcm::lcmt_event> events;
};

/// Every BD_STATE and BD_EVENT of `log` (channels `prefix` + name), in log
/// order. A log that cannot be opened or a message that does not decode is a
/// test failure here, so a caller never reads a silently empty log.
inline DecodedLog read_log(const std::filesystem::path& log, const std::string& prefix = "") {
  DecodedLog out;
  lcm::LogFile f(log.string(), "r");
  out.opened = f.good();
  EXPECT_TRUE(out.opened) << "cannot open the log " << log;
  if (!out.opened) return out;
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    if (ev->channel == prefix + "BD_STATE") {
      backdrive_lcm::lcmt_robot_state m;
      if (m.decode(ev->data, 0, ev->datalen) > 0) out.states.push_back(std::move(m));
      else ++out.undecodable;
    } else if (ev->channel == prefix + "BD_EVENT") {
      backdrive_lcm::lcmt_event m;
      if (m.decode(ev->data, 0, ev->datalen) > 0) out.events.push_back(std::move(m));
      else ++out.undecodable;
    }
  }
  EXPECT_EQ(out.undecodable, 0) << "messages in " << log << " that do not decode";
  return out;
}

}  // namespace backdrive::test
