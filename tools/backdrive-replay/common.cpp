#include "replay.hpp"

#include <cstdio>

namespace backdrive::replay {

void warn_damage(const fs::path& log, const std::vector<telemetry::LogDamage>& d) {
  for (const auto& x : d) {
    std::fprintf(stderr, "backdrive-replay: warning: %s: byte %lld (%lld bytes): %s; the rest of the log is read\n",
                 log.c_str(), static_cast<long long>(x.offset), static_cast<long long>(x.bytes), x.what.c_str());
  }
}

std::optional<lcmt::lcmt_config> find_config(const fs::path& log) {
  telemetry::LogReader reader(log);
  telemetry::LogEvent ev;
  while (reader.next(ev)) {
    if (message_type(ev.data) != MessageType::kConfig) continue;
    lcmt::lcmt_config c;
    if (telemetry::decode_message(ev.data, c)) return c;
  }
  return std::nullopt;
}

Session read_session(const fs::path& log) {
  Session s;
  telemetry::LogReader reader(log);
  telemetry::LogEvent ev;
  while (reader.next(ev)) {
    switch (message_type(ev.data)) {
      case MessageType::kState: {
        lcmt::lcmt_robot_state m;
        if (telemetry::decode_message(ev.data, m)) s.states.push_back(std::move(m));
        else ++s.undecodable;
        break;
      }
      case MessageType::kEvent: {
        lcmt::lcmt_event m;
        if (telemetry::decode_message(ev.data, m)) s.events.push_back(std::move(m));
        else ++s.undecodable;
        break;
      }
      case MessageType::kStats: {
        lcmt::lcmt_loop_stats m;
        if (telemetry::decode_message(ev.data, m)) s.stats.push_back(std::move(m));
        else ++s.undecodable;
        break;
      }
      case MessageType::kConfig: {
        lcmt::lcmt_config m;
        if (!s.config && telemetry::decode_message(ev.data, m)) {
          s.config = std::move(m);
          s.options = json::parse(s.config->options_json, nullptr, false);
          if (s.options.is_discarded() || !s.options.is_object()) s.options = json::object();
        }
        break;
      }
      case MessageType::kUnknown: break;
    }
  }
  s.damage = reader.damage();
  return s;
}

}  // namespace backdrive::replay
