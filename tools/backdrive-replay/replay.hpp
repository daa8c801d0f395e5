#pragma once
// backdrive-replay: what every subcommand shares. The log is read by the one
// reader (backdrive/telemetry/log_reader.hpp) and decoded with the generated
// types (backdrive/telemetry/lcm_messages.hpp); a message's type is told by
// its LCM fingerprint, not by its channel's name, so prefixed channels and
// foreign messages in the same log are told apart.

#include "backdrive/telemetry/lcm_messages.hpp"
#include "backdrive/telemetry/log_reader.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace backdrive::replay {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
namespace lcmt = backdrive_lcm;

/// Bad use or bad input: the tool prints "backdrive-replay: error: what()" and exits 2.
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class MessageType { kState, kStats, kEvent, kConfig, kUnknown };

inline std::int64_t fingerprint(const std::vector<std::uint8_t>& data) {
  if (data.size() < 8) return 0;
  std::uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h = (h << 8) | data[static_cast<std::size_t>(i)];
  return static_cast<std::int64_t>(h);
}

inline MessageType message_type(const std::vector<std::uint8_t>& data) {
  const std::int64_t h = fingerprint(data);
  if (h == lcmt::lcmt_robot_state::getHash()) return MessageType::kState;
  if (h == lcmt::lcmt_loop_stats::getHash()) return MessageType::kStats;
  if (h == lcmt::lcmt_event::getHash()) return MessageType::kEvent;
  if (h == lcmt::lcmt_config::getHash()) return MessageType::kConfig;
  return MessageType::kUnknown;
}

inline const char* type_name(MessageType t) {
  switch (t) {
    case MessageType::kState: return "backdrive_lcm.lcmt_robot_state";
    case MessageType::kStats: return "backdrive_lcm.lcmt_loop_stats";
    case MessageType::kEvent: return "backdrive_lcm.lcmt_event";
    case MessageType::kConfig: return "backdrive_lcm.lcmt_config";
    case MessageType::kUnknown: break;
  }
  return "(unknown type)";
}

/// A damage list for people and for --json.
inline json damage_json(const std::vector<telemetry::LogDamage>& d) {
  json a = json::array();
  for (const auto& x : d) a.push_back({{"offset", x.offset}, {"bytes", x.bytes}, {"what", x.what}});
  return a;
}
/// One warning line per damage on stderr ("the rest of the log stays usable").
void warn_damage(const fs::path& log, const std::vector<telemetry::LogDamage>& d);

/// The log's BD_CONFIG (the first lcmt_config in it), if any.
std::optional<lcmt::lcmt_config> find_config(const fs::path& log);

/// Every decoded lcmt_robot_state, lcmt_event of a log, in order (one pass).
struct Session {
  std::optional<lcmt::lcmt_config> config;
  json options = json::object();  // config->options_json parsed ({} without a config)
  std::vector<lcmt::lcmt_robot_state> states;
  std::vector<lcmt::lcmt_event> events;
  std::vector<lcmt::lcmt_loop_stats> stats;
  std::vector<telemetry::LogDamage> damage;
  std::int64_t undecodable = 0;  // known fingerprint, bytes that do not decode
};
Session read_session(const fs::path& log);

/// The session in words (backdrive-replay summary; quickstart run prints it).
struct SessionSummary {
  double duration_s = 0.0;
  int moves = 0;            // target changes that asked the hand to move (farther than reach_radius)
  int moves_started = 0;    // the hand moved reach_radius towards the target
  int targets_reached = 0;  // the hand came within reach_radius of the target before the next one
  double mean_move_time_s = 0.0;  // target event to reach, over the reached ones
  double peak_force_N = 0.0;      // max |force_world|
  std::uint32_t fault_bits = 0;
  bool safe_mode = false;
  std::string ended;
  double reach_radius_m = 0.01;
};
SessionSummary summarize(const Session& s, double reach_radius_m);
json summary_json(const SessionSummary& m);
std::string summary_text(const SessionSummary& m);

/// The exit status a subcommand asks for (main returns it after parsing).
inline int g_exit_status = 0;

// --- the subcommands (one file each)
void add_info(CLI::App& app);
void add_play(CLI::App& app);
void add_csv(CLI::App& app);
void add_plot(CLI::App& app);
void add_summary(CLI::App& app);
void add_rerun(CLI::App& app);

}  // namespace backdrive::replay
