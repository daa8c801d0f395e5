// A therapy session as a clinic runs it: backdrive-run --task therapy on 000's
// MIT-MANUS with the simulated patient. The record holds every game, the log
// tells the session's story (task events), the report and its CSV are
// written; the next session starts where the last ended; SIGKILL in the middle
// of a session leaves a record that loads and holds every completed game; a
// corrupt record is refused (exit 2) and left as it was.
#include "backdrive/runtime/patient_record.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "lcm_log.hpp"
#include "process.hpp"

namespace backdrive {
namespace {

namespace fs = std::filesystem;
using test::run_process;

std::vector<std::string> session(const fs::path& record, int games, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {test::backdrive_run(), "--config", test::source_path("robots/manus_000.yaml"),
                                "--task", "therapy", "--patient", record.string(), "--games", std::to_string(games),
                                "--fast", "--lcm-url", "memq://", "--json"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(TherapySession, TwoGamesWriteTheRecordTheLogTheReportAndTheNextSessionGoesOn) {
  test::ScratchDir dir("therapy_session");
  const fs::path record = dir.path / "patient.json";
  const fs::path log = dir.path / "s1.lcmlog";
  const auto r = run_process(session(record, 2, {"--log", log.string()}));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1));
  EXPECT_EQ(j["therapy"]["games"], 2);
  EXPECT_EQ(j["therapy"]["session"], 1);
  EXPECT_EQ(j["controller"], "channel") << "task.therapy.law";
  const runtime::PatientRecord rec = runtime::load_patient_record(record);
  ASSERT_EQ(rec.sessions.size(), 1U);
  const auto& s1 = rec.sessions[0];
  EXPECT_TRUE(s1.complete);
  EXPECT_FALSE(s1.ended_utc.empty());
  ASSERT_EQ(s1.games.size(), 2U);
  EXPECT_EQ(s1.games[0].moves, 16);
  EXPECT_DOUBLE_EQ(s1.games[0].t_m_s, 3.75) << "a new record starts at task.therapy's t_m";
  EXPECT_DOUBLE_EQ(rec.t_m_s, s1.games[1].t_m_after_s) << "the next session starts where this one ended";
  EXPECT_DOUBLE_EQ(rec.k_N_per_m, s1.games[1].k_after_N_per_m);
  // The report and its CSV beside the record.
  const fs::path png = dir.path / "patient-session-1.png";
  const fs::path csv = dir.path / "patient-session-1.csv";
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 10000U);
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 3) << "a header and one row per game";
  // The log's story: every move presented, both games and the session's end.
  const auto decoded = test::read_log(log);
  int move_starts = 0, game_ends = 0, session_ends = 0, initiations = 0, timeouts = 0;
  for (const auto& e : decoded.events) {
    if (e.type != 8) continue;
    move_starts += e.code == 1 ? 1 : 0;
    initiations += e.code == 2 ? 1 : 0;
    timeouts += e.code == 4 ? 1 : 0;
    game_ends += e.code == 5 ? 1 : 0;
    session_ends += e.code == 6 ? 1 : 0;
  }
  EXPECT_EQ(move_starts, 32);
  EXPECT_EQ(game_ends, 2);
  EXPECT_EQ(session_ends, 1);
  EXPECT_GE(initiations + timeouts, 32) << "each move's wall starts by an initiation or a timeout";
  EXPECT_GT(initiations, 16) << "the simulated patient starts most moves by itself (some just after the timeout)";
  // BD_GAME: one message per game, the same numbers as the record (the view's score bars).
  std::vector<backdrive_lcm::lcmt_game> games;
  {
    lcm::LogFile f(log.string(), "r");
    while (const lcm::LogEvent* ev = f.readNextEvent()) {
      if (ev->channel != "BD_GAME") continue;
      backdrive_lcm::lcmt_game g;
      ASSERT_EQ(g.decode(ev->data, 0, ev->datalen), ev->datalen);
      games.push_back(g);
    }
  }
  ASSERT_EQ(games.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& g = games[i];
    const auto& e = s1.games[i];
    EXPECT_EQ(g.game, e.game);
    EXPECT_EQ(g.games, 2);
    EXPECT_EQ(g.moves, e.moves);
    EXPECT_DOUBLE_EQ(g.t_m_s, e.t_m_s);
    EXPECT_DOUBLE_EQ(g.k_N_per_m, e.k_N_per_m);
    EXPECT_DOUBLE_EQ(g.t_m_after_s, e.t_m_after_s);
    EXPECT_DOUBLE_EQ(g.k_after_N_per_m, e.k_after_N_per_m);
    EXPECT_EQ(g.updated, e.updated);
    EXPECT_EQ(g.speed_level, e.speed_level);
    EXPECT_EQ(g.deviation_level, e.deviation_level);
    EXPECT_DOUBLE_EQ(g.initiation, e.initiation);
    EXPECT_DOUBLE_EQ(g.moving, e.moving);
    EXPECT_DOUBLE_EQ(g.aiming, e.aiming);
    EXPECT_DOUBLE_EQ(g.reaching, e.reaching);
    EXPECT_DOUBLE_EQ(g.time_s, e.time_s);
  }

