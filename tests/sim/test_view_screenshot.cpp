// backdrive-view under Xvfb on a therapy session's log played as from the bus
// (LCM's file:// provider): the screenshot mid-game shows the targets, the
// highlighted current target and the hand's cursor; the one just after game 5
// shows the four score bars in the colours of their scores. The pictures are
// checked by their pixels (the view's own colours), not by looking.
#include "process.hpp"

#include "lcm_log.hpp"

#include "backdrive/runtime/patient_record.hpp"

#include "png_image.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

ProcessResult view(const fs::path& log, const fs::path& png, double after_s, const fs::path& record) {
  return run_process({BACKDRIVE_XVFB_RUN, "-a", "-s", "-screen 0 1280x720x24", std::string(BACKDRIVE_BIN_DIR) + "/backdrive-view",
                      "--lcm-url", "file://" + log.string() + "?speed=0", "--screenshot", png.string(), "--after",
                      std::to_string(after_s), "--patient", record.string(), "--timeout", "120"});
}

TEST(ViewScreenshot, ATherapySessionShowsTargetsCursorAndAfterGameFiveTheScoreBars) {
  ScratchDir dir("view");
  const fs::path record = dir.path / "patient.json";
  const fs::path log = dir.path / "session.lcmlog";
  const auto run = run_process({backdrive_run(), "--config", source_path("robots/manus_000.yaml"), "--task", "therapy",
                                "--patient", record.string(), "--games", "5", "--fast", "--lcm-url", "memq://", "--log",
                                log.string(), "--json"});
  ASSERT_EQ(run.status, 0) << run.err;
  const auto rec = runtime::load_patient_record(record);
  ASSERT_EQ(rec.sessions.back().games.size(), 5U);
  const double game5_end_s = rec.sessions.back().games[4].time_s;

  // Mid-game: 9 targets (blue rings), the current one (yellow), the hand (green).
  const fs::path mid = dir.path / "mid.png";
  const auto r1 = view(log, mid, 20.0, record);
  ASSERT_EQ(r1.status, 0) << r1.err << r1.out;
  const Image a = load_png(mid);
  ASSERT_EQ(a.w, 1280);
  ASSERT_EQ(a.h, 720);
  EXPECT_GT(a.count(120, 150, 220), 400) << "the targets' rings";
  EXPECT_GT(a.count(255, 200, 40), 200) << "the current target";
  EXPECT_GT(a.count(60, 220, 120), 100) << "the hand's cursor";
  EXPECT_EQ(a.count(0xd6, 0x27, 0x28) + a.count(0xf0, 0xa3, 0x0a) + a.count(0x2c, 0xa0, 0x2c), 0) << "no score bars mid-game";

  // Just after game 5: the bars, each in its score's colour (tools::score_colour).
  const fs::path bars = dir.path / "bars.png";
  const auto r2 = view(log, bars, game5_end_s + 1.0, record);
  ASSERT_EQ(r2.status, 0) << r2.err << r2.out;
  const Image b = load_png(bars);
  const auto& g5 = rec.sessions.back().games[4];
  int want_red = 0, want_amber = 0, want_green = 0;
  for (double s : {g5.initiation, g5.moving, g5.aiming, g5.reaching}) {
    (s < 0.5 ? want_red : s < 0.8 ? want_amber : want_green) += s > 0.02 ? 1 : 0;  // a zero score has no bar to see
  }
  const int red = b.count(0xd6, 0x27, 0x28, 0.58, 2), amber = b.count(0xf0, 0xa3, 0x0a, 0.58, 2),
            green = b.count(0x2c, 0xa0, 0x2c, 0.58, 2);
  EXPECT_EQ(red > 0, want_red > 0) << red;
  EXPECT_EQ(amber > 0, want_amber > 0) << amber;
  EXPECT_EQ(green > 0, want_green > 0) << green;
  EXPECT_GT(red + amber + green, 2000) << "four bars, tens of pixels wide";
  if (const char* keep = std::getenv("BACKDRIVE_VIEW_SCREENSHOTS")) {  // docs/images: the pictures themselves
    fs::copy_file(mid, fs::path(keep) / "view-therapy.png", fs::copy_options::overwrite_existing);
    fs::copy_file(bars, fs::path(keep) / "view-scores.png", fs::copy_options::overwrite_existing);
  }
}

TEST(ViewScreenshot, NothingOnTheBusIsAClearErrorNotAHang) {
  ScratchDir dir("view_empty");
  const fs::path empty = dir.path / "empty.lcmlog";
  {
    lcm::LogFile f(empty.string(), "w");  // one message, on another channel
    std::uint8_t byte = 0;
    lcm::LogEvent e{};
    e.channel = "SOMETHING_ELSE";
    e.datalen = 1;
    e.data = &byte;
    ASSERT_EQ(f.writeEvent(&e), 0);
  }
  const auto r = run_process({BACKDRIVE_XVFB_RUN, "-a", std::string(BACKDRIVE_BIN_DIR) + "/backdrive-view", "--lcm-url",
                              "file://" + empty.string() + "?speed=0", "--screenshot", (dir.path / "x.png").string(),
                              "--timeout", "20"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no BD_STATE"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.path / "x.png"));
  // an empty file is LCM's own refusal, named
  const fs::path none = dir.path / "none.lcmlog";
  { lcm::LogFile f(none.string(), "w"); }
  const auto r2 = run_process({BACKDRIVE_XVFB_RUN, "-a", std::string(BACKDRIVE_BIN_DIR) + "/backdrive-view", "--lcm-url",
                               "file://" + none.string() + "?speed=0", "--screenshot", (dir.path / "y.png").string()});
  EXPECT_EQ(r2.status, 2);
  EXPECT_NE(r2.err.find("cannot create LCM on URL"), std::string::npos) << r2.err;
}

}  // namespace
}  // namespace backdrive::test
