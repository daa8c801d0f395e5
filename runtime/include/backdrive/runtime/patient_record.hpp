#pragma once
// The patient record: one JSON file per patient that keeps what the
// progressive therapy algorithm (000 Fig. 5) adapted, the move time t_m and the
// aim stiffness k, every game's scores and every session's summary, so that
// the next session starts where the last one ended (docs/therapy.md,
// "Patient records and the report").
//
//   {
//     "format": "backdrive-patient-record", "version": 1,
//     "patient_id": "P-0042", "notes": "",
//     "t_m_s": 2.25, "k_N_per_m": 155.0,
//     "sessions": [ { "index": 1, "started_utc": "2024-05-02T09:14:00Z",
//                     "ended_utc": "2024-05-02T09:52:31Z", "log_file": "...",
//                     "complete": true, "games": [ { "game": 1, ... }, ... ] } ]
//   }
//
// Loading refuses a record that is not exactly this: a missing file, a file
// that is not JSON, another format or version, a missing, unknown or
// out-of-range field all throw backdrive::ConfigError(file, element, problem)
// with element the JSON path of the offending value ("sessions[2].games[4].t_m_s",
// array positions from 0). A corrupt record is never reset silently.
//
// Saving is atomic: the new record is written to a temporary file in the same
// folder, synced, renamed over the old one and the folder synced. A crash
// (power loss, SIGKILL) at any moment leaves either the old record or the new
// one under the real name, never a mixture; what it can lose is the save that
// was under way. Saving validates first: it never writes what loading refuses.
//
// Nothing here runs in the real-time thread: it allocates, does I/O and throws.

#include "backdrive/config/error.hpp"

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace backdrive::runtime {

inline constexpr std::string_view kPatientRecordFormat = "backdrive-patient-record";
inline constexpr int kPatientRecordVersion = 1;

/// One game of the clock task (20 per session), as the progressive algorithm saw it.
struct GameEntry {
  int game = 0;                   // 1-based, consecutive within the session
  double time_s = 0.0;            // session time at the end of the game (>= 0, non-decreasing)
  double t_m_s = 0.0;             // move time in force during the game (> 0)
  double k_N_per_m = 0.0;         // aim stiffness in force during the game (>= 0)
  double t_m_after_s = 0.0;       // move time the algorithm chose after the game (> 0)
  double k_after_N_per_m = 0.0;   // stiffness the algorithm chose after the game (>= 0)
  int moves = 0;                  // moves made in the game (>= 0)
  double speed_score = 0.0;       // the algorithm's speed metric (finite)
  double deviation_score = 0.0;   // the algorithm's aiming (deviation) metric (finite)
  int speed_level = 0;            // the level each metric fell into
  int deviation_level = 0;
  bool updated = false;           // the algorithm changed t_m or k after this game
  // The four scores the patient is shown after games 5, 10, 15, 20 (0..1).
  double initiation = 0.0;        // initiating robot assistance (passing the velocity threshold)
  double moving = 0.0;            // moving to the target
  double aiming = 0.0;            // aiming along the target axis
  double reaching = 0.0;          // reaching the target
};

/// One therapy session.
struct SessionEntry {
  int index = 0;                  // 1-based, consecutive within the record
  std::string started_utc;        // "YYYY-MM-DDTHH:MM:SSZ"
  std::string ended_utc;          // same form; empty while the session runs (or if it crashed)
  std::string log_file;           // the session's LCM log (may be empty)
  std::vector<GameEntry> games;
  bool complete = false;          // all games played; a complete session has ended_utc
};

/// A patient's record. t_m_s and k_N_per_m are the values the next session starts with.
struct PatientRecord {
  int version = kPatientRecordVersion;  // the file's format version (only 1 is read)
  std::string patient_id;               // non-empty
  std::string notes;                    // free text for the therapist (may be empty)
  double t_m_s = 0.0;                   // finite, > 0
  double k_N_per_m = 0.0;               // finite, >= 0
  std::vector<SessionEntry> sessions;
};

/// True if a file (of any content) exists at `path`; load_patient_record says whether it is a record.
bool patient_record_exists(const std::filesystem::path& path);

/// Reads and checks a record; throws ConfigError(file, JSON path, reason) if it is
/// missing, not JSON (with the parse error's byte offset), of another format or
/// version, or has a missing, unknown or out-of-range field.
PatientRecord load_patient_record(const std::filesystem::path& path);

/// Checks `text` as load_patient_record checks a file's content; `file` names it in errors.
PatientRecord parse_patient_record(std::string_view text, const std::string& file);

/// The record as the file holds it (pretty-printed JSON, ending in a newline).
/// Throws ConfigError (with `file` in it) if the record is one loading would refuse.
std::string patient_record_json(const PatientRecord& record, const std::string& file = "(patient record)");

/// Writes the record atomically (see the top of this header): a temporary file
/// ".NAME.tmp-PID-N" created with O_CREAT|O_EXCL in the target's folder, written,
/// fsync'd, renamed over `path`, the folder fsync'd. The file keeps the mode of
/// the record it replaces (a new one is 0600: it holds health data). On any error
/// the temporary file is removed and ConfigError says which step failed and errno's text.
void save_patient_record(const std::filesystem::path& path, const PatientRecord& record);

/// A new record with no sessions, written atomically; refuses (ConfigError) if
/// anything exists at `path` already, even if another process creates it meanwhile.
PatientRecord create_patient_record(const std::filesystem::path& path, const std::string& patient_id, double t_m_s,
                                    double k_N_per_m);

/// The form the record's times take: "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_timestamp(std::chrono::system_clock::time_point t);

}  // namespace backdrive::runtime
