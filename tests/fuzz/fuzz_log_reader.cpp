// An LCM event log, whole and damaged (telemetry::LogReader), and every event
// decoded as the message its channel names (telemetry::decode_message), as
// backdrive-replay reads a log. Properties: the file opens or is refused with
// LogError; no more events than the bytes allow (28 bytes of header each), each
// inside the file; the damage inside the file; a decode never crashes (a
// damaged message is a false, never an exception or UB).
#include "fuzz_support.hpp"

#include "backdrive/telemetry/lcm_messages.hpp"
#include "backdrive/telemetry/log_reader.hpp"

using namespace backdrive::telemetry;

namespace {
template <class Msg>
void decode_as(const LogEvent& e) {
  Msg m{};
  (void)decode_message(e.data.data(), e.data.size(), m);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = backdrive::fuzz::write_input("input.lcmlog", data, size);
  try {
    LogReader r(path);
    LogEvent e;
    std::int64_t events = 0, bytes = 0;
    while (r.next(e)) {
      ++events;
      bytes += LogReader::kHeaderBytes + static_cast<std::int64_t>(e.channel.size() + e.data.size());
      backdrive::fuzz::check(e.offset >= 0 && e.offset + LogReader::kHeaderBytes <= static_cast<std::int64_t>(size),
                             "an event outside the file");
      if (e.channel == "BD_STATE") decode_as<backdrive_lcm::lcmt_robot_state>(e);
      else if (e.channel == "BD_EVENT") decode_as<backdrive_lcm::lcmt_event>(e);
      else if (e.channel == "BD_LOOP_STATS") decode_as<backdrive_lcm::lcmt_loop_stats>(e);
      else if (e.channel == "BD_CONFIG") decode_as<backdrive_lcm::lcmt_config>(e);
      else if (e.channel == "BD_GAME") decode_as<backdrive_lcm::lcmt_game>(e);
      else if (e.channel == "BD_COMMAND") decode_as<backdrive_lcm::lcmt_command>(e);
    }
    backdrive::fuzz::check(events <= static_cast<std::int64_t>(size) / LogReader::kHeaderBytes,
                           "more events than the bytes allow");
    backdrive::fuzz::check(bytes <= static_cast<std::int64_t>(size), "the events hold more bytes than the file");
    for (const auto& d : r.damage()) {
      backdrive::fuzz::check(d.offset >= 0 && d.bytes >= 0 && d.offset + d.bytes <= static_cast<std::int64_t>(size),
                             "damage outside the file", d.what);
    }
  } catch (const LogError&) {
    // refused: not an LCM log (named, with the file)
  }
  return 0;
}
