// Label perf (ctest --preset perf; not in the default run, whose timings
// would flake on a shared machine): backdrive-replay rerun of a 60 s
// backdrive-run --fast log, for every law, runs at least 500 times faster than
// real time, by the tool's own --json figure (loop time / wall time of the
// whole command: reading the log, rebuilding the stages, every tick), the best
// of three runs; and matches the logged torques to the bit while doing it.
#include "process.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

TEST(RerunSpeed, EveryLawAtLeast500TimesRealTime) {
  const fs::path dir = temp_dir("rerun_speed");
  const std::string replay = std::string(BACKDRIVE_BIN_DIR) + "/backdrive-replay";
  for (const char* law : {"simple", "joint", "force-feedback", "nac"}) {
    for (const char* robot : {"manus", "vertical"}) {
      const fs::path log = dir / (std::string(robot) + "_" + law + ".lcmlog");
      const auto run = run_process({backdrive_run(), "--config", source_path(std::string("robots/") + robot + ".yaml"), "--fast",
                                    "--duration", "60", "--controller", law, "--log", log.string(), "--json"});
      ASSERT_EQ(run.status, 0) << run.err;
      double best = 0.0;
      for (int i = 0; i < 3; ++i) {
        const auto r = run_process({replay, "rerun", log.string(), "--json", "--expect-exact"});
        ASSERT_EQ(r.status, 0) << r.err;
        const auto j = nlohmann::json::parse(r.last_line());
        EXPECT_EQ(j["max_abs_torque_diff"].get<double>(), 0.0);
        EXPECT_EQ(j["ticks"].get<int>(), 60000);
        best = std::max(best, j["speedup"].get<double>());
      }
      std::printf("rerun %s %s: x%.0f real time (best of 3)\n", robot, law, best);
      EXPECT_GE(best, 500.0) << robot << " " << law;
      fs::remove(log);
    }
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace backdrive::test
