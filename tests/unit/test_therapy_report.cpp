// The therapist's session report (tools/common/therapy_report.hpp) and the one
// gnuplot runner (tools/common/gnuplot.hpp):
// - a synthetic 20-game session gives a CSV of 20 rows that read back to the
//   record's numbers exactly;
// - the page is a PNG (magic bytes, IHDR size) of plausible size, and its SVG
//   holds the titles, the patient, the bars after games 5..20 with their values;
// - a short session shows only the bars it has; one session has no figure across sessions;
// - an unknown extension, a session the record lacks, a missing gnuplot and a
//   failing gnuplot are refused with clear messages.
#include "gnuplot.hpp"
#include "therapy_report.hpp"

#include <gtest/gtest.h>

#include "process.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace backdrive::runtime;
using backdrive::tools::GnuplotError;
using backdrive::tools::ReportError;

using backdrive::test::slurp;

/// A session like 000 Fig. 5's first one: t_m from 3.75 s and k from 215 N/m
/// down, the scores climbing; game 12-14 slower (t_m up), aiming better (k down).
SessionEntry synthetic_session(int index, int games, double t_m0, double k0) {
  SessionEntry s;
  s.index = index;
  s.started_utc = "2024-05-0" + std::to_string(index) + "T09:14:00Z";
  s.ended_utc = games >= 20 ? "2024-05-0" + std::to_string(index) + "T09:52:31Z" : "";
  s.log_file = "logs/P-0042/session-" + std::to_string(index) + ".lcm";
  s.complete = games >= 20;
  double t_m = t_m0, k = k0;
  for (int n = 1; n <= games; ++n) {
    GameEntry g;
    g.game = n;
    g.time_s = 115.5 * n;
    g.t_m_s = t_m;
    g.k_N_per_m = k;
    const bool slower = n >= 12 && n <= 14;
    g.t_m_after_s = slower ? t_m + 0.05 : t_m - 0.03;
    g.k_after_N_per_m = slower ? k - 3.0 : k - 0.8;
    g.moves = 16;
    g.speed_score = 1.0 + 0.01 * n;
    g.deviation_score = 0.02 - 0.0005 * n;
    g.speed_level = slower ? -1 : 1;
    g.deviation_level = n % 3;
    g.updated = true;
    g.initiation = std::min(1.0, 0.45 + 0.03 * n);
    g.moving = std::min(1.0, 0.30 + 0.035 * n);
    g.aiming = std::min(1.0, 0.20 + 0.04 * n);
    g.reaching = std::min(1.0, 0.55 + 0.02 * n);
    s.games.push_back(g);
    t_m = g.t_m_after_s;
    k = g.k_after_N_per_m;
  }
  return s;
}

PatientRecord synthetic_record(int sessions, int games_in_last) {
  PatientRecord r;
  r.patient_id = "P-0042";
  r.t_m_s = 3.75;
  r.k_N_per_m = 215.0;
  for (int i = 1; i <= sessions; ++i) {
    const SessionEntry s = synthetic_session(i, i == sessions ? games_in_last : 20, r.t_m_s, r.k_N_per_m);
    if (!s.games.empty()) {
      r.t_m_s = s.games.back().t_m_after_s;
      r.k_N_per_m = s.games.back().k_after_N_per_m;
    }
    r.sessions.push_back(s);
  }
  return r;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, sep)) out.push_back(cell);
  return out;
}

std::uint32_t be32(const std::string& b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
}

