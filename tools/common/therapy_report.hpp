#pragma once
// The therapist's report of a session from a patient record
// (backdrive/runtime/patient_record.hpp; docs/therapy.md, "Patient records and
// the report"):
//
//   write_session_csv      one row per game: t_m, k (in force and chosen after),
//                          the algorithm's scores and levels, the four display scores
//   write_session_report   one page (PNG or SVG, drawn by gnuplot) like 000 Fig. 5:
//     (a) the four scores the patient saw after games 5, 10, 15, 20 (initiation,
//         moving to the target, aiming, reaching) as grouped bars coloured by
//         performance (red < 0.5, amber < 0.8, green otherwise), values labelled;
//     (b) the move time t_m over the games; (c) the stiffness k over the games;
//     (d) when the record has more than one session: t_m and k at the end of
//         every session, against the session number.

#include "backdrive/runtime/patient_record.hpp"

#include <filesystem>
#include <stdexcept>
#include <string>

namespace backdrive::tools {

/// A report asked of a session the record does not have, or a file that cannot be written.
class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The colour a display score is drawn in: "#d62728" (red) below 0.5,
/// "#f0a30a" (amber) below 0.8, "#2ca02c" (green) otherwise.
std::string score_colour(double score);

/// The CSV's header line (without the newline). `updated` is written 1 or 0.
std::string session_csv_header();

/// Writes session `session_index` (1-based, as SessionEntry::index) of `record`
/// to `csv`: the header, then one row per game, numbers that read back exactly.
void write_session_csv(const runtime::PatientRecord& record, int session_index, const std::filesystem::path& csv);

/// Draws session `session_index` of `record` into `png_or_svg` (.png or .svg;
/// anything else throws tools::GnuplotError before gnuplot runs).
void write_session_report(const runtime::PatientRecord& record, int session_index, const std::filesystem::path& png_or_svg);

/// The gnuplot script write_session_report runs (for tests and for a person
/// who wants to change the page by hand).
std::string session_report_script(const runtime::PatientRecord& record, int session_index,
                                  const std::filesystem::path& png_or_svg);

}  // namespace backdrive::tools
