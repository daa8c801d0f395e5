// The patient record (runtime/include/backdrive/runtime/patient_record.hpp):
// - a record saved and loaded again is the same, field by field;
// - create_patient_record refuses to overwrite; a missing file is told apart;
// - every kind of corruption is refused with the file and the JSON path of the
//   offending value, and the file is left as it was (never reset);
// - saving refuses what loading would refuse, and a failed save leaves neither
//   a changed record nor a temporary file;
// - atomicity: a child rewriting the record in a tight loop is SIGKILLed at
//   random moments; after every kill the record loads and holds a whole prefix
//   of what was written.
#include "backdrive/runtime/patient_record.hpp"

#include <gtest/gtest.h>

#include "process.hpp"
#include <nlohmann/json.hpp>

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using backdrive::ConfigError;
using namespace backdrive::runtime;
using json = nlohmann::ordered_json;


using backdrive::test::slurp;

void spit(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp-") != std::string::npos) names.push_back(n);
  }
  return names;
}

/// Game n of a deterministic sequence (values that do not print short).
GameEntry game_number(int n) {
  GameEntry g;
  g.game = n;
  g.time_s = 61.25 * n + 1.0 / 3.0;
  g.t_m_s = 3.75 - 0.0625 * std::sqrt(static_cast<double>(n));
  g.k_N_per_m = 215.0 - 0.1 * n;
  g.t_m_after_s = g.t_m_s - 0.01;
  g.k_after_N_per_m = g.k_N_per_m + 0.7;
  g.moves = 16 + n % 3;
  g.speed_score = 0.1 * n - 1.0;
  g.deviation_score = std::exp(-0.01 * n);
  g.speed_level = n % 5 - 2;
  g.deviation_level = (3 * n) % 4;
  g.updated = n % 2 == 0;
  g.initiation = std::fmod(0.37 * n, 1.0);
  g.moving = std::fmod(0.53 * n + 0.1, 1.0);
  g.aiming = std::fmod(0.71 * n + 0.2, 1.0);
  g.reaching = std::fmod(0.13 * n + 0.3, 1.0);
  return g;
}

PatientRecord sample_record() {
  PatientRecord r;
  r.patient_id = "P-0042";
  r.notes = "left hemiparesis; \"quoted\" notes, ünïcode";
  r.t_m_s = 2.25;
  r.k_N_per_m = 155.0;
  for (int s = 1; s <= 3; ++s) {
    SessionEntry e;
    e.index = s;
    e.started_utc = "2024-05-0" + std::to_string(s) + "T09:14:00Z";
    e.ended_utc = s < 3 ? "2024-05-0" + std::to_string(s) + "T09:52:31Z" : "";
    e.log_file = "logs/P-0042/session-" + std::to_string(s) + ".lcm";
    e.complete = s < 3;
    for (int g = 1; g <= (s < 3 ? 20 : 7); ++g) e.games.push_back(game_number(g + 100 * s));
    for (std::size_t g = 0; g < e.games.size(); ++g) e.games[g].game = static_cast<int>(g) + 1;
    r.sessions.push_back(e);
  }
  return r;
}

void expect_same_game(const GameEntry& a, const GameEntry& b, const std::string& where) {
  EXPECT_EQ(a.game, b.game) << where;
  EXPECT_EQ(a.time_s, b.time_s) << where;
  EXPECT_EQ(a.t_m_s, b.t_m_s) << where;
  EXPECT_EQ(a.k_N_per_m, b.k_N_per_m) << where;
  EXPECT_EQ(a.t_m_after_s, b.t_m_after_s) << where;
  EXPECT_EQ(a.k_after_N_per_m, b.k_after_N_per_m) << where;
  EXPECT_EQ(a.moves, b.moves) << where;
  EXPECT_EQ(a.speed_score, b.speed_score) << where;
  EXPECT_EQ(a.deviation_score, b.deviation_score) << where;
  EXPECT_EQ(a.speed_level, b.speed_level) << where;
  EXPECT_EQ(a.deviation_level, b.deviation_level) << where;
  EXPECT_EQ(a.updated, b.updated) << where;
  EXPECT_EQ(a.initiation, b.initiation) << where;
  EXPECT_EQ(a.moving, b.moving) << where;
  EXPECT_EQ(a.aiming, b.aiming) << where;
  EXPECT_EQ(a.reaching, b.reaching) << where;
}

