// Several machines on one LCM multicast group, as a lab runs them (issue 13,
// docs/telemetry.md "Several machines"), on this machine: two network
// namespaces made by the test and joined by a veth pair, each with the
// multicast range routed onto its end of the pair (no traffic leaves the
// machine: the namespaces have no other interface). The controller runs in
// one, real time; backdrive-view (under Xvfb) and lcm-logger in the other.
// The view's screenshots of the running session show the targets, the cursor
// and, after game 5, the score bars; the remote log holds every message of
// the controller's own log, and nothing else.
//
// Namespaces need CAP_SYS_ADMIN and CAP_NET_ADMIN: as another user the test
// is skipped, saying so; as root (CI) a namespace that cannot be made fails it.
#include "process.hpp"

#include "lcm_log.hpp"

#include "png_image.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;

/// `ip ARGS...`; the output and status.
ProcessResult ip(const std::vector<std::string>& args) {
  std::vector<std::string> argv{BACKDRIVE_IP};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv);
}

/// Two namespaces joined by a veth pair, 10.213.X.1/30 and .2/30, lo up, and
/// 224.0.0.0/4 routed onto the pair in each. Removed (with the pair) on destruction.
class TwoHosts {
 public:
  TwoHosts() {
    const std::string id = std::to_string(getpid() % 100000);
    ns_[0] = "bd-ctl-" + id;
    ns_[1] = "bd-far-" + id;
    const std::string veth[2] = {"bdc" + id, "bdf" + id};  // at most 15 characters
    const std::string net = "10.213." + std::to_string(getpid() % 250) + ".";
    const std::vector<std::vector<std::string>> steps = {
        {"netns", "add", ns_[0]},
        {"netns", "add", ns_[1]},
        {"link", "add", veth[0], "netns", ns_[0], "type", "veth", "peer", "name", veth[1], "netns", ns_[1]},
        {"-n", ns_[0], "addr", "add", net + "1/30", "dev", veth[0]},
        {"-n", ns_[1], "addr", "add", net + "2/30", "dev", veth[1]},
        {"-n", ns_[0], "link", "set", "lo", "up"},
        {"-n", ns_[1], "link", "set", "lo", "up"},
        {"-n", ns_[0], "link", "set", veth[0], "up"},
        {"-n", ns_[1], "link", "set", veth[1], "up"},
        {"-n", ns_[0], "route", "add", "224.0.0.0/4", "dev", veth[0]},
        {"-n", ns_[1], "route", "add", "224.0.0.0/4", "dev", veth[1]},
    };
    for (const auto& s : steps) {
      const auto r = ip(s);
      if (r.status != 0) {
        std::ostringstream cmd;
        for (const auto& a : s) cmd << ' ' << a;
        error_ = "ip" + cmd.str() + ": " + r.err;
        return;
      }
    }
    ok_ = true;
  }
  ~TwoHosts() {
    for (const auto& n : ns_) {
      if (!n.empty()) (void)ip({"netns", "del", n});  // takes its end of the pair, and so the pair
    }
  }
  TwoHosts(const TwoHosts&) = delete;
  TwoHosts& operator=(const TwoHosts&) = delete;

  bool ok() const noexcept { return ok_; }
  const std::string& error() const noexcept { return error_; }
  /// argv run inside namespace `host` (0: the controller's, 1: the far one).
  std::vector<std::string> in(int host, const std::vector<std::string>& argv) const {
    std::vector<std::string> out{BACKDRIVE_IP, "netns", "exec", ns_[static_cast<std::size_t>(host)]};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }

 private:
  std::string ns_[2];
  std::string error_;
  bool ok_ = false;
};

/// Every event of an LCM log as (channel, payload), in log order.
std::vector<std::pair<std::string, std::string>> log_events(const fs::path& p) {
  std::vector<std::pair<std::string, std::string>> out;
  lcm::LogFile f(p.string(), "r");
  EXPECT_TRUE(f.good()) << "cannot open " << p;
  if (!f.good()) return out;
  while (const lcm::LogEvent* ev = f.readNextEvent()) {
    out.emplace_back(ev->channel, std::string(static_cast<const char*>(ev->data), static_cast<std::size_t>(ev->datalen)));
  }
  return out;
}

/// manus_000.yaml with short games (2 targets, t_m 1 s, 0.3 s dwell): six games in about 48 s of real time.
fs::path short_game_robot(const fs::path& dir) {
  fs::copy_file(source_path("robots/manus_000.urdf"), dir / "manus_000.urdf");
  std::string text = slurp(source_path("robots/manus_000.yaml"));
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"\n    targets: 8", "\n    targets: 2"},
      {"\n    dwell_time_s: 1.0", "\n    dwell_time_s: 0.3"},
      {"\n    move_time_s: 3.75 ", "\n    move_time_s: 1.0  "},
  };
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << "robots/manus_000.yaml no longer has '" << from.substr(1) << "'";
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const fs::path out = dir / "manus_short_games.yaml";
  std::ofstream(out) << text;
  return out;
}

std::string view_program() { return std::string(BACKDRIVE_BIN_DIR) + "/backdrive-view"; }

