// The patient record's reader, writer and atomic save (patient_record.hpp).
#include "backdrive/runtime/patient_record.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>

namespace backdrive::runtime {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::string errno_text(int e) { return std::strerror(e); }

// ---------------------------------------------------------------- reading

/// What a JSON value is, for "found ..." in a message (short).
std::string describe(const json& v) {
  if (v.is_null()) return "null (a NaN or an infinity is written as null)";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    if (s.size() > 40) s = s.substr(0, 40) + "...";
    return "the string \"" + s + "\"";
  }
  if (v.is_number_integer() || v.is_number_unsigned()) return "the integer " + v.dump();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isnan(d)) return "NaN";
    if (std::isinf(d)) return d > 0 ? "+infinity" : "-infinity";
    return "the number " + v.dump();
  }
  if (v.is_array()) return "an array of " + std::to_string(v.size());
  return "an object";
}

/// Walks the JSON tree; every check names the file and the JSON path of the value.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    throw ConfigError(file_, path, problem);
  }

  static std::string join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }

  const json& field(const json& obj, const std::string& path, const char* key) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }

  void only_keys(const json& obj, const std::string& path, std::initializer_list<const char*> keys) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      bool known = false;
      for (const char* k : keys) known = known || it.key() == k;
      if (!known) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(path.empty() ? it.key() : path + "." + it.key(), "unknown field (the fields are: " + list + ")");
      }
    }
  }

  const json& object(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_object()) fail(join(path, key), "expected an object, found " + describe(v));
    return v;
  }

  const json& array(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_array()) fail(join(path, key), "expected an array, found " + describe(v));
    return v;
  }

  std::string string(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_string()) fail(join(path, key), "expected a string, found " + describe(v));
    return v.get<std::string>();
  }

  bool boolean(const json& obj, const std::string& path, const char* key) const {
    const json& v = field(obj, path, key);
    if (!v.is_boolean()) fail(join(path, key), "expected true or false, found " + describe(v));
    return v.get<bool>();
  }

  int integer(const json& obj, const std::string& path, const char* key, long long min,
              long long max = std::numeric_limits<int>::max()) const {
    const json& v = field(obj, path, key);
    const std::string range = min == std::numeric_limits<int>::min() ? std::string("(any)")
                              : max == std::numeric_limits<int>::max()
                                  ? ">= " + std::to_string(min)
                                  : "in " + std::to_string(min) + ".." + std::to_string(max);
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(max)) fail(join(path, key), "expected an integer " + range + ", found " + v.dump());
      return static_cast<int>(u);
    }
    if (!v.is_number_integer()) fail(join(path, key), "expected an integer " + range + ", found " + describe(v));
    const auto i = v.get<long long>();
    if (i < min || i > max) fail(join(path, key), "expected an integer " + range + ", found " + v.dump());
    return static_cast<int>(i);
  }

  enum class Range { kAny, kPositive, kNonNegative, kUnit };

  double number(const json& obj, const std::string& path, const char* key, Range r) const {
    const json& v = field(obj, path, key);
    const char* what = r == Range::kPositive      ? "a finite number > 0"
                       : r == Range::kNonNegative ? "a finite number >= 0"
                       : r == Range::kUnit        ? "a number in 0..1"
                                                  : "a finite number";
    if (!v.is_number()) fail(join(path, key), std::string("expected ") + what + ", found " + describe(v));
    const double d = v.get<double>();
    const bool ok = std::isfinite(d) && (r != Range::kPositive || d > 0.0) && (r != Range::kNonNegative || d >= 0.0) &&
                    (r != Range::kUnit || (d >= 0.0 && d <= 1.0));
    if (!ok) fail(join(path, key), std::string("expected ") + what + ", found " + describe(v));
    return d;
  }

  /// "YYYY-MM-DDTHH:MM:SSZ" (or empty when `allow_empty`).
  std::string utc(const json& obj, const std::string& path, const char* key, bool allow_empty) const {
    std::string s = string(obj, path, key);
    if (s.empty() && allow_empty) return s;
    const auto digits = [&](std::size_t at, std::size_t n, int lo, int hi) {
      int x = 0;
      for (std::size_t i = at; i < at + n; ++i) {
        if (s[i] < '0' || s[i] > '9') return false;
        x = 10 * x + (s[i] - '0');
      }
      return x >= lo && x <= hi;
    };
    const bool ok = s.size() == 20 && s[4] == '-' && s[7] == '-' && s[10] == 'T' && s[13] == ':' && s[16] == ':' &&
                    s[19] == 'Z' && digits(0, 4, 0, 9999) && digits(5, 2, 1, 12) && digits(8, 2, 1, 31) &&
                    digits(11, 2, 0, 23) && digits(14, 2, 0, 59) && digits(17, 2, 0, 60);
    if (!ok) {
      fail(join(path, key), std::string("expected a UTC time \"YYYY-MM-DDTHH:MM:SSZ\"") + (allow_empty ? " or \"\"" : "") +
                                ", found " + describe(obj.at(key)));
    }
    return s;
  }

  PatientRecord record(const json& root) const {
    if (!root.is_object()) fail("(top level)", "expected a JSON object (a backdrive patient record), found " + describe(root));
    const std::string format = string(root, "", "format");
    if (format != kPatientRecordFormat) {
      fail("format", "expected \"" + std::string(kPatientRecordFormat) + "\", found \"" + format + "\": not a patient record");
    }
    const int version = integer(root, "", "version", 0, std::numeric_limits<int>::max());
    if (version != kPatientRecordVersion) {
      fail("version", "this backdrive reads version " + std::to_string(kPatientRecordVersion) + ", the file is version " +
                          std::to_string(version) + (version > kPatientRecordVersion ? " (written by a newer backdrive?)" : ""));
    }
    only_keys(root, "", {"format", "version", "patient_id", "notes", "t_m_s", "k_N_per_m", "sessions"});
    PatientRecord r;
    r.version = version;
    r.patient_id = string(root, "", "patient_id");
    if (r.patient_id.empty()) fail("patient_id", "must not be empty");
    r.notes = string(root, "", "notes");
    r.t_m_s = number(root, "", "t_m_s", Range::kPositive);
    r.k_N_per_m = number(root, "", "k_N_per_m", Range::kNonNegative);
    const json& sessions = array(root, "", "sessions");
    for (std::size_t i = 0; i < sessions.size(); ++i) {
      r.sessions.push_back(session(sessions[i], "sessions[" + std::to_string(i) + "]", static_cast<int>(i) + 1));
    }
    return r;
  }

  SessionEntry session(const json& s, const std::string& path, int expected_index) const {
    if (!s.is_object()) fail(path, "expected an object (a session), found " + describe(s));
    only_keys(s, path, {"index", "started_utc", "ended_utc", "log_file", "complete", "games"});
    SessionEntry e;
    e.index = integer(s, path, "index", 1);
    if (e.index != expected_index) {
      fail(join(path, "index"), "expected " + std::to_string(expected_index) + " (sessions are numbered 1, 2, ... in order), found " +
                                    std::to_string(e.index));
    }
    e.started_utc = utc(s, path, "started_utc", false);
    e.ended_utc = utc(s, path, "ended_utc", true);
    e.log_file = string(s, path, "log_file");
    e.complete = boolean(s, path, "complete");
    if (e.complete && e.ended_utc.empty()) fail(join(path, "ended_utc"), "a complete session needs the time it ended");
    const json& games = array(s, path, "games");
    double last_time = 0.0;
    for (std::size_t j = 0; j < games.size(); ++j) {
      const std::string gp = path + ".games[" + std::to_string(j) + "]";
      e.games.push_back(game(games[j], gp, static_cast<int>(j) + 1));
      if (e.games.back().time_s < last_time) {
        fail(join(gp, "time_s"), "the session time went back: " + games[j].at("time_s").dump() + " s after " +
                                     games[j - 1].at("time_s").dump() + " s at the game before");
      }
      last_time = e.games.back().time_s;
    }
    return e;
  }

  GameEntry game(const json& g, const std::string& path, int expected_number) const {
    if (!g.is_object()) fail(path, "expected an object (a game), found " + describe(g));
    only_keys(g, path,
              {"game", "time_s", "t_m_s", "k_N_per_m", "t_m_after_s", "k_after_N_per_m", "moves", "speed_score",
               "deviation_score", "speed_level", "deviation_level", "updated", "initiation", "moving", "aiming", "reaching"});
    GameEntry e;
    e.game = integer(g, path, "game", 1);
    if (e.game != expected_number) {
      fail(join(path, "game"), "expected " + std::to_string(expected_number) + " (games are numbered 1, 2, ... in order), found " +
                                   std::to_string(e.game));
    }
    e.time_s = number(g, path, "time_s", Range::kNonNegative);
    e.t_m_s = number(g, path, "t_m_s", Range::kPositive);
    e.k_N_per_m = number(g, path, "k_N_per_m", Range::kNonNegative);
    e.t_m_after_s = number(g, path, "t_m_after_s", Range::kPositive);
    e.k_after_N_per_m = number(g, path, "k_after_N_per_m", Range::kNonNegative);
    e.moves = integer(g, path, "moves", 0);
    e.speed_score = number(g, path, "speed_score", Range::kAny);
    e.deviation_score = number(g, path, "deviation_score", Range::kAny);
    e.speed_level = integer(g, path, "speed_level", std::numeric_limits<int>::min());
    e.deviation_level = integer(g, path, "deviation_level", std::numeric_limits<int>::min());
    e.updated = boolean(g, path, "updated");
    e.initiation = number(g, path, "initiation", Range::kUnit);
    e.moving = number(g, path, "moving", Range::kUnit);
    e.aiming = number(g, path, "aiming", Range::kUnit);
    e.reaching = number(g, path, "reaching", Range::kUnit);
    return e;
  }

 private:
  std::string file_;
};

