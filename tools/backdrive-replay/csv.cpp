// backdrive-replay csv LOG --channel NAME [-o FILE]: one row per message of a
// channel, its decoded fields as columns, arrays flattened as name[i]. Doubles
// are written with 17 significant digits, so a value read back is the logged one.
#include "fields.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <type_traits>

namespace backdrive::replay {

namespace {

std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + '"';
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// Collects one message's cells; the first message also gives the header.
struct RowBuilder {
  std::vector<std::string> names;
  std::vector<std::string> cells;
  template <class T>
  void operator()(const std::string& name, const T& value) {
    if constexpr (std::is_same_v<T, std::vector<double>>) {
      for (std::size_t i = 0; i < value.size(); ++i) {
        names.push_back(name + "[" + std::to_string(i) + "]");
        cells.push_back(number(value[i]));
      }
    } else if constexpr (std::is_same_v<T, std::string>) {
      names.push_back(name);
      cells.push_back(quote(value));
    } else if constexpr (std::is_floating_point_v<T>) {
      names.push_back(name);
      cells.push_back(number(value));
    } else {
      names.push_back(name);
      cells.push_back(std::to_string(static_cast<long long>(value)));
    }
  }
};

struct CsvOptions {
  std::string log;
  std::string channel;
  std::string out;
};

template <class Msg>
std::int64_t write_rows(telemetry::LogReader& reader, const std::string& channel, MessageType type, std::ostream& os,
                        std::int64_t& undecodable) {
  telemetry::LogEvent ev;
  std::vector<std::string> header;
  std::int64_t rows = 0;
  while (reader.next(ev)) {
    if (ev.channel != channel || message_type(ev.data) != type) continue;
    Msg m;
    if (!telemetry::decode_message(ev.data, m)) {
      ++undecodable;
      continue;
    }
    RowBuilder row;
    visit_fields(m, row);
    if (rows == 0) {
      header = row.names;
      os << "log_timestamp_us";
      for (const auto& h : header) os << ',' << quote(h);
      os << '\n';
    }
    os << ev.timestamp_us;
    // Cells by column name, so a message whose arrays differ in length still lines up.
    std::size_t j = 0;
    for (const auto& h : header) {
      os << ',';
      if (j < row.names.size() && row.names[j] == h) {
        os << row.cells[j++];
      } else {
        for (std::size_t k = 0; k < row.names.size(); ++k) {
          if (row.names[k] == h) {
            os << row.cells[k];
            j = k + 1;
            break;
          }
        }
      }
    }
    os << '\n';
    ++rows;
  }
  return rows;
}

void export_csv(const CsvOptions& o) {
  telemetry::LogReader reader(o.log);
  // The channel's type, from its first message.
  MessageType type = MessageType::kUnknown;
  bool found = false;
  {
    telemetry::LogEvent ev;
    std::vector<std::string> names;
    while (reader.next(ev)) {
      if (ev.channel == o.channel) {
        type = message_type(ev.data);
        found = true;
        break;
      }
      if (std::find(names.begin(), names.end(), ev.channel) == names.end()) names.push_back(ev.channel);
    }
    if (!found) {
      while (reader.next(ev)) {
        if (std::find(names.begin(), names.end(), ev.channel) == names.end()) names.push_back(ev.channel);
      }
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw ReplayError("the log " + o.log + " has no channel '" + o.channel + "' (it has: " + list + ")");
    }
    if (type == MessageType::kUnknown) {
      throw ReplayError("channel '" + o.channel + "' carries a type backdrive does not know (not an lcmt_* of backdrive_lcm)");
    }
  }
  reader.rewind();
  std::ofstream file;
  if (!o.out.empty()) {
    file.open(o.out, std::ios::trunc);
    if (!file) throw ReplayError("cannot write '" + o.out + "'");
  }
  std::ostream& os = o.out.empty() ? std::cout : file;
  std::int64_t undecodable = 0;
  std::int64_t rows = 0;
  switch (type) {
    case MessageType::kState: rows = write_rows<lcmt::lcmt_robot_state>(reader, o.channel, type, os, undecodable); break;
    case MessageType::kStats: rows = write_rows<lcmt::lcmt_loop_stats>(reader, o.channel, type, os, undecodable); break;
    case MessageType::kEvent: rows = write_rows<lcmt::lcmt_event>(reader, o.channel, type, os, undecodable); break;
    case MessageType::kConfig: rows = write_rows<lcmt::lcmt_config>(reader, o.channel, type, os, undecodable); break;
    case MessageType::kUnknown: break;
  }
  os.flush();
  if (!os) throw ReplayError("writing the CSV failed" + (o.out.empty() ? std::string() : " ('" + o.out + "')"));
  if (!o.out.empty()) std::fprintf(stderr, "backdrive-replay: %lld rows of %s to %s\n", static_cast<long long>(rows), o.channel.c_str(), o.out.c_str());
  if (undecodable > 0) {
    std::fprintf(stderr, "backdrive-replay: warning: %lld messages on %s did not decode and were left out\n",
                 static_cast<long long>(undecodable), o.channel.c_str());
  }
  warn_damage(o.log, reader.damage());
}

}  // namespace

void add_csv(CLI::App& app) {
  auto o = std::make_shared<CsvOptions>();
  auto* cmd = app.add_subcommand("csv", "one channel's decoded fields as CSV columns (arrays as name[i]), one row per message");
  cmd->add_option("LOG", o->log, "LCM log")->required();
  cmd->add_option("--channel", o->channel, "channel, e.g. BD_STATE (with the run's prefix, if any)")->required();
  cmd->add_option("-o,--output", o->out, "write to FILE (default: stdout)");
  cmd->callback([o] { export_csv(*o); });
}

}  // namespace backdrive::replay
