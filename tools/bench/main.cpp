// backdrive-bench: the Google Benchmark suite of backdrive (docs/performance.md).
//   backdrive-bench [--benchmark_filter=REGEX] [--benchmark_format=json] ...
// tools/bench_summary.py turns --benchmark_format=json output into the targets table.
#include "bench_registry.hpp"

#include "backdrive/config/error.hpp"

#include <cstdio>
#include <cstring>
#include <exception>

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf(
          "backdrive-bench: backdrive's benchmark suite (Google Benchmark)\n"
          "  model/ROBOT/...   model functions per robot     kdl/ROBOT/...  orocos-kdl on the same chains\n"
          "  law/ROBOT/LAW     one law's update               safety/ROBOT/supervisor  admit + apply\n"
          "  tick/ROBOT/full   the one tick (estimate, task, law, safety, passivity observer, telemetry enqueue)\n"
          "  plant/ROBOT/step_1ms   the simulated plant's 1 ms at its internal rate\n"
          "  lcm/state/...     encode + publish (memq://), decode from a log file\n"
          "  sysid/...         identification      run_fast/...  a whole --fast run with its log\n"
          "Summary against the targets of docs/performance.md:\n"
          "  backdrive-bench --benchmark_format=json > bench.json && tools/bench_summary.py bench.json\n\n"
          "Google Benchmark's own flags follow.\n\n");
      std::fflush(stdout);
      break;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  try {
    for (auto& f : backdrive::bench::registrations()) f();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "backdrive-bench: %s\n", e.what());
    return 2;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