// ---------------------------------------------------------------- writing

json to_json(const PatientRecord& r) {
  json root;
  root["format"] = std::string(kPatientRecordFormat);
  root["version"] = r.version;
  root["patient_id"] = r.patient_id;
  root["notes"] = r.notes;
  root["t_m_s"] = r.t_m_s;
  root["k_N_per_m"] = r.k_N_per_m;
  json sessions = json::array();
  for (const SessionEntry& s : r.sessions) {
    json js;
    js["index"] = s.index;
    js["started_utc"] = s.started_utc;
    js["ended_utc"] = s.ended_utc;
    js["log_file"] = s.log_file;
    js["complete"] = s.complete;
    json games = json::array();
    for (const GameEntry& g : s.games) {
      json jg;
      jg["game"] = g.game;
      jg["time_s"] = g.time_s;
      jg["t_m_s"] = g.t_m_s;
      jg["k_N_per_m"] = g.k_N_per_m;
      jg["t_m_after_s"] = g.t_m_after_s;
      jg["k_after_N_per_m"] = g.k_after_N_per_m;
      jg["moves"] = g.moves;
      jg["speed_score"] = g.speed_score;
      jg["deviation_score"] = g.deviation_score;
      jg["speed_level"] = g.speed_level;
      jg["deviation_level"] = g.deviation_level;
      jg["updated"] = g.updated;
      jg["initiation"] = g.initiation;
      jg["moving"] = g.moving;
      jg["aiming"] = g.aiming;
      jg["reaching"] = g.reaching;
      games.push_back(std::move(jg));
    }
    js["games"] = std::move(games);
    sessions.push_back(std::move(js));
  }
  root["sessions"] = std::move(sessions);
  return root;
}

