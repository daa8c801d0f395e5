// backdrive-replay info LOG [--json]: what is in a log.
#include "replay.hpp"

#include "backdrive/faults.hpp"

#include <cstdio>
#include <map>

namespace backdrive::replay {

namespace {

struct ChannelInfo {
  std::int64_t count = 0;
  std::int64_t bytes = 0;
  std::int64_t first_us = 0;
  std::int64_t last_us = 0;
  MessageType type = MessageType::kUnknown;
  bool mixed = false;  // more than one type on the channel
};

json info_json(const fs::path& log) {
  telemetry::LogReader reader(log);
  telemetry::LogEvent ev;
  std::map<std::string, ChannelInfo> channels;
  std::int64_t n = 0;
  std::int64_t first_us = 0;
  std::int64_t last_us = 0;
  std::optional<lcmt::lcmt_config> config;
  std::optional<lcmt::lcmt_event> stop;
  std::int32_t fault_bits = 0;
  std::int64_t undecodable = 0;
  while (reader.next(ev)) {
    if (n == 0) first_us = ev.timestamp_us;
    last_us = ev.timestamp_us;
    ++n;
    const MessageType t = message_type(ev.data);
    ChannelInfo& c = channels[ev.channel];
    if (c.count == 0) {
      c.first_us = ev.timestamp_us;
      c.type = t;
    } else if (c.type != t) {
      c.mixed = true;
    }
    ++c.count;
    c.bytes += static_cast<std::int64_t>(ev.data.size());
    c.last_us = ev.timestamp_us;
    if (t == MessageType::kConfig && !config) {
      lcmt::lcmt_config m;
      if (telemetry::decode_message(ev.data, m)) config = std::move(m);
      else ++undecodable;
    } else if (t == MessageType::kEvent) {
      lcmt::lcmt_event m;
      if (!telemetry::decode_message(ev.data, m)) {
        ++undecodable;
      } else if (m.type == 2) {
        stop = m;
      } else if (m.type == 5) {
        fault_bits |= m.code;
      }
    } else if (t == MessageType::kState) {
      lcmt::lcmt_robot_state m;  // decoded only to prove it decodes (a damaged payload is reported)
      if (!telemetry::decode_message(ev.data, m)) ++undecodable;
    }
  }
  json out;
  out["log"] = log.string();
  out["bytes"] = reader.size_bytes();
  out["events"] = n;
  out["duration_s"] = n > 1 ? 1e-6 * static_cast<double>(last_us - first_us) : 0.0;
  json ch = json::array();
  for (const auto& [name, c] : channels) {
    const double span = 1e-6 * static_cast<double>(c.last_us - c.first_us);
    ch.push_back({{"channel", name},
                  {"type", c.mixed ? "(several types)" : type_name(c.type)},
                  {"count", c.count},
                  {"bytes", c.bytes},
                  {"rate_hz", c.count > 1 && span > 0.0 ? static_cast<double>(c.count - 1) / span : 0.0}});
  }
  out["channels"] = ch;
  if (config) {
    json opt = json::parse(config->options_json, nullptr, false);
    if (opt.is_discarded()) opt = json::object();
    json cfg = {{"version", config->version}, {"config_file", config->config_file},
                {"config_bytes", config->config_text.size()}, {"files", config->file_names}};
    for (const char* k : {"robot", "robot_type", "controller", "task", "clock", "seed", "rate_hz",
                          "command_latency_ticks", "duration_s"}) {
      if (opt.contains(k)) cfg[k] = opt[k];
    }
    out["configuration"] = cfg;
  } else {
    out["configuration"] = nullptr;
  }
  out["ended"] = stop ? json(stop->text) : json(nullptr);
  json faults = json::array();
  for (const auto& f : kFaultTable) {
    if ((static_cast<std::uint32_t>(fault_bits) & f.bit) != 0U) faults.push_back(f.name);
  }
  out["faults"] = faults;
  out["undecodable"] = undecodable;
  out["damage"] = damage_json(reader.damage());
  return out;
}

void print_info(const json& j) {
  std::printf("log: %s (%lld bytes), %lld events over %.3f s\n", j["log"].get<std::string>().c_str(),
              static_cast<long long>(j["bytes"].get<std::int64_t>()), static_cast<long long>(j["events"].get<std::int64_t>()),
              j["duration_s"].get<double>());
  if (j["configuration"].is_object()) {
    const json& c = j["configuration"];
    auto s = [&](const char* k) { return c.contains(k) ? (c[k].is_string() ? c[k].get<std::string>() : c[k].dump()) : std::string("?"); };
    std::printf("configuration: robot %s (%s), controller %s, task %s, %s clock, seed %s, %s Hz, config %s, backdrive %s\n",
                s("robot").c_str(), s("robot_type").c_str(), s("controller").c_str(), s("task").c_str(), s("clock").c_str(),
                s("seed").c_str(), s("rate_hz").c_str(), s("config_file").c_str(), s("version").c_str());
  } else {
    std::printf("configuration: none (no BD_CONFIG in the log)\n");
  }
  std::printf("%-24s %-34s %9s %11s\n", "channel", "type", "count", "rate [Hz]");
  for (const auto& c : j["channels"]) {
    std::printf("%-24s %-34s %9lld %11.2f\n", c["channel"].get<std::string>().c_str(), c["type"].get<std::string>().c_str(),
                static_cast<long long>(c["count"].get<std::int64_t>()), c["rate_hz"].get<double>());
  }
  std::printf("ended: %s\n", j["ended"].is_string() ? j["ended"].get<std::string>().c_str() : "(no stop event: the run was killed or is running)");
  std::printf("faults: %s\n", j["faults"].empty() ? "none" : j["faults"].dump().c_str());
  if (j["undecodable"].get<std::int64_t>() > 0) {
    std::printf("undecodable messages: %lld\n", static_cast<long long>(j["undecodable"].get<std::int64_t>()));
  }
  if (j["damage"].empty()) {
    std::printf("damage: none\n");
  } else {
    for (const auto& d : j["damage"]) {
      std::printf("damage: byte %lld, %lld bytes: %s\n", static_cast<long long>(d["offset"].get<std::int64_t>()),
                  static_cast<long long>(d["bytes"].get<std::int64_t>()), d["what"].get<std::string>().c_str());
    }
  }
}

}  // namespace

void add_info(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "channels with counts, rates and types, duration, the logged configuration, damage");
  auto log = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("LOG", *log, "LCM log")->required();
  cmd->add_flag("--json", *as_json, "one JSON object on stdout");
  cmd->callback([log, as_json] {
    const json j = info_json(*log);
    if (*as_json) {
      std::printf("%s\n", j.dump().c_str());
    } else {
      print_info(j);
    }
    std::vector<telemetry::LogDamage> d;
    for (const auto& x : j["damage"]) d.push_back({x["offset"].get<std::int64_t>(), x["bytes"].get<std::int64_t>(), x["what"].get<std::string>()});
    warn_damage(*log, d);
  });
}

}  // namespace backdrive::replay
