// The therapist's session report (therapy_report.hpp): a CSV per session and
// one gnuplot page. The page's data go in inline data blocks ($name << EOD), so
// the script alone draws it.
#include "therapy_report.hpp"

#include "gnuplot.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace backdrive::tools {

namespace fs = std::filesystem;
using runtime::GameEntry;
using runtime::PatientRecord;
using runtime::SessionEntry;

namespace {

/// The shortest text that reads back as the same double (locale-independent).
std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// printf-style text for labels ("%.2f").
std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

const SessionEntry& find_session(const PatientRecord& record, int session_index) {
  for (const SessionEntry& s : record.sessions) {
    if (s.index == session_index) return s;
  }
  const std::string have = record.sessions.empty()
                               ? std::string("it has no sessions")
                               : "it has sessions 1.." + std::to_string(record.sessions.size());
  throw ReportError("patient " + record.patient_id + ": no session " + std::to_string(session_index) + " in the record (" +
                    have + ")");
}

/// "2024-05-02T09:14:00Z" -> "2024-05-02 09:14 UTC" (anything else as it is).
std::string readable_utc(const std::string& t) {
  if (t.size() == 20 && t[10] == 'T' && t[19] == 'Z') return t.substr(0, 10) + " " + t.substr(11, 5) + " UTC";
  return t;
}

const char* kScoreNames[4] = {"initiate", "move", "aim", "reach"};

double score_of(const GameEntry& g, int which) {
  switch (which) {
    case 0: return g.initiation;
    case 1: return g.moving;
    case 2: return g.aiming;
    default: return g.reaching;
  }
}

int rgb_int(const std::string& hex) { return static_cast<int>(std::stol(hex.substr(1), nullptr, 16)); }

}  // namespace

std::string score_colour(double score) {
  if (!(score >= 0.5)) return "#d62728";  // NaN counts as poor
  if (score < 0.8) return "#f0a30a";
  return "#2ca02c";
}

std::string session_csv_header() {
  return "game,time_s,t_m_s,k_N_per_m,t_m_after_s,k_after_N_per_m,moves,speed_score,deviation_score,speed_level,"
         "deviation_level,updated,initiation,moving,aiming,reaching";
}

void write_session_csv(const PatientRecord& record, int session_index, const fs::path& csv) {
  const SessionEntry& s = find_session(record, session_index);
  std::ofstream out(csv, std::ios::binary | std::ios::trunc);
  if (!out) throw ReportError(csv.string() + ": cannot write the session's CSV");
  out << session_csv_header() << '\n';
  for (const GameEntry& g : s.games) {
    out << g.game << ',' << num(g.time_s) << ',' << num(g.t_m_s) << ',' << num(g.k_N_per_m) << ',' << num(g.t_m_after_s) << ','
        << num(g.k_after_N_per_m) << ',' << g.moves << ',' << num(g.speed_score) << ',' << num(g.deviation_score) << ','
        << g.speed_level << ',' << g.deviation_level << ',' << (g.updated ? 1 : 0) << ',' << num(g.initiation) << ','
        << num(g.moving) << ',' << num(g.aiming) << ',' << num(g.reaching) << '\n';
  }
  out.close();
  if (!out) throw ReportError(csv.string() + ": writing the session's CSV failed");
}