TEST(PatientRecord, RoundTripKeepsEveryFieldExactly) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "P-0042.json";
  const PatientRecord a = sample_record();
  save_patient_record(path, a);
  const PatientRecord b = load_patient_record(path);
  EXPECT_EQ(b.version, 1);
  EXPECT_EQ(b.patient_id, a.patient_id);
  EXPECT_EQ(b.notes, a.notes);
  EXPECT_EQ(b.t_m_s, a.t_m_s);
  EXPECT_EQ(b.k_N_per_m, a.k_N_per_m);
  ASSERT_EQ(b.sessions.size(), 3U);
  for (std::size_t s = 0; s < 3; ++s) {
    EXPECT_EQ(b.sessions[s].index, a.sessions[s].index);
    EXPECT_EQ(b.sessions[s].started_utc, a.sessions[s].started_utc);
    EXPECT_EQ(b.sessions[s].ended_utc, a.sessions[s].ended_utc);
    EXPECT_EQ(b.sessions[s].log_file, a.sessions[s].log_file);
    EXPECT_EQ(b.sessions[s].complete, a.sessions[s].complete);
    ASSERT_EQ(b.sessions[s].games.size(), a.sessions[s].games.size());
    for (std::size_t g = 0; g < a.sessions[s].games.size(); ++g) {
      expect_same_game(b.sessions[s].games[g], a.sessions[s].games[g],
                       "session " + std::to_string(s + 1) + " game " + std::to_string(g + 1));
    }
  }
  // Human-readable: indented, the format and version first.
  const std::string text = slurp(path);
  EXPECT_EQ(text.rfind("{\n  \"format\": \"backdrive-patient-record\",\n  \"version\": 1,", 0), 0U) << text.substr(0, 80);
  EXPECT_NE(text.find("\n      \"games\": [\n"), std::string::npos);
  // Saving the loaded record again gives the same bytes.
  EXPECT_EQ(patient_record_json(b), text);
  EXPECT_TRUE(temporaries(dir.path).empty());
  // A new record is readable only by its owner (health data).
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600U);
}

