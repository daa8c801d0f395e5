// A small, dependency-free SVG line plot: axes with ticks, one polyline per
// series (colour, width, dash), a legend. Enough for the paper's figures.

#include "experiments.hpp"

#include "backdrive/config/error.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace backdrive::experiments {

namespace {
double nice_step(double span) {
  const double raw = span / 8.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}
std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}
}  // namespace

void write_svg(const Plot& plot, const std::filesystem::path& file) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : plot.series) {
    for (double v : s.x) x0 = std::min(x0, v), x1 = std::max(x1, v);
    for (double v : s.y) y0 = std::min(y0, v), y1 = std::max(y1, v);
  }
  if (!(x1 > x0)) x1 = x0 + 1.0;
  if (!(y1 > y0)) y1 = y0 + 1.0;
  const double px = 0.05 * (x1 - x0), py = 0.05 * (y1 - y0);
  x0 -= px, x1 += px, y0 -= py, y1 += py;
  const double W = 720, H = 480, L = 80, R = 20, T = 40, B = 60;
  auto sx = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto sy = [&](double y) { return H - B - (y - y0) / (y1 - y0) * (H - T - B); };
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << W / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"14\">" << esc(plot.title) << "</text>\n";
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  const double xs = nice_step(x1 - x0), ys = nice_step(y1 - y0);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1; v += xs) {
    o << "<line x1=\"" << sx(v) << "\" y1=\"" << H - B << "\" x2=\"" << sx(v) << "\" y2=\"" << H - B + 5
      << "\" stroke=\"black\"/><text x=\"" << sx(v) << "\" y=\"" << H - B + 18 << "\" text-anchor=\"middle\">"
      << (std::abs(v) < 1e-12 ? 0.0 : v) << "</text>\n";
  }
  for (double v = std::ceil(y0 / ys) * ys; v <= y1; v += ys) {
    o << "<line x1=\"" << L - 5 << "\" y1=\"" << sy(v) << "\" x2=\"" << L << "\" y2=\"" << sy(v)
      << "\" stroke=\"black\"/><text x=\"" << L - 8 << "\" y=\"" << sy(v) + 4 << "\" text-anchor=\"end\">"
      << (std::abs(v) < 1e-12 ? 0.0 : v) << "</text>\n";
  }
  o << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 15 << "\" text-anchor=\"middle\">" << esc(plot.xlabel)
    << "</text>\n";
  o << "<text x=\"18\" y=\"" << (T + H - B) / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 18 "
    << (T + H - B) / 2 << ")\">" << esc(plot.ylabel) << "</text>\n";
  int row = 0;
  for (const auto& s : plot.series) {
    o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"" << s.width << "\"";
    if (!s.dash.empty()) o << " stroke-dasharray=\"" << s.dash << "\"";
    o << " points=\"";
    const std::size_t n = std::min(s.x.size(), s.y.size());
    const std::size_t stride = std::max<std::size_t>(1, n / 4000);
    for (std::size_t i = 0; i < n; i += stride) o << sx(s.x[i]) << "," << sy(s.y[i]) << " ";
    o << "\"/>\n";
    const double ly = T + 16 + 18 * row++;
    o << "<line x1=\"" << L + 12 << "\" y1=\"" << ly << "\" x2=\"" << L + 52 << "\" y2=\"" << ly << "\" stroke=\""
      << s.color << "\" stroke-width=\"" << s.width << "\"" << (s.dash.empty() ? "" : " stroke-dasharray=\"" + s.dash + "\"")
      << "/><text x=\"" << L + 58 << "\" y=\"" << ly + 4 << "\">" << esc(s.label) << "</text>\n";
  }
  o << "</svg>\n";
  std::ofstream f(file);
  if (!f) throw ConfigError(file.string(), "--plot", "cannot be written");
  f << o.str();
}

}  // namespace backdrive::experiments
