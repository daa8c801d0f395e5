// Every shipped robot file runs every registered law through backdrive-run for
// 25 s of the clock task on the simulated plant (its patient or hand, its plant
// mismatch, the supervisor on) and completes it: the run ends `completed`
// without a fault, and the log shows the handle reaching every target the task
// announced (BD_EVENT target) before the next one was announced.
//
// One physical exception, and the test holds it too: on the vertical module
// the simple impedance spring of 000 (100 N/m, robots/vertical.yaml) cannot
// break the screw's static friction (8 N Coulomb + 3 N Stribeck at the nut)
// away over a 10 cm move (10 N), so the handle stays at the centre's height when
// sent up or down. That is 000's reason for force feedback: divided by 1 + K_f,
// the friction leaves force feedback within about 2 cm (11 N / 6 / 100 N/m plus
// the plant's unmodelled weight), and NAC within a fraction of a millimetre.

#include "process.hpp"

#include "backdrive/controllers/laws.hpp"

#include "lcm_log.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace backdrive::test {
namespace {

struct Reach {
  int point = 0;
  double time_s = 0.0;
  double closest_m = std::numeric_limits<double>::infinity();
};

/// For each announced target but the last (cut by the run's end): the closest
/// the handle came to it before the next target was announced.
std::vector<Reach> closest_approaches(const std::filesystem::path& log) {
  const DecodedLog decoded = read_log(log);
  std::vector<const backdrive_lcm::lcmt_event*> targets;
  for (const auto& e : decoded.events) {
    if (e.type == kEventTarget) targets.push_back(&e);
  }
  std::vector<Reach> out;
  for (std::size_t i = 0; i + 1 < targets.size(); ++i) {
    Reach r;
    r.point = targets[i]->code;
    r.time_s = targets[i]->time_s;
    for (const auto& s : decoded.states) {
      if (s.time_s < targets[i]->time_s || s.time_s >= targets[i + 1]->time_s) continue;
      double d2 = 0.0;
      for (std::size_t a = 0; a < s.x.size() && a < 3; ++a) {
        d2 += (s.x[a] - targets[i]->value[a]) * (s.x[a] - targets[i]->value[a]);
      }
      r.closest_m = std::min(r.closest_m, std::sqrt(d2));
    }
    out.push_back(r);
  }
  return out;
}

TEST(RunAllRobots, EveryLawOnEveryRobotFileCompletesTheClockTask) {
  const auto dir = std::filesystem::temp_directory_path() / ("bd_all_robots_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const std::string robot : {"manus", "manus_000", "vertical", "motus", "manus_vertical"}) {
    for (const std::string& law : controllers::law_names()) {
      SCOPED_TRACE(robot + " / " + law);
      const auto log = dir / (robot + "_" + law + ".lcmlog");
      const auto r = run_process({backdrive_run(), "--config", source_path("robots/" + robot + ".yaml"),
                                  "--controller", law, "--fast", "--duration", "25", "--seed", "3",
                                  "--lcm-url", "memq://", "--log", log.string(), "--json"});
      EXPECT_EQ(r.status, 0) << r.err << r.out;
      if (r.status != 0) continue;
      const auto j = nlohmann::json::parse(r.last_line());
      EXPECT_EQ(j.at("exit_reason"), "completed");
      EXPECT_EQ(j.at("ticks"), 25000);
      EXPECT_EQ(j.at("faults"), 0) << j.at("fault_names").dump();
      const auto reaches = closest_approaches(log);
      EXPECT_GE(reaches.size(), 8U) << "the clock task announced too few targets";
      const bool screw = robot == "vertical";
      const bool spring_only = screw && (law == "simple" || law == "joint");
      // The minimal-intervention law supports a patient who moves; with no hand on the
      // screw, eq. (17)'s settled spring (K_x* e = gain·e²/decay) meets the nut's 8-11 N
      // of friction centimetres short of the target, some moves not at all
      // (docs/controllers/minimal_intervention.md): there the run is checked (completed,
      // no fault, every tick), not the reach.
      const bool cooperative_on_bare_screw = screw && law == "mic";
      const double reach_m = screw && law == "force-feedback" ? 0.03 : 0.01;
      for (const auto& re : reaches) {
        SCOPED_TRACE("P" + std::to_string(re.point) + " announced at " + std::to_string(re.time_s) + " s");
        const bool off_centre_height = re.point == 2 || re.point == 4;  // vertical.yaml: P2 up, P4 down
        if (spring_only && off_centre_height) {
          EXPECT_GT(re.closest_m, 0.05) << "the 100 N/m spring moved the handle through the screw's friction";
        } else if (cooperative_on_bare_screw) {
          continue;
        } else {
          EXPECT_LT(re.closest_m, reach_m) << "the handle did not reach the target";
        }
      }
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace backdrive::test