TEST(PatientRecord, CreateRefusesToOverwriteAndAMissingFileIsToldApart) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "new.json";
  EXPECT_FALSE(patient_record_exists(path));
  try {
    (void)load_patient_record(path);
    FAIL() << "a missing record loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_NE(e.problem().find("does not exist"), std::string::npos) << e.what();
  }
  const PatientRecord made = create_patient_record(path, "P-0007", 3.75, 215.0);
  EXPECT_TRUE(patient_record_exists(path));
  const PatientRecord loaded = load_patient_record(path);
  EXPECT_EQ(loaded.patient_id, "P-0007");
  EXPECT_EQ(loaded.t_m_s, 3.75);
  EXPECT_EQ(loaded.k_N_per_m, 215.0);
  EXPECT_TRUE(loaded.sessions.empty());
  EXPECT_EQ(made.patient_id, loaded.patient_id);

  PatientRecord grown = loaded;
  grown.sessions.push_back(sample_record().sessions[0]);
  save_patient_record(path, grown);
  const std::string before = slurp(path);
  try {
    (void)create_patient_record(path, "P-0007", 1.0, 1.0);
    FAIL() << "create overwrote a record";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_NE(e.problem().find("a file exists there already"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(path), before);
  // Even a file that is not a record is not overwritten.
  spit(dir.path / "other.txt", "not mine");
  EXPECT_THROW((void)create_patient_record(dir.path / "other.txt", "P-1", 1.0, 1.0), ConfigError);
  EXPECT_EQ(slurp(dir.path / "other.txt"), "not mine");
  // Bad starting values are refused before anything is written.
  EXPECT_THROW((void)create_patient_record(dir.path / "bad.json", "P-1", 0.0, 1.0), ConfigError);
  EXPECT_THROW((void)create_patient_record(dir.path / "bad.json", "", 1.0, 1.0), ConfigError);
  EXPECT_FALSE(patient_record_exists(dir.path / "bad.json"));
  EXPECT_TRUE(temporaries(dir.path).empty());
}

struct Corruption {
  const char* what;
  std::function<std::string(const std::string& good_text)> make;
  std::string element;   // the JSON path the error must name
  std::string problem;   // a piece of the reason
};

std::string edit(const std::string& text, const std::function<void(json&)>& f) {
  json j = json::parse(text);
  f(j);
  return j.dump(2);
}

TEST(PatientRecord, EveryKindOfCorruptionIsRefusedNamingTheFileAndTheField) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path good_path = dir.path / "good.json";
  save_patient_record(good_path, sample_record());
  const std::string good = slurp(good_path);
  const std::vector<Corruption> cases{
      {"truncated", [](const std::string& t) { return t.substr(0, t.size() / 2); }, "(file)", "truncated"},
      {"truncated by one byte", [](const std::string& t) { return t.substr(0, t.size() - 2); }, "(file)", "not JSON"},
      {"garbage", [](const std::string&) { return std::string("\x7f" "ELF\x01\x02 binary garbage", 20); }, "(file)",
       "not JSON: error at byte 1"},
      {"empty", [](const std::string&) { return std::string(); }, "(file)", "empty"},
      {"a JSON array", [](const std::string&) { return std::string("[1, 2, 3]"); }, "(top level)", "expected a JSON object"},
      {"another format", [](const std::string&) { return std::string(R"({"format": "backdrive-robot", "version": 1})"); },
       "format", "not a patient record"},
      {"no format", [](const std::string&) { return std::string(R"({"patient_id": "P-1"})"); }, "format", "missing"},
      {"newer version", [](const std::string& t) { return edit(t, [](json& j) { j["version"] = 2; }); }, "version",
       "the file is version 2 (written by a newer backdrive?)"},
      {"version as text", [](const std::string& t) { return edit(t, [](json& j) { j["version"] = "1"; }); }, "version",
       "expected an integer"},
      {"negative t_m", [](const std::string& t) { return edit(t, [](json& j) { j["t_m_s"] = -2.25; }); }, "t_m_s",
       "expected a finite number > 0, found the number -2.25"},
      {"zero t_m", [](const std::string& t) { return edit(t, [](json& j) { j["t_m_s"] = 0.0; }); }, "t_m_s", "> 0"},
      {"negative k", [](const std::string& t) { return edit(t, [](json& j) { j["k_N_per_m"] = -1.0; }); }, "k_N_per_m",
       ">= 0"},
      {"NaN written as null",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][1]["games"][4]["t_m_s"] = nullptr; }); },
       "sessions[1].games[4].t_m_s", "found null (a NaN or an infinity is written as null)"},
      {"infinity as 1e999", [](const std::string& t) {
         std::string s = edit(t, [](json& j) { j["sessions"][0]["games"][2]["k_N_per_m"] = 12345.5; });
         return s.replace(s.find("12345.5"), 7, "1e999");
       },
       "(file)", "not JSON a record can hold: number overflow parsing '1e999'"},
      {"a number as text",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][0]["k_N_per_m"] = "155"; }); },
       "sessions[0].games[0].k_N_per_m", "found the string \"155\""},
      {"negative k after",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][2]["k_after_N_per_m"] = -3.0; }); },
       "sessions[0].games[2].k_after_N_per_m", ">= 0"},
      {"a score above 1",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][2]["games"][6]["reaching"] = 1.5; }); },
       "sessions[2].games[6].reaching", "in 0..1"},
      {"a fractional move count",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][1]["moves"] = 16.5; }); },
       "sessions[0].games[1].moves", "expected an integer >= 0"},
      {"a game missing",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"].erase(2); }); },
       "sessions[0].games[2].game", "expected 3 (games are numbered 1, 2, ... in order), found 4"},
      {"a session renumbered", [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][1]["index"] = 5; }); },
       "sessions[1].index", "expected 2"},
      {"a field missing",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][1]["games"][19].erase("deviation_level"); }); },
       "sessions[1].games[19].deviation_level", "missing"},
      {"an unknown field (a typo)",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][0]["stifness"] = 1.0; }); },
       "sessions[0].games[0].stifness", "unknown field"},
      {"games not an array", [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"] = 20; }); },
       "sessions[0].games", "expected an array, found the integer 20"},
      {"a bad time", [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["started_utc"] = "May 2nd"; }); },
       "sessions[0].started_utc", "YYYY-MM-DDTHH:MM:SSZ"},
      {"complete without an end",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["ended_utc"] = ""; }); },
       "sessions[0].ended_utc", "a complete session needs the time it ended"},
      {"session time going back",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][3]["time_s"] = 1.0; }); },
       "sessions[0].games[3].time_s", "went back"},
      {"no patient id", [](const std::string& t) { return edit(t, [](json& j) { j["patient_id"] = ""; }); }, "patient_id",
       "must not be empty"},
      {"updated as 1",
       [](const std::string& t) { return edit(t, [](json& j) { j["sessions"][0]["games"][0]["updated"] = 1; }); },
       "sessions[0].games[0].updated", "expected true or false"},
  };
  for (const Corruption& c : cases) {
    const fs::path path = dir.path / "corrupt.json";
    const std::string text = c.make(good);
    spit(path, text);
    try {
      (void)load_patient_record(path);
      ADD_FAILURE() << c.what << ": loaded";
    } catch (const ConfigError& e) {
      if (std::getenv("BACKDRIVE_SHOW_ERRORS") != nullptr) std::printf("%-28s %s\n", c.what, e.what());
      EXPECT_EQ(e.file(), path.string()) << c.what;
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << c.what << ": " << e.what();
      if (!c.element.empty()) {
        EXPECT_EQ(e.element(), c.element) << c.what << ": " << e.what();
      }
      EXPECT_NE(e.problem().find(c.problem), std::string::npos) << c.what << ": " << e.what();
    }
    EXPECT_EQ(slurp(path), text) << c.what << ": a refused record is left as it was";
  }
}