/// Writes `text` to a fresh temporary file beside `path`, syncs it and publishes
/// it under `path`: replacing what is there (rename) or only if nothing is
/// (renameat2 RENAME_NOREPLACE, or link where the file system lacks it).
void write_atomically(const fs::path& path, const std::string& text, bool replace) {
  const std::string file = path.string();
  const auto fail = [&](const std::string& problem) { throw ConfigError(file, "save", problem); };
  const std::string name = path.filename().string();
  if (name.empty() || name == "." || name == "..") fail("not a file name");
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();

  mode_t mode = 0600;  // a patient's record is health data: only its owner reads a new one
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!replace) fail("a file exists there already; a new patient record does not overwrite it");
    if (!S_ISREG(st.st_mode)) fail("exists and is not a regular file");
    mode = st.st_mode & 07777;
  }

  static std::atomic<unsigned> counter{0};
  fs::path tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 1000 && fd < 0; ++attempt) {
    tmp = dir / ("." + name + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1)));
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) fail("cannot create a temporary file in " + dir.string() + ": " + errno_text(errno));

  // Until the record is published the temporary file is ours to remove.
  struct Temp {
    fs::path path;
    int fd;
    bool published = false;
    ~Temp() {
      if (fd >= 0) ::close(fd);
      if (!published) ::unlink(path.c_str());
    }
  } temp{tmp, fd};
  const auto fail_errno = [&](const std::string& step) {
    const int e = errno;
    fail(step + " " + tmp.filename().string() + " failed: " + errno_text(e) + " (the record under the real name is unchanged)");
  };

  if (::fchmod(temp.fd, mode) != 0) fail_errno("fchmod of the temporary file");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(temp.fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno("writing the temporary file");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(temp.fd) != 0) fail_errno("fsync of the temporary file");
  const int fd_to_close = temp.fd;
  temp.fd = -1;
  if (::close(fd_to_close) != 0) fail_errno("closing the temporary file");

  if (replace) {
    if (::rename(tmp.c_str(), path.c_str()) != 0) fail_errno("renaming the temporary file");
    temp.published = true;
  } else {
    int rc = ::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE);
    if (rc != 0 && (errno == EINVAL || errno == ENOSYS)) {
      rc = ::link(tmp.c_str(), path.c_str());  // the file system has no RENAME_NOREPLACE
      if (rc == 0) ::unlink(tmp.c_str());
    }
    if (rc != 0) {
      if (errno == EEXIST) fail("a file exists there already; a new patient record does not overwrite it");
      fail_errno("publishing the temporary file");
    }
    temp.published = true;
  }

  // The rename is durable only once the folder's entry is on disk.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0 || ::fsync(dfd) != 0) {
    const int e = errno;
    if (dfd >= 0) ::close(dfd);
    fail("fsync of the folder " + dir.string() + " failed: " + errno_text(e) +
         " (the new record is in place but a power loss could still undo the save)");
  }
  ::close(dfd);
}

}  // namespace

