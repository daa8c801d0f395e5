// backdrive-replay: the log tools. Every backdrive run leaves an LCM event log;
//
//   backdrive-replay info LOG [--json]          channels, counts, rates, types, duration, configuration, damage
//   backdrive-replay play LOG [--speed X] ...   republish with the original timing (lcm-spy sees the session)
//   backdrive-replay csv LOG --channel NAME     decoded fields as columns
//   backdrive-replay plot LOG [-o FILE]         the first figures (gnuplot): path, distances, forces, stiffness
//   backdrive-replay summary LOG [--json]       the session in words: moves, targets reached, move time, force
//   backdrive-replay rerun LOG [--controller NAME] [--set KEY=VALUE ...] [--json]
//                                               the same tick again on the logged measurements (docs/telemetry.md)
//
// Exit status: 0 done, 1 rerun found a difference it was asked to forbid
// (--expect-exact), 2 bad use or bad input (a missing file, not an LCM log).

#include "replay.hpp"

#include "backdrive/config/error.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  using namespace backdrive;
  CLI::App app{"backdrive-replay: inspect, export, plot, replay and re-run backdrive LCM logs"};
  app.require_subcommand(1);
  replay::add_info(app);
  replay::add_play(app);
  replay::add_csv(app);
  replay::add_plot(app);
  replay::add_summary(app);
  replay::add_rerun(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  } catch (const telemetry::LogError& e) {
    std::fprintf(stderr, "backdrive-replay: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "backdrive-replay: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const replay::ReplayError& e) {
    std::fprintf(stderr, "backdrive-replay: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "backdrive-replay: error: %s\n", e.what());
    return kExitBadInput;
  }
  return replay::g_exit_status;
}