TEST(TherapyReport, CsvHasOneRowPerGameWithTheRecordsNumbers) {
  backdrive::test::ScratchDir dir("therapy_report");
  const PatientRecord r = synthetic_record(1, 20);
  const fs::path csv = dir.path / "session-1.csv";
  backdrive::tools::write_session_csv(r, 1, csv);
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, backdrive::tools::session_csv_header());
  const std::vector<std::string> header = split(line, ',');
  ASSERT_EQ(header.size(), 16U);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) rows.push_back(split(line, ','));
  ASSERT_EQ(rows.size(), 20U);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const GameEntry& g = r.sessions[0].games[i];
    const auto& c = rows[i];
    ASSERT_EQ(c.size(), 16U) << "row " << i;
    const auto d = [&](int col) { return std::stod(c[static_cast<std::size_t>(col)]); };
    EXPECT_EQ(std::stoi(c[0]), g.game);
    EXPECT_EQ(d(1), g.time_s);
    EXPECT_EQ(d(2), g.t_m_s) << "row " << i << ": " << c[2];
    EXPECT_EQ(d(3), g.k_N_per_m);
    EXPECT_EQ(d(4), g.t_m_after_s);
    EXPECT_EQ(d(5), g.k_after_N_per_m);
    EXPECT_EQ(std::stoi(c[6]), g.moves);
    EXPECT_EQ(d(7), g.speed_score);
    EXPECT_EQ(d(8), g.deviation_score);
    EXPECT_EQ(std::stoi(c[9]), g.speed_level);
    EXPECT_EQ(std::stoi(c[10]), g.deviation_level);
    EXPECT_EQ(c[11], g.updated ? "1" : "0");
    EXPECT_EQ(d(12), g.initiation);
    EXPECT_EQ(d(13), g.moving);
    EXPECT_EQ(d(14), g.aiming);
    EXPECT_EQ(d(15), g.reaching);
  }
  // Spot values by hand: game 1 starts at 3.75 s and 215 N/m; game 13 is one of the slower ones.
  EXPECT_EQ(rows[0][2], "3.75");
  EXPECT_EQ(rows[0][3], "215");
  EXPECT_EQ(rows[12][9], "-1");
  EXPECT_THROW(backdrive::tools::write_session_csv(r, 2, dir.path / "no.csv"), ReportError);
}

TEST(TherapyReport, PageIsAPngOfPlausibleSize) {
  backdrive::test::ScratchDir dir("therapy_report");
  const PatientRecord r = synthetic_record(3, 20);
  const fs::path png = dir.path / "session-3.png";
  backdrive::tools::write_session_report(r, 3, png);
  ASSERT_TRUE(fs::exists(png));
  const std::string b = slurp(png);
  ASSERT_GE(b.size(), 24U);
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(b.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(b, 16), 1200U) << "width";
  EXPECT_EQ(be32(b, 20), 84U + 430U + 370U + 370U + 26U) << "height: header, bars, t_m and k, across sessions, footer";
  EXPECT_GT(b.size(), 40000U) << "four panels of bars, curves and text";
  EXPECT_LT(b.size(), 3000000U);
  // Kept for a person to look at when the test is run by hand.
  if (const char* keep = std::getenv("BACKDRIVE_KEEP_REPORT")) fs::copy_file(png, keep, fs::copy_options::overwrite_existing);
}

TEST(TherapyReport, SvgHoldsTheTitlesTheBarsAndTheirValues) {
  backdrive::test::ScratchDir dir("therapy_report");
  const PatientRecord r = synthetic_record(3, 20);
  const fs::path svg = dir.path / "session-2.svg";
  backdrive::tools::write_session_report(r, 2, svg);
  const std::string t = slurp(svg);
  ASSERT_NE(t.find("<svg"), std::string::npos);
  for (const char* s : {"Patient P-0042", "session 2 of 3", "2024-05-02 09:14 UTC", "20 games", "(a) Scores shown to the patient",
                        "(b) Move time", "(c) Aim stiffness", "(d) Move time and stiffness at the end of each session",
                        "after game 5", "after game 10", "after game 15", "after game 20", "this session", "below 0.5"}) {
    EXPECT_NE(t.find(s), std::string::npos) << s;
  }
  // The value labels of the bars after game 20: initiation 1.00 (capped), moving 1.00, aiming 1.00, reaching 0.95.
  EXPECT_NE(t.find(">0.95<"), std::string::npos);
  // After game 5: initiation 0.60 (amber), moving 0.475 -> "0.47"/"0.48" (red), aiming 0.40 (red), reaching 0.65 (amber).
  EXPECT_NE(t.find(">0.60<"), std::string::npos);
  EXPECT_NE(t.find(">0.40<"), std::string::npos);
  // Bars are filled in the performance colours.
  EXPECT_NE(t.find("rgb(214,  39,  40)"), std::string::npos) << "red";
  EXPECT_NE(t.find("rgb(240, 163,  10)"), std::string::npos) << "amber";
  EXPECT_NE(t.find("rgb( 44, 160,  44)"), std::string::npos) << "green";
}