TEST(PatientRecord, NotJsonNamesTheByteOffsetOfTheParseError) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "p.json";
  spit(path, "{\"format\": \"backdrive-patient-record\", \"version\": 1,,}");
  try {
    (void)load_patient_record(path);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("not JSON: error at byte 53 (counting from 1) of 54:"), std::string::npos) << e.what();
    EXPECT_EQ(e.problem().find("[json.exception"), std::string::npos) << "no library prefix: " << e.what();
  }
  fs::create_directory(dir.path / "a_folder");
  try {
    (void)load_patient_record(dir.path / "a_folder");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("not a regular file"), std::string::npos) << e.what();
  }
}

TEST(PatientRecord, SaveRefusesWhatLoadWouldRefuseAndLeavesTheOldRecord) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "p.json";
  PatientRecord r = sample_record();
  save_patient_record(path, r);
  const std::string before = slurp(path);
  const auto refused = [&](const PatientRecord& bad, const std::string& element, const std::string& problem) {
    try {
      save_patient_record(path, bad);
      ADD_FAILURE() << element << ": saved";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), path.string());
      EXPECT_EQ(e.element(), element) << e.what();
      EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
    }
    EXPECT_EQ(slurp(path), before);
  };
  PatientRecord bad = r;
  bad.sessions[1].games[4].t_m_s = std::nan("");
  refused(bad, "sessions[1].games[4].t_m_s", "found NaN");
  bad = r;
  bad.k_N_per_m = -std::numeric_limits<double>::infinity();
  refused(bad, "k_N_per_m", "-infinity");
  bad = r;
  bad.sessions[0].games[7].game = 9;
  refused(bad, "sessions[0].games[7].game", "expected 8");
  bad = r;
  bad.version = 2;
  refused(bad, "version", "version 2");
  bad = r;
  bad.notes = std::string("\xff\xfe not UTF-8");
  refused(bad, "(strings)", "UTF-8");
  EXPECT_TRUE(temporaries(dir.path).empty());
}

TEST(PatientRecord, SaveKeepsTheModeOfTheRecordItReplaces) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "p.json";
  save_patient_record(path, sample_record());
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  save_patient_record(path, sample_record());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640U);
}