std::string session_report_script(const PatientRecord& record, int session_index, const fs::path& png_or_svg) {
  const SessionEntry& s = find_session(record, session_index);
  const int n_games = static_cast<int>(s.games.size());

  // Sessions with games, for the figure across sessions.
  std::vector<const SessionEntry*> played;
  for (const SessionEntry& x : record.sessions) {
    if (!x.games.empty()) played.push_back(&x);
  }
  const bool across = record.sessions.size() > 1;

  const int width = 1200;
  const int header_px = 84, bars_px = across ? 430 : 480, row_px = across ? 370 : 420, across_px = across ? 370 : 0,
            footer_px = 26;
  const int height = header_px + bars_px + row_px + across_px + footer_px;
  const auto sy = [&](int px_from_bottom) { return num(static_cast<double>(px_from_bottom) / height); };

  std::string g = gnuplot_terminal(png_or_svg, width, height, "sans,11");
  g += "set encoding utf8\nset termoption enhanced\n";

  // --- the data
  // Bars: the display scores recorded with games 5, 10, 15, 20 (and 25, ... if played).
  const int groups_played = n_games / 5;
  const int groups_shown = std::max(4, groups_played);
  g += "$bars << EOD\n";
  for (int grp = 0; grp < groups_played; ++grp) {
    const GameEntry& e = s.games[static_cast<std::size_t>(5 * grp + 4)];
    for (int w = 0; w < 4; ++w) {
      const double v = score_of(e, w);
      g += num(5.0 * grp + 1.0 + w) + " " + num(v) + " " + std::to_string(rgb_int(score_colour(v))) + " \"" + kScoreNames[w] +
           "\"\n";
    }
  }
  g += "EOD\n";
  g += "$games << EOD\n";
  for (const GameEntry& e : s.games) {
    g += std::to_string(e.game) + " " + num(e.t_m_s) + " " + num(e.k_N_per_m) + " " + (e.updated ? "1" : "0") + "\n";
  }
  g += "EOD\n";
  // The value chosen after the last game: where the next session starts.
  g += "$next << EOD\n";
  if (n_games > 0) {
    const GameEntry& last = s.games.back();
    g += std::to_string(last.game) + " " + num(last.t_m_s) + " " + num(last.k_N_per_m) + "\n";
    g += std::to_string(last.game + 1) + " " + num(last.t_m_after_s) + " " + num(last.k_after_N_per_m) + "\n";
  }
  g += "EOD\n";
  if (across) {
    g += "$sessions << EOD\n";
    for (const SessionEntry* x : played) {
      g += std::to_string(x->index) + " " + num(x->games.back().t_m_after_s) + " " + num(x->games.back().k_after_N_per_m) + "\n";
    }
    g += "EOD\n";
  }

  // --- the page's title (user text is never read as enhanced-text markup)
  std::string state = s.complete ? "complete" : (s.ended_utc.empty() ? "not ended (running, or interrupted)" : "ended early");
  std::string title = "Patient " + record.patient_id + "  —  session " + std::to_string(s.index) + " of " +
                      std::to_string(record.sessions.size());
  std::string subtitle = readable_utc(s.started_utc) + "  ·  " + std::to_string(n_games) + " game" + (n_games == 1 ? "" : "s") +
                         "  ·  " + state;
  if (n_games > 0) {
    const GameEntry& first = s.games.front();
    const GameEntry& last = s.games.back();
    subtitle += "  ·  move time " + fixed(first.t_m_s, 2) + " s → " + fixed(last.t_m_after_s, 2) + " s,  stiffness " +
                fixed(first.k_N_per_m, 0) + " N/m → " + fixed(last.k_after_N_per_m, 0) + " N/m";
  }
  g += "set multiplot\n";
  g += "set label 1 " + gnuplot_quote(title) + " at screen 0.5, screen " + sy(height - 30) +
       " center font 'sans:Bold,16' noenhanced\n";
  g += "set label 2 " + gnuplot_quote(subtitle) + " at screen 0.5, screen " + sy(height - 60) +
       " center font 'sans,11' noenhanced\n";
  if (!s.log_file.empty()) {
    g += "set label 3 " + gnuplot_quote("log: " + s.log_file) + " at screen 0.01, screen " + sy(9) +
         " left font 'sans,8' textcolor rgb '#666666' noenhanced\n";
  }

  // --- (a) the scores
  const int bars_bottom = footer_px + across_px + row_px;
  g += "set origin 0, " + sy(bars_bottom) + "\nset size 1, " + sy(bars_px) + "\n";
  g += "set lmargin 10\nset rmargin 3\nset tmargin 3\nset bmargin 6\n";
  g += "set title \"(a) Scores shown to the patient after games 5, 10, 15 and 20\\n"
       "{/*0.85 initiation (passing the velocity threshold), moving to the target, aiming along the target axis, reaching "
       "the target; 1 = best}\"\n";
  g += "set xrange [0:" + num(5.0 * groups_shown) + "]\nset yrange [0:1.12]\n";
  g += "set ytics 0, 0.2, 1 format '%.1f'\nset ylabel 'score'\nset grid ytics lc rgb '#dddddd'\n";
  g += "set xtics scale 0 font ',10' nomirror\nset border 3\n";
  g += "set style fill solid 0.9 border lc rgb '#444444'\nset boxwidth 0.8 absolute\n";
  g += "set key below horizontal center title 'performance:' font ',10' samplen 2 spacing 1.2 width 2\n";
  for (int grp = 0; grp < groups_shown; ++grp) {
    const std::string text = grp < groups_played ? "after game " + std::to_string(5 * grp + 5)
                                                 : "game " + std::to_string(5 * grp + 5) + " not played";
    g += "set label " + std::to_string(10 + grp) + " " + gnuplot_quote(text) + " at first " + num(5.0 * grp + 2.5) +
         ", graph -0.11 center font '" + (grp < groups_played ? "sans:Bold,11" : "sans:Italic,10") + "'" +
         (grp < groups_played ? "" : " textcolor rgb '#888888'") + "\n";
  }
  for (const double threshold : {0.5, 0.8}) {
    g += "set arrow from graph 0, first " + num(threshold) + " to graph 1, first " + num(threshold) +
         " nohead dt 3 lw 1 lc rgb '" + score_colour(threshold - 0.01) + "' back\n";
  }
  std::string key = "NaN with boxes lc rgb '#2ca02c' title '0.8 or more', NaN with boxes lc rgb '#f0a30a' title '0.5 to 0.8', "
                    "NaN with boxes lc rgb '#d62728' title 'below 0.5'";
  if (groups_played > 0) {
    g += "plot $bars using 1:2:3:xtic(4) with boxes lc rgb variable notitle, "
         "$bars using 1:($2 + 0.035):(sprintf('%.2f', $2)) with labels center font ',10' notitle, " +
         key + "\n";
  } else {
    g += "set label 9 'no scores yet: the first bars come after game 5' at graph 0.5, graph 0.5 center font ',12'\n";
    g += "unset xtics\nplot " + key + "\nunset label 9\n";
  }
  for (int grp = 0; grp < groups_shown; ++grp) g += "unset label " + std::to_string(10 + grp) + "\n";
  g += "unset arrow\nset key default\nunset title\nunset ylabel\nset border 15\nset xtics mirror scale 1 font ''\n"
       "set ytics autofreq format '% h'\nset autoscale\nset style fill empty\n";
  g += "set lmargin 10\nset rmargin 4\nset tmargin 3\nset bmargin 5.5\n";

  // --- (b) t_m and (c) k over the games
  const int last_x = std::max(20, n_games + 1);
  const std::string xtics = last_x <= 30 ? "1" : "5";
  const auto over_games = [&](double origin_x, const std::string& panel_title, const std::string& ylabel, int column,
                              const std::string& colour, const std::string& unit_format) {
    g += "set origin " + num(origin_x) + ", " + sy(footer_px + across_px) + "\nset size 0.5, " + sy(row_px) + "\n";
    g += "set title " + gnuplot_quote(panel_title) + "\n";
    g += "set xlabel 'game'\nset ylabel " + gnuplot_quote(ylabel) + "\n";
    g += "set xrange [0.5:" + num(last_x + 0.5) + "]\nset xtics " + xtics + " font ',9'\nset grid xtics ytics lc rgb '#dddddd'\n";
    g += "set key below horizontal center font ',9'\n";
    if (n_games > 0) {
      g += "set offsets 0, 0, graph 0.15, graph 0.15\n";
      g += "plot $games using 1:" + std::to_string(column) + " with linespoints pt 7 ps 1.1 lw 2 lc rgb '" + colour +
           "' title 'in force during the game', $next using 1:" + std::to_string(column) + " with linespoints dt 2 pt 6 ps 1.4 lw 2 lc rgb '" +
           colour + "' title 'chosen after the last game', $next using 1:" + std::to_string(column) + ":(sprintf('" + unit_format +
           "', $" + std::to_string(column) + ")) every ::1::1 with labels offset 0, 1.6 font ',10' notitle\n";
      g += "set offsets 0, 0, 0, 0\n";
    } else {
      g += "set yrange [0:1]\nset label 9 'no games played' at graph 0.5, graph 0.5 center font ',12'\n"
           "plot NaN notitle\nunset label 9\nset autoscale y\n";
    }
  };
  over_games(0.0, "(b) Move time t_m over the games", "t_m [s]", 2, "#1f77b4", "%.2f s");
  over_games(0.5, "(c) Aim stiffness k over the games", "k [N/m]", 3, "#d95f02", "%.0f N/m");

  // --- (d) across sessions
  if (across) {
    g += "set origin 0, " + sy(footer_px) + "\nset size 1, " + sy(across_px) + "\n";
    g += "set lmargin 10\nset rmargin 10\n";
    g += "set title '(d) Move time and stiffness at the end of each session'\n";
    g += "set xlabel 'session'\nset ylabel 't_m [s]' textcolor rgb '#1f77b4'\nset y2label 'k [N/m]' textcolor rgb '#d95f02'\n";
    g += "set xrange [0.5:" + num(record.sessions.size() + 0.5) + "]\nset xtics 1 nomirror font ',10'\n"
         "set ytics nomirror textcolor rgb '#1f77b4'\nset y2tics textcolor rgb '#d95f02'\n"
         "set grid xtics ytics lc rgb '#dddddd'\nset key below horizontal center font ',9'\n"
         "set offsets 0, 0, graph 0.1, graph 0.1\n";
    g += "set arrow from first " + std::to_string(s.index) + ", graph 0 to first " + std::to_string(s.index) +
         ", graph 1 nohead dt 2 lw 1.5 lc rgb '#555555'\n";
    g += "set label 20 'this session' at first " + std::to_string(s.index) +
         ", graph 1 offset 0.5, -1 left font ',9' textcolor rgb '#555555'\n";
    if (!played.empty()) {
      g += "plot $sessions using 1:2 axes x1y1 with linespoints pt 7 ps 1.2 lw 2 lc rgb '#1f77b4' title 'move time t_m', "
           "$sessions using 1:3 axes x1y2 with linespoints pt 5 ps 1.2 lw 2 lc rgb '#d95f02' title 'stiffness k'\n";
    } else {
      g += "set yrange [0:1]\nplot NaN notitle\n";
    }
  }
  g += "unset multiplot\n";
  return g;
}

void write_session_report(const PatientRecord& record, int session_index, const fs::path& png_or_svg) {
  run_gnuplot(session_report_script(record, session_index, png_or_svg), png_or_svg);
}

}  // namespace backdrive::tools