bool patient_record_exists(const std::filesystem::path& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

PatientRecord parse_patient_record(std::string_view text, const std::string& file) {
  if (text.empty()) throw ConfigError(file, "(file)", "the file is empty: not a patient record");
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    const auto p = what.find("] ");
    if (p != std::string::npos) what = what.substr(p + 2);
    throw ConfigError(file, "(file)",
                      "not JSON: error at byte " + std::to_string(e.byte) + " (counting from 1) of " + std::to_string(text.size()) +
                          (e.byte >= text.size() ? " (the file ends early: truncated?)" : "") + ": " + what);
  } catch (const json::exception& e) {  // a number too large for a double (1e999)
    std::string what = e.what();
    const auto p = what.find("] ");
    if (p != std::string::npos) what = what.substr(p + 2);
    throw ConfigError(file, "(file)", "not JSON a record can hold: " + what);
  }
  return Reader(file).record(root);
}

PatientRecord load_patient_record(const std::filesystem::path& path) {
  const std::string file = path.string();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) {
      throw ConfigError(file, "(file)", "no patient record here: the file does not exist (create_patient_record makes one)");
    }
    throw ConfigError(file, "(file)", "cannot open the patient record: " + errno_text(e));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ConfigError(file, "(file)", "cannot stat the patient record: " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) throw ConfigError(file, "(file)", "not a regular file");
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ConfigError(file, "(file)", "cannot read the patient record: " + errno_text(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  return parse_patient_record(text, file);
}

std::string patient_record_json(const PatientRecord& record, const std::string& file) {
  const json j = to_json(record);
  // The same checks as loading (one set of rules): a record that would not load is not written.
  Reader(file).record(j);
  try {
    return j.dump(2) + "\n";
  } catch (const json::type_error& e) {
    throw ConfigError(file, "(strings)", std::string("a text field is not valid UTF-8: ") + e.what());
  }
}

void save_patient_record(const std::filesystem::path& path, const PatientRecord& record) {
  write_atomically(path, patient_record_json(record, path.string()), true);
}

PatientRecord create_patient_record(const std::filesystem::path& path, const std::string& patient_id, double t_m_s,
                                    double k_N_per_m) {
  PatientRecord r;
  r.patient_id = patient_id;
  r.t_m_s = t_m_s;
  r.k_N_per_m = k_N_per_m;
  write_atomically(path, patient_record_json(r, path.string()), false);
  return r;
}

std::string utc_timestamp(std::chrono::system_clock::time_point t) {
  const std::time_t s = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace backdrive::runtime
