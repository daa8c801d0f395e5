#pragma once
// The one owner of running Debian's gnuplot (gnuplot-nox) for the tools:
// backdrive-replay plot and the therapist's session report draw through it.
//
//   std::string g = gnuplot_terminal(out, 1200, 900);   // "set terminal pngcairo ...; set output '...'"
//   g += "plot sin(x)\n";
//   run_gnuplot(g, out);                                  // throws GnuplotError, with gnuplot's own words

#include <filesystem>
#include <stdexcept>
#include <string>

namespace backdrive::tools {

/// gnuplot is missing, failed, or was asked for a file type it does not draw here.
class GnuplotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// `s` as a gnuplot single-quoted string ('it''s').
std::string gnuplot_quote(const std::string& s);

/// The terminal for the output's extension and the output itself:
///   .png -> pngcairo, .svg -> svg (case-insensitive); anything else throws GnuplotError.
/// width_px x height_px is the page; `font` is gnuplot's "name,size".
std::string gnuplot_terminal(const std::filesystem::path& output, int width_px, int height_px,
                             const std::string& font = "sans,10");

/// Runs `gnuplot` with `script` on its standard input and waits for it. Throws
/// GnuplotError if gnuplot is not on PATH ("gnuplot not found: install
/// gnuplot-nox (tools/quickstart.sh deps)"), if it exits with a status other
/// than 0 or dies (the message names `output_for_errors` and holds gnuplot's
/// stderr), or if `output_for_errors` is missing or empty afterwards.
void run_gnuplot(const std::string& script, const std::filesystem::path& output_for_errors);

}  // namespace backdrive::tools