TEST(TherapyReport, AShortSessionShowsTheBarsItHasAndOneSessionNoFigureAcross) {
  backdrive::test::ScratchDir dir("therapy_report");
  const PatientRecord r = synthetic_record(1, 12);
  const fs::path svg = dir.path / "short.svg";
  backdrive::tools::write_session_report(r, 1, svg);
  const std::string t = slurp(svg);
  EXPECT_NE(t.find("after game 5"), std::string::npos);
  EXPECT_NE(t.find("after game 10"), std::string::npos);
  EXPECT_EQ(t.find("after game 15"), std::string::npos);
  EXPECT_NE(t.find("game 15 not played"), std::string::npos);
  EXPECT_NE(t.find("not ended"), std::string::npos) << "the session has no end time";
  EXPECT_EQ(t.find("(d) Move time"), std::string::npos) << "one session: no figure across sessions";
  if (const char* keep = std::getenv("BACKDRIVE_KEEP_REPORT")) {
    backdrive::tools::write_session_report(r, 1, std::string(keep) + ".short.png");
  }
  // No games at all still draws a page that says so.
  PatientRecord empty = synthetic_record(2, 0);
  backdrive::tools::write_session_report(empty, 2, dir.path / "empty.svg");
  const std::string e = slurp(dir.path / "empty.svg");
  EXPECT_NE(e.find("no scores yet"), std::string::npos);
  EXPECT_NE(e.find("no games played"), std::string::npos);
  EXPECT_NE(e.find("(d) Move time"), std::string::npos);
  if (const char* keep = std::getenv("BACKDRIVE_KEEP_REPORT")) {
    backdrive::tools::write_session_report(empty, 2, std::string(keep) + ".empty.png");
  }
}

TEST(TherapyReport, BadRequestsAreRefusedClearly) {
  backdrive::test::ScratchDir dir("therapy_report");
  const PatientRecord r = synthetic_record(2, 20);
  for (const char* name : {"report.jpg", "report", "report.pdf"}) {
    try {
      backdrive::tools::write_session_report(r, 1, dir.path / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const GnuplotError& e) {
      EXPECT_NE(std::string(e.what()).find(".png or .svg"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir.path / name));
  }
  EXPECT_NO_THROW(backdrive::tools::write_session_report(r, 1, dir.path / "UPPER.PNG"));
  try {
    backdrive::tools::write_session_report(r, 3, dir.path / "r.png");
    FAIL();
  } catch (const ReportError& e) {
    EXPECT_NE(std::string(e.what()).find("no session 3 in the record (it has sessions 1..2)"), std::string::npos) << e.what();
  }
}

TEST(Gnuplot, AMissingGnuplotAndAFailingScriptAreToldApart) {
  backdrive::test::ScratchDir dir("therapy_report");
  const fs::path out = dir.path / "x.png";
  const std::string script = backdrive::tools::gnuplot_terminal(out, 200, 100);
  {
    const std::string saved = std::getenv("PATH") ? std::getenv("PATH") : "";
    ::setenv("PATH", dir.path.c_str(), 1);  // an empty folder: no gnuplot
    try {
      backdrive::tools::run_gnuplot(script + "plot x\n", out);
      ADD_FAILURE() << "ran without gnuplot";
    } catch (const GnuplotError& e) {
      EXPECT_EQ(std::string(e.what()), "gnuplot not found: install gnuplot-nox (tools/quickstart.sh deps)");
    }
    ::setenv("PATH", saved.c_str(), 1);
  }
  try {
    backdrive::tools::run_gnuplot(script + "plot no_such_function(x)\n", out);
    FAIL() << "a failing script passed";
  } catch (const GnuplotError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(out.string()), std::string::npos) << w;
    EXPECT_NE(w.find("exit status"), std::string::npos) << w;
    EXPECT_NE(w.find("no_such_function"), std::string::npos) << "gnuplot's own words: " << w;
  }
  // A script that draws nothing into the output is an error too.
  const fs::path nothing = dir.path / "nothing.png";
  EXPECT_THROW(backdrive::tools::run_gnuplot("print 'hello'\n", nothing), GnuplotError);
  // A script far larger than a pipe's buffer goes through whole.
  std::string big = script + "$d << EOD\n";
  for (int i = 0; i < 200000; ++i) big += std::to_string(i) + " " + std::to_string(i % 97) + "\n";
  big += "EOD\nplot $d using 1:2 with dots notitle\n";
  EXPECT_NO_THROW(backdrive::tools::run_gnuplot(big, out));
  EXPECT_GT(fs::file_size(out), 0U);
  // gnuplot stopping early (exit mid-script) does not kill us with SIGPIPE.
  std::string early = "exit status 3\n" + std::string(1 << 20, '#') + "\n";
  EXPECT_THROW(backdrive::tools::run_gnuplot(early, out), GnuplotError);
}

}  // namespace
