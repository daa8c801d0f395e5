// backdrive-replay plot LOG [-o FILE] [--signals LIST]: the figures a person
// wants first, drawn by gnuplot (Debian's gnuplot-nox) into one PNG or SVG page:
//   path       the hand path over the task's targets (x-y; a 1-axis robot: x over time)
//   distance   distance to the current target, of the hand and of the reference
//   force      the interaction force on the handle (world frame) over time
//   torque     the commanded joint torques over time
//   stiffness  the stiffness the law applied and the support force over time
//   latency    the histogram of the loop's measured period (real-time runs)
#include "gnuplot.hpp"
#include "replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace backdrive::replay {

namespace {

const std::vector<std::string> kPanels{"path", "distance", "force", "torque", "stiffness", "latency"};

struct PlotOptions {
  std::string log;
  std::string out;
  std::string signals;
  int max_points = 4000;
};

using tools::gnuplot_quote;

void plot(const PlotOptions& o) {
  std::vector<std::string> panels;
  if (o.signals.empty()) {
    panels = kPanels;
  } else {
    std::stringstream ss(o.signals);
    std::string p;
    while (std::getline(ss, p, ',')) {
      if (std::find(kPanels.begin(), kPanels.end(), p) == kPanels.end()) {
        throw ReplayError("--signals: unknown figure '" + p + "' (known: path, distance, force, torque, stiffness, latency)");
      }
      panels.push_back(p);
    }
  }
  const fs::path out = o.out.empty() ? fs::path(o.log + ".png") : fs::path(o.out);
  const int cols = panels.size() > 3 ? 3 : static_cast<int>(panels.size());
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  // The terminal first: a file type gnuplot is not asked for is refused before the log is read.
  const std::string terminal = tools::gnuplot_terminal(out, 520 * cols, 420 * rows + 40);
  const Session s = read_session(o.log);
  warn_damage(o.log, s.damage);
  if (s.states.empty()) throw ReplayError(o.log + ": the log has no BD_STATE of this version of backdrive: nothing to plot");

  char tmpl[] = "/tmp/backdrive-plot-XXXXXX";
  if (mkdtemp(tmpl) == nullptr) throw ReplayError("cannot create a temporary folder in /tmp");
  const fs::path dir = tmpl;
  struct Cleanup {
    fs::path d;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(d, ec);
    }
  } cleanup{dir};