  // Session 2 continues from the record.
  const auto r2 = run_process(session(record, 1));
  ASSERT_EQ(r2.status, 0) << r2.err;
  const runtime::PatientRecord rec2 = runtime::load_patient_record(record);
  ASSERT_EQ(rec2.sessions.size(), 2U);
  EXPECT_EQ(rec2.sessions[1].index, 2);
  ASSERT_EQ(rec2.sessions[1].games.size(), 1U);
  EXPECT_DOUBLE_EQ(rec2.sessions[1].games[0].t_m_s, rec.t_m_s);
  EXPECT_DOUBLE_EQ(rec2.sessions[1].games[0].k_N_per_m, rec.k_N_per_m);
}

TEST(TherapySession, SigkillMidSessionLeavesARecordWithEveryCompletedGame) {
  test::ScratchDir dir("therapy_session");
  const fs::path record = dir.path / "patient.json";
  std::size_t games_seen_before_kill = 0;
  const auto r = run_process(session(record, 20), 0.0, SIGKILL, [&](pid_t pid) {
    // Wait until the record holds three games, then kill the run mid-game.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      try {
        const auto rec = runtime::load_patient_record(record);
        if (!rec.sessions.empty() && rec.sessions.back().games.size() >= 3) {
          games_seen_before_kill = rec.sessions.back().games.size();
          break;
        }
      } catch (const ConfigError&) {
        // not created yet
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150));  // into the next game
    kill(pid, SIGKILL);
  });
  ASSERT_EQ(r.status, 128 + SIGKILL);
  ASSERT_GE(games_seen_before_kill, 3U);
  const runtime::PatientRecord rec = runtime::load_patient_record(record);  // loads: not corrupt
  ASSERT_EQ(rec.sessions.size(), 1U);
  const auto& s = rec.sessions[0];
  EXPECT_FALSE(s.complete);
  EXPECT_TRUE(s.ended_utc.empty());
  ASSERT_GE(s.games.size(), games_seen_before_kill);
  EXPECT_LT(s.games.size(), 20U);
  for (std::size_t i = 0; i < s.games.size(); ++i) {
    EXPECT_EQ(s.games[i].game, static_cast<int>(i) + 1);
    EXPECT_EQ(s.games[i].moves, 16) << "every game on record is whole";
  }
  EXPECT_DOUBLE_EQ(rec.t_m_s, s.games.back().t_m_after_s);
  // The next session starts from the last completed game.
  const auto r2 = run_process(session(record, 1));
  ASSERT_EQ(r2.status, 0) << r2.err;
  const auto rec2 = runtime::load_patient_record(record);
  ASSERT_EQ(rec2.sessions.size(), 2U);
  EXPECT_DOUBLE_EQ(rec2.sessions[1].games[0].t_m_s, rec.t_m_s);
}

TEST(TherapySession, ACorruptRecordIsRefusedAndLeftAsItWas) {
  test::ScratchDir dir("therapy_session");
  const fs::path record = dir.path / "patient.json";
  const std::string garbage = "{\"format\": \"backdrive-patient-record\", \"version\": 1, \"patient_id\": ";
  std::ofstream(record) << garbage;
  const auto r = run_process(session(record, 1));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(record.string()), std::string::npos) << r.err;
  EXPECT_EQ(test::slurp(record), garbage) << "never silently reset";
}

TEST(TherapySession, TherapyNeedsAPatientAndThePatientNeedsTherapy) {
  const auto r = run_process({test::backdrive_run(), "--config", test::source_path("robots/manus_000.yaml"), "--task",
                              "therapy", "--fast", "--lcm-url", "memq://"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--patient"), std::string::npos) << r.err;
  const auto r2 = run_process({test::backdrive_run(), "--config", test::source_path("robots/manus_000.yaml"),
                               "--patient", "/tmp/x.json", "--fast", "--duration", "0.1", "--lcm-url", "memq://"});
  EXPECT_EQ(r2.status, 2);
  EXPECT_NE(r2.err.find("--task therapy"), std::string::npos) << r2.err;
}

}  // namespace
}  // namespace backdrive
