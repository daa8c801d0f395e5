#pragma once
// Helpers for the tests that run the built tools (backdrive-run, -ellipses, ...):
// start a process, capture its stdout and stderr, wait or signal it.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace backdrive::test {

inline std::string backdrive_run() { return std::string(BACKDRIVE_BIN_DIR) + "/backdrive-run"; }
inline std::string source_path(const std::string& rel) { return std::string(BACKDRIVE_SOURCE_DIR) + "/" + rel; }

struct ProcessResult {
  int status = -1;      // exit status, or 128 + signal if killed
  std::string out;
  std::string err;
  double wall_s = 0.0;
  std::string last_line() const {
    std::string s = out;
    while (!s.empty() && s.back() == '\n') s.pop_back();
    const auto p = s.rfind('\n');
    return p == std::string::npos ? s : s.substr(p + 1);
  }
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace process_detail {

/// Fork and exec argv (argv[0] a path) with stdout and stderr into the files.
inline pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& out_file,
                   const std::filesystem::path& err_file) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fo = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fo, 1);
    dup2(fe, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

inline std::string next_tag() {
  static int counter = 0;
  return std::to_string(getpid()) + "_" + std::to_string(counter++);
}

inline int exit_status(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

}  // namespace process_detail

/// Run argv (argv[0] is the program) with stdout/stderr to temp files. If
/// signal_after_s > 0, send `sig` to the child after that many seconds.
inline ProcessResult run_process(const std::vector<std::string>& argv, double signal_after_s = 0.0, int sig = SIGINT,
                                 const std::function<void(pid_t)>& during = {}) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path();
  const std::string tag = process_detail::next_tag();
  const fs::path out_file = dir / ("bd_run_out_" + tag);
  const fs::path err_file = dir / ("bd_run_err_" + tag);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = process_detail::spawn(argv, out_file, err_file);
  ProcessResult r;
  if (pid < 0) return r;
  if (signal_after_s > 0.0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(signal_after_s));
    kill(pid, sig);
  }
  if (during) during(pid);
  int st = 0;
  waitpid(pid, &st, 0);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = process_detail::exit_status(st);
  r.out = slurp(out_file);
  r.err = slurp(err_file);
  fs::remove(out_file);
  fs::remove(err_file);
  return r;
}

/// A program started in the background (a logger, a viewer) while the test
/// runs another; finish() stops it (a signal, then SIGKILL after a grace
/// period) and returns what it printed. The destructor kills a process the
/// test did not finish.
class BackgroundProcess {
 public:
  explicit BackgroundProcess(const std::vector<std::string>& argv) {
    const std::string tag = process_detail::next_tag();
    out_file_ = std::filesystem::temp_directory_path() / ("bd_bg_out_" + tag);
    err_file_ = std::filesystem::temp_directory_path() / ("bd_bg_err_" + tag);
    t0_ = std::chrono::steady_clock::now();
    pid_ = process_detail::spawn(argv, out_file_, err_file_);
  }
  ~BackgroundProcess() {
    if (pid_ > 0) (void)finish(SIGKILL, 0.0);
  }
  BackgroundProcess(const BackgroundProcess&) = delete;
  BackgroundProcess& operator=(const BackgroundProcess&) = delete;

  pid_t pid() const noexcept { return pid_; }
  /// Whether it has exited (reaps it, keeping the status for finish()).
  bool exited() {
    if (pid_ <= 0 || reaped_) return true;
    int st = 0;
    if (waitpid(pid_, &st, WNOHANG) == pid_) {
      reaped_ = true;
      status_ = process_detail::exit_status(st);
    }
    return reaped_;
  }
  /// Wait up to `wait_s` for it to exit by itself; then send `sig` and wait
  /// `grace_s` more; then SIGKILL.
  ProcessResult finish(int sig = SIGINT, double grace_s = 5.0, double wait_s = 0.0) {
    ProcessResult r;
    if (pid_ <= 0) return r;
    const auto wait_until = [&](double s) {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
      while (!exited() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      return exited();
    };
    if (!wait_until(wait_s)) {
      kill(pid_, sig);
      if (!wait_until(grace_s)) {
        kill(pid_, SIGKILL);
        int st = 0;
        waitpid(pid_, &st, 0);
        reaped_ = true;
        status_ = process_detail::exit_status(st);
      }
    }
    r.status = status_;
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    r.out = slurp(out_file_);
    r.err = slurp(err_file_);
    std::filesystem::remove(out_file_);
    std::filesystem::remove(err_file_);
    pid_ = -1;
    return r;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = -1;
  std::filesystem::path out_file_, err_file_;
  std::chrono::steady_clock::time_point t0_;
};

/// A fresh temporary directory for one test.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("bd_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

/// A fresh folder under /tmp (mkdtemp), removed with everything in it.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    std::string tmpl = (std::filesystem::temp_directory_path() / ("bd_" + name + "_XXXXXX")).string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::filesystem::path path;
};

}  // namespace backdrive::test