  const auto& st0 = s.states.front();
  const int nt = st0.num_task;
  const int nj = st0.num_joints;
  // Targets over time (BD_EVENT "target").
  std::vector<std::pair<double, std::array<double, 3>>> targets;
  for (const auto& e : s.events) {
    if (e.type == 3) targets.push_back({e.time_s, {e.value[0], e.value[1], e.value[2]}});
  }
  {
    std::ofstream tf(dir / "targets.dat");
    std::map<std::array<double, 3>, int> seen;
    for (const auto& t : targets) {
      if (seen.count(t.second) != 0) continue;
      seen[t.second] = 1;
      tf << t.second[0] << ' ' << t.second[1] << ' ' << t.second[2] << '\n';
    }
  }
  const std::size_t stride = std::max<std::size_t>(1, s.states.size() / static_cast<std::size_t>(std::max(100, o.max_points)));
  {
    std::ofstream df(dir / "state.dat");
    df.precision(9);
    std::size_t ti = 0;
    for (std::size_t k = 0; k < s.states.size(); k += stride) {
      const auto& st = s.states[k];
      while (ti + 1 < targets.size() && targets[ti + 1].first <= st.time_s) ++ti;
      double d = std::nan(""), dr = std::nan("");
      if (!targets.empty() && targets[ti].first <= st.time_s) {
        double d2 = 0.0, dr2 = 0.0;
        for (int i = 0; i < std::min(nt, 3); ++i) {
          const double tgt = targets[ti].second[static_cast<std::size_t>(i)];
          d2 += std::pow(st.x[static_cast<std::size_t>(i)] - tgt, 2);
          dr2 += std::pow(st.x_ref[static_cast<std::size_t>(i)] - tgt, 2);
        }
        d = std::sqrt(d2);
        dr = std::sqrt(dr2);
      }
      double sup2 = 0.0;
      for (const double f : st.support_force) sup2 += f * f;
      df << st.time_s;
      for (int i = 0; i < nt; ++i) df << ' ' << st.x[static_cast<std::size_t>(i)];
      for (int i = 0; i < nt; ++i) df << ' ' << st.force_world[static_cast<std::size_t>(i)];
      for (int i = 0; i < nj; ++i) df << ' ' << st.tau_commanded[static_cast<std::size_t>(i)];
      for (int i = 0; i < nt; ++i) df << ' ' << st.stiffness[static_cast<std::size_t>(i)];
      df << ' ' << (std::isnan(d) ? std::string("NaN") : std::to_string(d)) << ' '
         << (std::isnan(dr) ? std::string("NaN") : std::to_string(dr)) << ' ' << std::sqrt(sup2) << '\n';
    }
    std::ofstream pf(dir / "period.dat");
    for (const auto& st : s.states) pf << 1e6 * st.period_s << '\n';
  }
  // Column numbers in state.dat.
  const int c_x = 2, c_f = 2 + nt, c_tau = 2 + 2 * nt, c_k = 2 + 2 * nt + nj, c_d = 2 + 3 * nt + nj;
  const char* axis[] = {"x", "y", "z", "rx", "ry", "rz"};
  const bool fast = s.options.value("clock", std::string()) == "fast";
  std::string title = fs::path(o.log).filename().string();
  if (s.options.contains("robot")) {
    title += ": " + s.options.value("robot", std::string()) + ", " + s.options.value("controller", std::string()) + ", task " +
             s.options.value("task", std::string());
  }
  std::ostringstream g;
  const std::string data = gnuplot_quote((dir / "state.dat").string());
  g << terminal << "set grid\nset key top right box opaque\n";
  g << "set multiplot layout " << rows << "," << cols << " title " << gnuplot_quote(title) << "\n";
  for (const auto& p : panels) {
    g << "unset logscale; set autoscale; set size noratio; unset y2tics; unset y2label; set style data lines\n";
    if (p == "path") {
      if (nt >= 2) {
        g << "set title 'hand path over the targets (world frame)'\nset xlabel 'x [m]'\nset ylabel 'y [m]'\nset size ratio -1\n";
        g << "plot " << data << " using " << c_x << ":" << c_x + 1 << " title 'hand' lw 1.5, "
          << gnuplot_quote((dir / "targets.dat").string()) << " using 1:2 with points pt 7 ps 1.5 title 'targets'\n";
      } else {
        g << "set title 'hand position over time'\nset xlabel 't [s]'\nset ylabel 'x [m]'\n";
        g << "plot " << data << " using 1:" << c_x << " title 'hand' lw 1.5\n";
      }
    } else if (p == "distance") {
      g << "set title 'distance to the current target'\nset xlabel 't [s]'\nset ylabel '[m]'\n";
      g << "plot " << data << " using 1:" << c_d << " title 'hand', " << data << " using 1:" << c_d + 1
        << " title 'reference' dt 2\n";
    } else if (p == "force") {
      g << "set title 'interaction force on the handle (world)'\nset xlabel 't [s]'\nset ylabel '[N]'\nplot ";
      for (int i = 0; i < nt; ++i) g << (i ? ", " : "") << data << " using 1:" << c_f + i << " title 'F_" << axis[i] << "'";
      g << "\n";
    } else if (p == "torque") {
      g << "set title 'commanded joint torque (after the safety stage)'\nset xlabel 't [s]'\nset ylabel '[N m] or [N]'\nplot ";
      for (int i = 0; i < nj; ++i) g << (i ? ", " : "") << data << " using 1:" << c_tau + i << " title 'joint " << i + 1 << "'";
      g << "\n";
    } else if (p == "stiffness") {
      g << "set title 'stiffness applied and support force'\nset xlabel 't [s]'\nset ylabel 'stiffness [N/m]'\n"
           "set y2label 'support [N]'\nset y2tics\nplot ";
      for (int i = 0; i < nt; ++i) g << data << " using 1:" << c_k + i << " title 'K_" << axis[i] << "', ";
      g << data << " using 1:" << c_d + 2 << " axes x1y2 title '|support|' dt 2\nunset y2tics; unset y2label\n";
    } else if (p == "latency") {
      g << "set title '" << (fast ? "loop period (fast clock: the nominal period)" : "loop period, measured") << "'\n"
        << "set xlabel 'period [us]'\nset ylabel 'ticks'\nset logscale y\nset style fill solid 0.6\nbw = 5\n"
        << "bin(v) = bw * floor(v / bw + 0.5)\n"
        << "plot " << gnuplot_quote((dir / "period.dat").string()) << " using (bin($1)):(1) smooth frequency with boxes title 'ticks'\n";
    }
  }
  g << "unset multiplot\n";
  tools::run_gnuplot(g.str(), out);
  std::printf("%s\n", out.c_str());
}

}  // namespace

void add_plot(CLI::App& app) {
  auto o = std::make_shared<PlotOptions>();
  auto* cmd = app.add_subcommand("plot", "the first figures (gnuplot, PNG or SVG): hand path over the targets, distance to "
                                         "target and reference, forces, torques, stiffness and support, loop period");
  cmd->add_option("LOG", o->log, "LCM log")->required();
  cmd->add_option("-o,--output", o->out, "PNG or SVG file (default: LOG.png next to the log)");
  cmd->add_option("--signals", o->signals, "figures, comma-separated (default: all): path,distance,force,torque,stiffness,latency");
  cmd->add_option("--max-points", o->max_points, "points per curve (the log is decimated to this)")->capture_default_str();
  cmd->callback([o] { plot(*o); });
}

}  // namespace backdrive::replay