TEST(PatientRecord, AFailedWriteRemovesItsTemporaryFileAndSaysWhy) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "p.json";
  save_patient_record(path, create_patient_record(dir.path / "small.json", "P-1", 2.0, 100.0));
  const std::string before = slurp(path);
  ASSERT_LT(before.size(), 4096U);
  // A child limited to 4 KiB per file: the big record's write fails with EFBIG
  // after the temporary file exists.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      save_patient_record(path, sample_record());
      ::_exit(10);  // the write should have failed
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      if (what.find(std::strerror(EFBIG)) == std::string::npos) ::_exit(11);
      if (what.find("writing the temporary file") == std::string::npos) ::_exit(12);
      if (e.element() != "save") ::_exit(13);
      ::_exit(0);
    } catch (...) {
      ::_exit(14);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: saved anyway, 11/12/13: the message does not say what failed, 14: another exception";
  EXPECT_EQ(slurp(path), before) << "the record under the real name is the old one";
  EXPECT_TRUE(temporaries(dir.path).empty()) << "the temporary file was removed";
  // A folder that does not exist: the error names it and errno's text.
  try {
    save_patient_record(dir.path / "no_such_folder" / "p.json", sample_record());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("cannot create a temporary file in " + (dir.path / "no_such_folder").string()), std::string::npos)
        << e.what();
    EXPECT_NE(e.problem().find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
}

// The child: from the record's current games, append game n+1, n+2, ... and save
// after each, as fast as it can, until killed; a byte down `saved_fd` after each
// save. notes says how many games the record holds, so a record mixing two
// saves would show.
[[noreturn]] void rewrite_forever(const fs::path& path, int saved_fd) {
  try {
    PatientRecord r = load_patient_record(path);
    if (r.sessions.empty()) {
      SessionEntry s;
      s.index = 1;
      s.started_utc = "2024-05-02T09:14:00Z";
      s.log_file = "session-1.lcm";
      r.sessions.push_back(s);
    }
    for (;;) {
      auto& games = r.sessions[0].games;
      games.push_back(game_number(static_cast<int>(games.size()) + 1));
      r.notes = "games " + std::to_string(games.size());
      r.t_m_s = games.back().t_m_after_s;
      r.k_N_per_m = games.back().k_after_N_per_m;
      save_patient_record(path, r);
      (void)!::write(saved_fd, "s", 1);
    }
  } catch (...) {
    ::_exit(3);
  }
}

TEST(PatientRecord, SigkillAtRandomMomentsLeavesAWholePrefixOfTheGames) {
  backdrive::test::ScratchDir dir("patient_record");
  const fs::path path = dir.path / "p.json";
  (void)create_patient_record(path, "P-KILL", 3.75, 215.0);
  std::mt19937 rng(20240502);
  // After the child's first save: a save takes a few ms (two fsyncs), so these
  // moments fall between saves, in the middle of writing or syncing, and at the rename.
  std::uniform_int_distribution<int> delay_us(0, 30000);
  std::size_t held = 0;
  constexpr int kRounds = 16;
  for (int round = 0; round < kRounds; ++round) {
    int saved[2];
    ASSERT_EQ(::pipe(saved), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(saved[0]);
      rewrite_forever(path, saved[1]);
    }
    ::close(saved[1]);
    pollfd first{saved[0], POLLIN, 0};
    const int ready = ::poll(&first, 1, 20000);
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ::close(saved[0]);
    ASSERT_EQ(ready, 1) << "round " << round << ": the writer did not save within 20 s";
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "round " << round << ": the writer stopped by itself (status " << status << ")";

    PatientRecord r;
    ASSERT_NO_THROW(r = load_patient_record(path)) << "round " << round;
    EXPECT_EQ(r.patient_id, "P-KILL");
    ASSERT_EQ(r.sessions.size(), 1U) << "round " << round;
    const std::size_t n = r.sessions[0].games.size();
    EXPECT_GT(n, held) << "round " << round << ": the save the child reported is not in the record";
    held = n;
    EXPECT_EQ(r.notes, "games " + std::to_string(n)) << "round " << round << ": the record mixes two saves";
    for (std::size_t g = 0; g < n; ++g) {
      expect_same_game(r.sessions[0].games[g], game_number(static_cast<int>(g) + 1),
                       "round " + std::to_string(round) + " game " + std::to_string(g + 1));
    }
    EXPECT_EQ(r.t_m_s, r.sessions[0].games.back().t_m_after_s);
  }
  // Temporaries left by kills mid-save do not matter to loading (checked above,
  // each round) and are never more than one per kill.
  const std::size_t left = temporaries(dir.path).size();
  EXPECT_LE(left, static_cast<std::size_t>(kRounds));
  std::printf("[          ] %zu games after %d kills, %zu of them mid-save (a temporary file left)\n", held, kRounds, left);
}

TEST(PatientRecord, UtcTimestampHasTheRecordsForm) {
  EXPECT_EQ(utc_timestamp(std::chrono::system_clock::time_point{}), "1970-01-01T00:00:00Z");
  EXPECT_EQ(utc_timestamp(std::chrono::system_clock::time_point{std::chrono::seconds(1714641240)}), "2024-05-02T09:14:00Z");
}

}  // namespace
