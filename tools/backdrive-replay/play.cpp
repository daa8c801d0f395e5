// backdrive-replay play LOG [--speed X] [--lcm-url URL] [--channels REGEX] [--from S] [--to S] [--loop]:
// republish a log's events on an LCM bus with the original timing scaled, as
// lcm-logplayer does, so lcm-spy and any LCM program see the session again.
#include "replay.hpp"

#include <lcm/lcm.h>

#include <time.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <regex>

namespace backdrive::replay {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
void sleep_until(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && g_stop == 0) {
  }
}

struct PlayOptions {
  std::string log;
  double speed = 1.0;
  std::optional<std::string> lcm_url;
  std::string channels;
  std::optional<double> from_s;
  std::optional<double> to_s;
  bool loop = false;
  bool json = false;
};

void play(const PlayOptions& o) {
  if (!(o.speed > 0.0)) throw ReplayError("--speed must be > 0 (1: the original timing; 10: ten times faster)");
  if (o.from_s && o.to_s && !(*o.to_s > *o.from_s)) throw ReplayError("--to must be later than --from");
  std::optional<std::regex> channel_re;
  if (!o.channels.empty()) {
    try {
      channel_re.emplace(o.channels, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw ReplayError("--channels '" + o.channels + "' is not a regular expression: " + e.what());
    }
  }
  telemetry::LogReader reader(o.log);  // a missing or non-LCM file is refused before the bus is created
  lcm_t* lcm = lcm_create(o.lcm_url ? o.lcm_url->c_str() : nullptr);
  if (lcm == nullptr) {
    throw ReplayError("cannot create LCM on URL '" + (o.lcm_url ? *o.lcm_url : std::string("(LCM default)")) + "'");
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::int64_t published = 0;
  std::int64_t loops = 0;
  std::int64_t failed = 0;
  telemetry::LogEvent ev;
  do {
    reader.rewind();
    std::int64_t log_start_us = 0;
    bool have_start = false;
    std::int64_t wall0 = 0;
    std::int64_t play0_us = 0;
    while (g_stop == 0 && reader.next(ev)) {
      if (!have_start) {
        log_start_us = ev.timestamp_us;
        have_start = true;
      }
      const double t_s = 1e-6 * static_cast<double>(ev.timestamp_us - log_start_us);
      if (o.from_s && t_s < *o.from_s) continue;
      if (o.to_s && t_s > *o.to_s) break;
      if (channel_re && !std::regex_match(ev.channel, *channel_re)) continue;
      if (wall0 == 0) {
        wall0 = now_ns();
        play0_us = ev.timestamp_us;
      } else {
        const double dt_ns = 1e3 * static_cast<double>(ev.timestamp_us - play0_us) / o.speed;
        if (std::isfinite(dt_ns) && dt_ns > 0.0) sleep_until(wall0 + static_cast<std::int64_t>(dt_ns));
      }
      if (lcm_publish(lcm, ev.channel.c_str(), ev.data.data(), static_cast<unsigned int>(ev.data.size())) == 0) {
        ++published;
      } else {
        ++failed;
      }
      while (lcm_handle_timeout(lcm, 0) > 0) {
      }
    }
    ++loops;
  } while (o.loop && g_stop == 0);
  lcm_destroy(lcm);
  if (o.json) {
    std::printf("%s\n", json{{"published", published}, {"failed", failed}, {"loops", loops},
                             {"damage", damage_json(reader.damage())}}.dump().c_str());
  } else {
    std::fprintf(stderr, "backdrive-replay: played %lld events%s\n", static_cast<long long>(published),
                 o.loop ? (" (" + std::to_string(loops) + " loops)").c_str() : "");
  }
  warn_damage(o.log, reader.damage());
  if (failed > 0) throw ReplayError(std::to_string(failed) + " events could not be published");
}

}  // namespace

void add_play(CLI::App& app) {
  auto o = std::make_shared<PlayOptions>();
  auto* cmd = app.add_subcommand("play", "republish the log's events on an LCM bus with the original timing scaled");
  cmd->add_option("LOG", o->log, "LCM log")->required();
  cmd->add_option("--speed", o->speed, "playback speed (1: as recorded, 10: ten times faster)")->capture_default_str();
  cmd->add_option("--lcm-url", o->lcm_url, "LCM provider URL (default: LCM's own default)");
  cmd->add_option("--channels", o->channels, "only channels matching this regular expression (whole name)");
  cmd->add_option("--from", o->from_s, "start at S seconds after the log's first event");
  cmd->add_option("--to", o->to_s, "stop at S seconds after the log's first event");
  cmd->add_flag("--loop", o->loop, "start again at the end (until Ctrl-C)");
  cmd->add_flag("--json", o->json, "print {published, failed, loops, damage} as JSON at the end");
  cmd->callback([o] { play(*o); });
}

}  // namespace backdrive::replay
