// Running gnuplot (gnuplot.hpp): posix_spawnp, the script through a pipe on its
// stdin, its stderr into an unlinked temporary file (no pipe to fill up while
// we still write the script), SIGPIPE held off while writing.
#include "gnuplot.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <system_error>

extern char** environ;

namespace backdrive::tools {

namespace fs = std::filesystem;

std::string gnuplot_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string gnuplot_terminal(const fs::path& output, int width_px, int height_px, const std::string& font) {
  std::string ext = output.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string size = " size " + std::to_string(width_px) + "," + std::to_string(height_px) + " font " + gnuplot_quote(font);
  std::string t;
  if (ext == ".png") {
    t = "set terminal pngcairo" + size + "\n";
  } else if (ext == ".svg") {
    t = "set terminal svg" + size + " background '#ffffff'\n";
  } else {
    throw GnuplotError(output.string() + ": a figure is drawn as .png or .svg, not '" +
                       (ext.empty() ? std::string("(no extension)") : output.extension().string()) + "'");
  }
  return t + "set output " + gnuplot_quote(output.string()) + "\n";
}

namespace {

struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  void reset() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

std::string errno_text(int e) { return std::strerror(e); }

/// Writes all of `text` to `fd`; false if the reader went away (EPIPE).
/// SIGPIPE is blocked in this thread meanwhile and a SIGPIPE we caused is consumed.
bool write_all_no_sigpipe(int fd, const std::string& text) {
  sigset_t pipe_set, old_mask, pending;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_mask);
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE) == 1;
  bool ok = true;
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ok = false;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (!ok && errno == EPIPE && !was_pending) {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &zero) < 0 && errno == EINTR) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  return ok;
}

std::string read_all(int fd) {
  std::string s;
  if (::lseek(fd, 0, SEEK_SET) < 0) return s;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    s.append(buf, static_cast<std::size_t>(n));
  }
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

void run_gnuplot(const std::string& script, const fs::path& output_for_errors) {
  const std::string out = output_for_errors.string();
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) throw GnuplotError("drawing " + out + ": cannot make a pipe for gnuplot: " + errno_text(errno));
  Fd read_end(p[0]), write_end(p[1]);
  char err_template[] = "/tmp/backdrive-gnuplot-err-XXXXXX";
  Fd err(::mkostemp(err_template, O_CLOEXEC));
  if (err.fd < 0) throw GnuplotError("drawing " + out + ": cannot make a file for gnuplot's messages: " + errno_text(errno));
  ::unlink(err_template);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, read_end.fd, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, err.fd, 2);
  std::string prog = "gnuplot";
  char* argv[] = {prog.data(), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc == ENOENT) throw GnuplotError("gnuplot not found: install gnuplot-nox (tools/quickstart.sh deps)");
  if (rc != 0) throw GnuplotError("drawing " + out + ": cannot start gnuplot: " + errno_text(rc));
  read_end.reset();

  write_all_no_sigpipe(write_end.fd, script);  // if gnuplot stopped reading, its status says why
  write_end.reset();                           // end of the script: gnuplot draws and exits

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw GnuplotError("drawing " + out + ": waiting for gnuplot: " + errno_text(errno));
  }
  const std::string messages = read_all(err.fd);
  const std::string said = messages.empty() ? std::string("(gnuplot printed nothing)") : "gnuplot said:\n" + messages;
  if (WIFSIGNALED(status)) {
    throw GnuplotError("drawing " + out + ": gnuplot was killed by signal " + std::to_string(WTERMSIG(status)) + "; " + said);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw GnuplotError("drawing " + out + ": gnuplot failed (exit status " + std::to_string(WEXITSTATUS(status)) + "); " + said);
  }
  std::error_code ec;
  if (!fs::exists(output_for_errors, ec) || fs::file_size(output_for_errors, ec) == 0 || ec) {
    throw GnuplotError("drawing " + out + ": gnuplot exited without drawing it; " + said);
  }
}

}  // namespace backdrive::tools