TEST(TwoHosts, TheViewAndTheLoggerInAnotherNamespaceSeeTheRunAndLogAllOfIt) {
  if (geteuid() != 0) GTEST_SKIP() << "network namespaces need root (CAP_SYS_ADMIN, CAP_NET_ADMIN); CI runs as root";
  const TwoHosts hosts;
  ASSERT_TRUE(hosts.ok()) << "could not make the two namespaces: " << hosts.error();

  ScratchDir dir("two_hosts");
  const fs::path robot = short_game_robot(dir.path);
  if (HasFailure()) return;
  const fs::path record = dir.path / "patient.json";
  const fs::path own_log = dir.path / "controller.lcmlog";
  const fs::path remote_log = dir.path / "remote.lcmlog";
  // One group, TTL 1 (one link: the veth pair), a port of this run's own, and
  // 4 MiB receive buffers (net.core.rmem_max here): seconds of a 1 kHz stream
  // for a logger the machine's load holds back (docs/telemetry.md).
  const std::string url =
      "udpm://239.255.76.67:" + std::to_string(20000 + getpid() % 20000) + "?ttl=1&recv_buf_size=4194304";

  BackgroundProcess logger(hosts.in(1, {BACKDRIVE_LCM_LOGGER, "--lcm-url=" + url, "-f", remote_log.string()}));
  // lcm-logger creates its file once it has subscribed.
  for (int i = 0; i < 250 && !fs::exists(remote_log) && !logger.exited(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(fs::exists(remote_log)) << logger.finish().err;

  const auto view = [&](const fs::path& png, double after_s) {
    return std::make_unique<BackgroundProcess>(hosts.in(
        1, {BACKDRIVE_XVFB_RUN, "-a", "-s", "-screen 0 1280x720x24", view_program(), "--lcm-url", url, "--screenshot",
            png.string(), "--after", std::to_string(after_s), "--timeout", "150"}));
  };
  // Mid-game 2; and 1.5 s after game 5 ends (about 39.6 s in; the bars stay 6 s).
  const fs::path mid = dir.path / "live-game.png", bars = dir.path / "live-scores.png";
  auto view_mid = view(mid, 10.0);
  auto view_bars = view(bars, 41.0);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the views subscribe before the first state

  const auto run = run_process(hosts.in(0, {backdrive_run(), "--config", robot.string(), "--task", "therapy",
                                            "--patient", record.string(), "--games", "6", "--lcm-url", url, "--log",
                                            own_log.string(), "--json"}));
  ASSERT_EQ(run.status, 0) << run.err << run.last_line();
  const auto stats = nlohmann::json::parse(run.last_line());

  const auto r_mid = view_mid->finish(SIGTERM, 5.0, 20.0);
  const auto r_bars = view_bars->finish(SIGTERM, 5.0, 20.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // what is in flight, and the logger's 100 ms flush
  const auto r_log = logger.finish(SIGINT, 5.0);
  EXPECT_EQ(r_mid.status, 0) << r_mid.err << r_mid.out;
  EXPECT_EQ(r_bars.status, 0) << r_bars.err << r_bars.out;

  // The pictures: the targets, the current one, the cursor; then the four bars.
  const Image a = load_png(mid);
  ASSERT_EQ(a.w, 1280) << "no screenshot of the running session";
  EXPECT_GT(a.count(120, 150, 220), 100) << "the targets' rings";
  EXPECT_GT(a.count(255, 200, 40), 200) << "the current target";
  EXPECT_GT(a.count(60, 220, 120), 100) << "the hand's cursor";
  const Image b = load_png(bars);
  ASSERT_EQ(b.w, 1280) << "no screenshot after game 5";
  const int bar_pixels = b.count(0xd6, 0x27, 0x28, 0.58, 2) + b.count(0xf0, 0xa3, 0x0a, 0.58, 2) +
                         b.count(0x2c, 0xa0, 0x2c, 0.58, 2);
  EXPECT_GT(bar_pixels, 2000) << "the four score bars";
  if (const char* keep = std::getenv("BACKDRIVE_VIEW_SCREENSHOTS")) {  // docs/images
    fs::copy_file(mid, fs::path(keep) / "view-live-game.png", fs::copy_options::overwrite_existing);
    fs::copy_file(bars, fs::path(keep) / "view-live-scores.png", fs::copy_options::overwrite_existing);
  }

  // The remote log: every message of the controller's own log, and nothing else.
  // The ring's drops are in neither (the publisher sends and logs what it takes).
  const auto own = log_events(own_log);
  const auto remote = log_events(remote_log);
  ASSERT_GT(own.size(), 40000U) << "the run is about 48 s at 1 kHz";
  std::map<std::pair<std::string, std::string>, long> missing;
  for (const auto& e : own) ++missing[e];
  long extra = 0;
  for (const auto& e : remote) {
    if (e.first == "LCM_SELF_TEST") continue;  // each udpm instance's own, at its start (LCM's, not the controller's)
    const auto it = missing.find(e);
    if (it == missing.end() || it->second == 0) {
      ++extra;
      ADD_FAILURE() << "the remote log has a message on " << e.first << " (" << e.second.size() << " bytes) the controller did not log";
    } else {
      --it->second;
    }
  }
  long not_received = 0;
  for (const auto& [e, n] : missing) {
    not_received += n;
    if (n > 0) ADD_FAILURE() << n << " message(s) on " << e.first << " (" << e.second.size() << " bytes) not received";
  }
  EXPECT_EQ(not_received, 0) << "of " << own.size() << " messages in the controller's log; the logger said: " << r_log.err;
  EXPECT_EQ(extra, 0) << "messages in the remote log that the controller did not log";
  EXPECT_EQ(own.size(), stats["telemetry_messages"].get<std::size_t>()) << "the own log holds what the publisher sent";
  EXPECT_EQ(stats["log_errors"].get<int>(), 0);
  std::cout << "controller log " << own.size() << " messages, remote log " << remote.size() << ", ring dropped "
            << stats["telemetry_dropped"] << "\n";
}

// The therapist's buttons, clicked (xdotool, under Xvfb) on a view in the far
// namespace: Pause, Resume, then Stop; the controller takes each (its log's
// command events, issuer backdrive-view) and the stop is its safe mode
// (operator_stop, exit status 6).
TEST(TwoHosts, TheTherapistsButtonsPauseResumeAndStopTheRunFromAnotherHost) {
  if (geteuid() != 0) GTEST_SKIP() << "network namespaces need root (CAP_SYS_ADMIN, CAP_NET_ADMIN); CI runs as root";
  const TwoHosts hosts;
  ASSERT_TRUE(hosts.ok()) << "could not make the two namespaces: " << hosts.error();
  ScratchDir dir("two_hosts_buttons");
  const fs::path token = dir.path / "token", own_log = dir.path / "controller.lcmlog";
  std::ofstream(token) << "0123456789abcdef0123456789abcdef\n";
  const std::string url =
      "udpm://239.255.76.67:" + std::to_string(20000 + (getpid() + 1) % 20000) + "?ttl=1&recv_buf_size=4194304";

  // The panel's row (backdrive-view draw_commands): Pause at x 8-108, Resume
  // 116-216, Stop from 224, y 26-62, in the panel that starts at 58 % of the
  // 1280-pixel window.
  const int panel_x = static_cast<int>(0.58 * 1280.0);
  const std::string click = "click() { xdotool mousemove --window \"$W\" $1 44; sleep 0.3; xdotool mousedown 1; "
                            "sleep 0.2; xdotool mouseup 1; sleep 1.5; }; ";
  const std::string script =
      "\"$@\" & V=$!; W=$(xdotool search --sync --name '^backdrive-view$' | head -n 1); sleep 3; " + click +
      "click " + std::to_string(panel_x + 58) + "; click " + std::to_string(panel_x + 166) + "; click " +
      std::to_string(panel_x + 400) + "; sleep 2; kill $V; wait $V; exit 0";
  BackgroundProcess view(hosts.in(1, {BACKDRIVE_XVFB_RUN, "-a", "-s", "-screen 0 1280x720x24", "/bin/sh", "-c", script,
                                      "sh", view_program(), "--lcm-url", url, "--max-fps", "10", "--command-token-file", token.string()}));
  const auto run = run_process(hosts.in(0, {backdrive_run(), "--config", source_path("robots/manus_000.yaml"),
                                            "--duration", "40", "--lcm-url", url, "--accept-commands",
                                            "--command-token-file", token.string(), "--log", own_log.string(), "--json"}));
  const auto v = view.finish(SIGTERM, 5.0, 15.0);
  ASSERT_EQ(run.status, 6) << "safe mode, from the stop: " << run.err << run.last_line() << "\nview: " << v.out << v.err;
  const auto j = nlohmann::json::parse(run.last_line());
  bool operator_stop = false;
  for (const auto& n : j["fault_names"]) operator_stop = operator_stop || n == "operator_stop";
  EXPECT_TRUE(operator_stop) << j["fault_names"];
  // (a stop is repeated until the view sees safe mode: one or more stops)
  EXPECT_GE(j["commands"]["taken"].get<int>(), 3) << j["commands"].dump() << "\nview: " << v.out << v.err;
  std::vector<std::string> taken;
  for (const auto& e : read_log(own_log).events) {
    if (e.type == 9) taken.push_back(e.text);
  }
  ASSERT_GE(taken.size(), 3U) << "command events in the log";
  EXPECT_EQ(taken[0].rfind("pause taken", 0), 0U) << taken[0];
  EXPECT_EQ(taken[1].rfind("resume taken", 0), 0U) << taken[1];
  for (std::size_t i = 2; i < taken.size(); ++i) EXPECT_EQ(taken[i].rfind("stop taken", 0), 0U) << taken[i];
  for (const auto& t : taken) EXPECT_NE(t.find("from backdrive-view"), std::string::npos) << t;
  EXPECT_NE(v.out.find("sent stop"), std::string::npos) << v.out << v.err;
}

}  // namespace
}  // namespace backdrive::test
