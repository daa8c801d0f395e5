// The whole CAN path on the real Linux CAN stack (issue 11, ctest -L vm),
// inside the VM of tools/vm/can-vm.sh: backdrive-simdrive plays MIT-MANUS's
// two drives on vcan0 and `backdrive-run --hal socketcan` controls them.
// What happened is read off the wire (candump -L, the kernel's timestamps),
// from the run's JSON and from its LCM log; never from the master's own
// bookkeeping alone.
//   1. 10 s at 1 kHz: bring-up, CiA 402 enable, cyclic torque, a clean
//      shutdown; the SYNC period and the lost frames are printed.
//   2. A heartbeat that stops: the drive's torque is off within the consumer
//      time plus a tick (measured on the wire), the log says why.
//   3. An EMCY: a fault, decoded in the log.
//   4. A drive that refuses to enable: the bring-up fails with the drive, the
//      step and the reason, and no frame ever carries torque.
//   5. cangen floods the bus for 5 s with frames on an identifier no drive
//      uses: counted and ignored, control continues without a fault.
//   6. cangen floods it with random identifiers (NMT, SYNC, EMCY, the drives'
//      own among them): no crash, the garbage is counted, and the run ends
//      as the loop's statuses say (a random EMCY-shaped frame is a fault).
// The VM emulates its CPU (TCG), so the loop misses some ticks; the bounds
// below leave room for that and say so.

#include "lcm_log.hpp"
#include "process.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/wait.h>
#include <time.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace std::chrono_literals;

const std::string kBin = BACKDRIVE_BIN_DIR;

int shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + (WIFSIGNALED(rc) ? WTERMSIG(rc) : 0);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One candump -L line: "(1797599103.216969) vcan0 080#" → time, id, data bytes.
struct WireFrame {
  double t = 0.0;
  int id = -1;
  std::vector<int> data;
};

std::vector<WireFrame> read_candump(const fs::path& p, long& witness_drops) {
  std::vector<WireFrame> out;
  std::ifstream in(p);
  witness_drops = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find("DROPCOUNT") != std::string::npos) ++witness_drops;  // candump -d: its own socket lost frames
    WireFrame f;
    char iface[32] = {};
    char frame[160] = {};
    if (std::sscanf(line.c_str(), "(%lf) %31s %159s", &f.t, iface, frame) != 3) continue;
    const std::string s = frame;
    const auto hash = s.find('#');
    if (hash == std::string::npos || hash > 3) continue;  // standard frames only (an extended id has 8 digits)
    f.id = std::stoi(s.substr(0, hash), nullptr, 16);
    const std::string d = s.substr(hash + 1);
    if (!d.empty() && d[0] == 'R') continue;  // remote frame
    for (std::size_t i = 0; i + 1 < d.size(); i += 2) f.data.push_back(std::stoi(d.substr(i, 2), nullptr, 16));
    out.push_back(std::move(f));
  }
  return out;
}

int rpdo_torque(const WireFrame& f) {
  return static_cast<std::int16_t>(f.data[2] | (f.data[3] << 8));
}
int rpdo_controlword(const WireFrame& f) { return f.data[0] | (f.data[1] << 8); }

// robots/manus.yaml as shipped, but for three bounds on stalls: the VM emulates its
// CPU (TCG), whose stalls reach 10 ms, the shipped values. Here they are 30 ms (the
// PDO timeout, both ends), 30 missed ticks and 30 overruns in a row. Nothing else
// changes: the heartbeat's consumer time, the laws, the safety limits are as shipped.
std::string vm_robot() {
  static const std::string path = [] {
    const fs::path dir = fs::current_path() / "robot";
    fs::create_directories(dir);
    std::string yaml = slurp(std::string(BACKDRIVE_SOURCE_DIR) + "/robots/manus.yaml");
    const std::pair<std::string, std::string> edits[] = {{"pdo_timeout_s: 0.01", "pdo_timeout_s: 0.03"},
                                                         {"max_missed_ticks: 10", "max_missed_ticks: 30"},
                                                         {"max_consecutive_overruns: 10", "max_consecutive_overruns: 30"}};
    for (const auto& [from, to] : edits) {
      const auto at = yaml.find(from);
      if (at == std::string::npos) return "(robots/manus.yaml has no '" + from + "')";
      yaml.replace(at, from.size(), to);
    }
    std::ofstream(dir / "manus.yaml") << yaml;
    fs::copy_file(std::string(BACKDRIVE_SOURCE_DIR) + "/robots/manus.urdf", dir / "manus.urdf",
                  fs::copy_options::overwrite_existing);
    return (dir / "manus.yaml").string();
  }();
  return path;
}

struct PathRun {
  fs::path dir;
  int run_status = -1;
  json run;
  json simdrive;
  std::string run_stderr;
  std::vector<WireFrame> wire;
  long witness_drops = 0;  // candump's own losses: the wire record is then incomplete
};

// simdrive (with `faults`) and candump in the background, backdrive-run for `duration_s` in front.
PathRun run_path(const std::string& name, double duration_s, const std::string& faults,
                 const std::string& meanwhile = "") {
  PathRun r;
  r.dir = fs::current_path() / name;
  fs::remove_all(r.dir);
  fs::create_directories(r.dir);
  const std::string d = r.dir.string();
  const int span = static_cast<int>(duration_s) + 6;
  EXPECT_EQ(shell("(timeout " + std::to_string(span + 60) + " taskset -c 0 candump -d -r 33554432 -L vcan0,000:7FF,080:7FF,081:7FF,082:7FF,181:7FF,182:7FF,201:7FF,202:7FF,701:7FF,702:7FF > " + d + "/wire.log 2>&1 &)"), 0);
  std::this_thread::sleep_for(1s);  // candump binds (the emulated CPU is slow to start a process)
  const std::string robot = vm_robot();
  // The drives stand in for hardware: they run at a real-time priority, below the loop's 80.
  EXPECT_EQ(shell("(taskset -c 0 chrt -f 70 " + kBin + "/backdrive-simdrive --config " + robot + " --can-interface vcan0 --duration " +
                  std::to_string(span - 1) + " " + faults + " > " + d + "/simdrive.out 2> " + d + "/simdrive.err &)"),
            0);
  // the drives bind their sockets and boot: simdrive's first line comes after the boot-up messages
  bool booted = false;
  for (int i = 0; i < 2000 && !booted; ++i) {
    booted = slurp(r.dir / "simdrive.out").find("drives (nodes 1 2) on vcan0") != std::string::npos;
    if (!booted) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(booted) << "backdrive-simdrive did not boot: " << slurp(r.dir / "simdrive.err");
  if (!meanwhile.empty()) {
    EXPECT_EQ(shell("((" + meanwhile + ") &)"), 0);
  }
  r.run_status = shell(kBin + "/backdrive-run --config " + robot + " --hal socketcan --can-interface vcan0 --duration " +
                       std::to_string(duration_s) + " --lcm-url memq:// --log " + d + "/run.lcmlog --json > " + d +
                       "/run.json 2> " + d + "/run.err");
  r.run_stderr = slurp(r.dir / "run.err");
  const std::string run_text = slurp(r.dir / "run.json");
  r.run = json::parse(run_text, nullptr, false);
  EXPECT_FALSE(r.run.is_discarded()) << "backdrive-run printed no JSON: " << run_text << r.run_stderr;
  // its last line: "backdrive-simdrive: {...}", the statistics
  std::string stats;
  for (int i = 0; i < (span + 2) * 100 && stats.empty(); ++i) {
    const std::string out = slurp(r.dir / "simdrive.out");
    const auto at = out.rfind("backdrive-simdrive: {");
    if (at != std::string::npos && out.back() == '\n') stats = out.substr(at + 20);
    if (stats.empty()) std::this_thread::sleep_for(10ms);
  }
  r.simdrive = json::parse(stats, nullptr, false);
  EXPECT_FALSE(r.simdrive.is_discarded()) << "backdrive-simdrive printed no JSON: " << slurp(r.dir / "simdrive.err");
  // The witness runs below the drives' priority and lags behind while the loop runs: let it
  // catch up (its file stops growing for 1 s), then stop it and wait for it to go.
  std::uintmax_t size = 0;
  for (int quiet = 0, i = 0; quiet < 10 && i < 3000; ++i) {
    std::this_thread::sleep_for(100ms);
    const std::uintmax_t now = fs::exists(r.dir / "wire.log") ? fs::file_size(r.dir / "wire.log") : 0;
    quiet = now == size ? quiet + 1 : 0;
    size = now;
  }
  (void)shell("pkill -INT -x candump");
  for (int i = 0; i < 1000 && shell("pidof candump > /dev/null") == 0; ++i) std::this_thread::sleep_for(10ms);
  r.wire = read_candump(r.dir / "wire.log", r.witness_drops);
  EXPECT_EQ(r.witness_drops, 0) << "candump, the witness, lost frames: the wire's record is incomplete";
  return r;
}

/// How well the emulated machine keeps a 1 kHz period: the mean lateness [µs] of 2000
/// absolute 1 ms wake-ups of a SCHED_FIFO 80 thread on CPU 1 (the loop's priority and CPU),
/// as cyclictest measures it. Measured once per suite, before the path runs.
double wake_latency_us() {
  static const double mean = [] {
    double sum = 0.0;
    int n = 0;
    std::vector<double> lates;
    lates.reserve(2000);
    std::thread t([&] {
      sched_param sp{};
      sp.sched_priority = 80;
      const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
      cpu_set_t cpus;
      CPU_ZERO(&cpus);
      CPU_SET(1, &cpus);
      const bool pinned = pthread_setaffinity_np(pthread_self(), sizeof cpus, &cpus) == 0;
      std::printf("[can path] wake-up probe: %s, %s\n", fifo ? "SCHED_FIFO 80" : "SCHED_FIFO refused (normal priority)",
                  pinned ? "CPU 1" : "not pinned");
      timespec next{};
      clock_gettime(CLOCK_MONOTONIC, &next);
      for (int i = 0; i < 2000; ++i) {
        next.tv_nsec += 1'000'000;
        if (next.tv_nsec >= 1'000'000'000) {
          next.tv_nsec -= 1'000'000'000;
          ++next.tv_sec;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        timespec now{};
        clock_gettime(CLOCK_MONOTONIC, &now);
        const double late = 1e6 * static_cast<double>(now.tv_sec - next.tv_sec) + 1e-3 * static_cast<double>(now.tv_nsec - next.tv_nsec);
        sum += late;
        lates.push_back(late);
        ++n;
      }
    });
    t.join();
    if (n == 0) return 1e9;
    std::sort(lates.begin(), lates.end());
    std::printf("[can path] wake-up probe: late by mean %.0f, p50 %.0f, p99 %.0f, max %.0f us over %d periods\n", sum / n,
                lates[lates.size() / 2], lates[lates.size() * 99 / 100], lates.back(), n);
    return sum / n;
  }();
  return mean;
}

// The path's tests hold a 1 kHz loop, its drives and a witness on two emulated
// CPUs, and their bounds are times. On the machine of 2026-12-22 (a VM boot of
// 14 s, twice the 7 s measured before) a bare 1 kHz wake-up in the VM was
// 274-305 µs late on average (cyclictest, and this probe), and every timed
// path test ended on stalls the emulator caused (PDO timeouts, lost
// heartbeats, overruns; the simulated drives batched hundreds of SYNCs).
// Above kMaxWakeLatencyUs those tests are skipped, with the figure; the
// threshold is a judgement between that failing machine and a native wake-up
// (tens of µs), not a measurement of a passing one; the mean is the gate, the
// tail (p99, max) is printed beside it. The loopback-bus tests
// (tests/sim/test_canopen_loop.cpp) check the same faults (late PDOs and the
// F/T sensor's too) through the loop with no clock to keep, on every machine.
constexpr double kMaxWakeLatencyUs = 150.0;

class CanPathVm : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::getenv("BACKDRIVE_IN_VM") == nullptr) GTEST_SKIP() << "runs inside tools/vm/can-vm.sh (ctest -L vm)";
  }
  /// For the tests whose bounds are times: skip them on an emulator too slow to hold 1 kHz.
  static bool too_slow() {
    const double us = wake_latency_us();
    std::printf("[can path] the VM's 1 kHz wake-up: %.0f us late on average (timed tests need <= %.0f)\n", us,
                kMaxWakeLatencyUs);
    return us > kMaxWakeLatencyUs;
  }
};

#define SKIP_IF_EMULATION_TOO_SLOW()                                                                               \
  do {                                                                                                             \
    if (too_slow()) {                                                                                              \
      GTEST_SKIP() << "the emulated machine is too slow to hold the 1 kHz path: its wake-up is "                   \
                   << wake_latency_us() << " us late on average, > " << kMaxWakeLatencyUs                          \
                   << " us (docs/can.md, A slow emulator)";                                                        \
    }                                                                                                              \
  } while (false)

TEST_F(CanPathVm, TenSecondsAtOneKilohertzBringUpCyclicTorqueAndACleanShutdown) {
  SKIP_IF_EMULATION_TOO_SLOW();
  const PathRun r = run_path("whole", 10.0, "");
  ASSERT_EQ(r.run_status, 0) << r.run_stderr << r.run.dump();
  EXPECT_EQ(r.run["exit_reason"], "completed");
  EXPECT_EQ(r.run["faults"], 0);
  EXPECT_EQ(r.run["device_status"], "");
  // the VM emulates its CPU: some ticks are missed (the loop counts them); most are not
  EXPECT_GE(r.run["ticks"].get<long>(), 8000) << r.run.dump();
  // SYNC on the wire: one per tick, at the loop's period
  std::vector<double> sync_t;
  std::map<int, int> count;
  // SYNCs are sent through the bring-up, but a drive answers only once NMT operational:
  // count each drive's from the master's NMT start to it
  std::map<int, double> first_tpdo;  // TPDO1 id -> the time of its node's NMT start
  for (const WireFrame& f : r.wire) {
    if (f.id == 0x000 && f.data.size() == 2 && f.data[0] == 0x01 && (f.data[1] == 1 || f.data[1] == 2)) {
      first_tpdo[0x180 + f.data[1]] = f.t;
    }
  }
  ASSERT_EQ(first_tpdo.size(), 2U) << "no NMT start to a drive on the wire";
  std::map<int, long> syncs_owed;
  int torque_frames = 0, max_abs_torque = 0;
  for (const WireFrame& f : r.wire) {
    ++count[f.id];
    if (f.id == 0x080) {
      sync_t.push_back(f.t);
      for (const auto& [id, t] : first_tpdo) {
        if (f.t > t) ++syncs_owed[id];
      }
    }
    if ((f.id == 0x201 || f.id == 0x202) && f.data.size() == 4) {
      if (rpdo_torque(f) != 0) ++torque_frames;
      max_abs_torque = std::max(max_abs_torque, std::abs(rpdo_torque(f)));
    }
  }
  ASSERT_GT(sync_t.size(), 8000U);
  // the periods of the run itself (the bring-up's SYNCs and the pause before the loop's first tick left out)
  std::vector<double> periods;
  for (std::size_t i = 1; i < sync_t.size(); ++i) periods.push_back(sync_t[i] - sync_t[i - 1]);
  std::vector<double> steady(periods.end() - 8000, periods.end());
  double sum = 0.0;
  for (double p : steady) sum += p;
  const double mean_ms = 1e3 * sum / static_cast<double>(steady.size());
  std::sort(steady.begin(), steady.end());
  const double p50_ms = 1e3 * steady[steady.size() / 2], p99_ms = 1e3 * steady[steady.size() * 99 / 100];
  const double max_ms = 1e3 * steady.back(), min_ms = 1e3 * steady.front();
  // Every SYNC is answered by each drive's TPDO1 (0x181, 0x182); candump records these
  // identifiers only (all of them would load the emulated CPU).
  const long syncs = static_cast<long>(sync_t.size());
  const long lost1 = syncs_owed[0x181] - count[0x181], lost2 = syncs_owed[0x182] - count[0x182];
  std::printf("[can path] SYNC on the wire: %ld frames; period over the last 8000: mean %.3f ms, p50 %.3f, p99 %.3f, "
              "min %.3f, max %.3f ms\n",
              syncs, mean_ms, p50_ms, p99_ms, min_ms, max_ms);
  std::printf("[can path] TPDO1 not seen on the wire for a SYNC: node 1 %ld, node 2 %ld; RPDO1 frames with torque %d "
              "(largest |torque| %d per mille)\n",
              lost1, lost2, torque_frames, max_abs_torque);
  std::printf("[can path] backdrive-run: %s\n[can path] backdrive-run ticks %ld, missed %ld, overruns %ld\n",
              r.run["can"].dump().c_str(), r.run["ticks"].get<long>(), r.run["missed_ticks"].get<long>(),
              r.run["overruns"].get<long>());
  std::printf("[can path] backdrive-simdrive: %s\n", r.simdrive.dump().c_str());
  EXPECT_NEAR(p50_ms, 1.0, 0.1) << "the loop's absolute schedule sets the SYNC";
  // the emulated CPU misses 3-9 % of the slots (a missed slot is a 2 ms period)
  EXPECT_GE(mean_ms, 0.95);
  EXPECT_LE(mean_ms, 1.25);
  EXPECT_LE(std::abs(lost1), 2) << "a SYNC sent as the run ended may go unanswered";
  EXPECT_LE(std::abs(lost2), 2);
  // the telemetry's count agrees with the wire: nothing the kernel delivered was dropped
  EXPECT_EQ(r.run["can"]["rx_dropped"], 0);
  EXPECT_EQ(r.run["can"]["tx_dropped"], 0);
  EXPECT_EQ(r.run["can"]["error_frames"], 0);
  EXPECT_EQ(r.simdrive["rx_dropped"], 0);
  EXPECT_GT(torque_frames, 5000) << "the clock task needs torque on most ticks";
  EXPECT_LE(max_abs_torque, 1000) << "max_torque_per_mille";
  // the plant moved: the hand went round the clock (from the log's BD_STATE)
  const auto log = backdrive::test::read_log(r.dir / "run.lcmlog");
  ASSERT_GT(log.states.size(), 8000U);
  double x_min = 1e9, x_max = -1e9;
  for (const auto& s : log.states) {
    x_min = std::min(x_min, static_cast<double>(s.x[0]));
    x_max = std::max(x_max, static_cast<double>(s.x[0]));
  }
  EXPECT_GT(x_max - x_min, 0.05) << "the hand crosses the clock (14 cm targets)";
  // a clean shutdown: each drive's last RPDO1 disables voltage with no torque; then NMT pre-operational
  for (int id : {0x201, 0x202}) {
    const auto last = std::find_if(r.wire.rbegin(), r.wire.rend(), [&](const WireFrame& f) { return f.id == id; });
    ASSERT_NE(last, r.wire.rend());
    EXPECT_EQ(rpdo_controlword(*last), 0x0000) << std::hex << id;
    EXPECT_EQ(rpdo_torque(*last), 0);
  }
  const auto nmt = std::count_if(r.wire.begin(), r.wire.end(), [](const WireFrame& f) {
    return f.id == 0x000 && f.data.size() == 2 && f.data[0] == 0x80;
  });
  EXPECT_EQ(nmt, 2) << "enter pre-operational, one per drive";
}

TEST_F(CanPathVm, AHeartbeatThatStopsTakesTheTorqueOffWithinTheConsumerTimePlusATick) {
  SKIP_IF_EMULATION_TOO_SLOW();
  const PathRun r = run_path("heartbeat", 5.0, "--fault heartbeat_stop:2@3");
  EXPECT_NE(r.run_status, 0);
  EXPECT_NE(r.run["device_status"].get<std::string>().find("node 2: heartbeat lost"), std::string::npos)
      << r.run.dump();
  double last_heartbeat = -1.0, torque_off = -1.0;
  for (const WireFrame& f : r.wire) {
    if (f.id == 0x702 && f.data.size() == 1 && f.data[0] == 0x05) last_heartbeat = f.t;
  }
  ASSERT_GT(last_heartbeat, 0.0);
  for (const WireFrame& f : r.wire) {
    if (f.t > last_heartbeat && f.id == 0x202 && f.data.size() == 4 && rpdo_controlword(f) == 0x0000) {
      torque_off = f.t;
      break;
    }
  }
  ASSERT_GT(torque_off, 0.0) << "no disable voltage to node 2 after its last heartbeat";
  const double detected_ms = 1e3 * (torque_off - last_heartbeat);
  std::printf("[can path] heartbeat of node 2 last seen; its torque off %.1f ms later (consumer time 50 ms)\n",
              detected_ms);
  // 50 ms consumer time + one 1 ms tick, and 10 ms for the emulated CPU's late ticks
  EXPECT_LE(detected_ms, 50.0 + 1.0 + 10.0);
  EXPECT_GE(detected_ms, 50.0);
  const auto log = backdrive::test::read_log(r.dir / "run.lcmlog");
  const bool said = std::any_of(log.events.begin(), log.events.end(), [](const auto& e) {
    return e.text.find("device: node 2: heartbeat lost") != std::string::npos;
  });
  EXPECT_TRUE(said) << "the fault event names the drive and the cause";
}

TEST_F(CanPathVm, AnEmcyIsAFaultDecodedInTheLog) {
  SKIP_IF_EMULATION_TOO_SLOW();
  const PathRun r = run_path("emcy", 4.0, "--fault emcy:1@2");
  EXPECT_NE(r.run_status, 0);
  const bool on_wire = std::any_of(r.wire.begin(), r.wire.end(), [](const WireFrame& f) {
    return f.id == 0x081 && f.data.size() == 8 && f.data[0] == 0x10 && f.data[1] == 0x23;
  });
  EXPECT_TRUE(on_wire) << "the drive's EMCY 2310h on the wire";
  const auto log = backdrive::test::read_log(r.dir / "run.lcmlog");
  const bool said = std::any_of(log.events.begin(), log.events.end(), [](const auto& e) {
    return e.text.find("node 1: EMCY 2310h") != std::string::npos;
  });
  EXPECT_TRUE(said) << "the log's fault event decodes the EMCY";
}

TEST_F(CanPathVm, TpdosLaterThanThePdoTimeoutAreAFaultAndAScriptInjectsThem) {
  SKIP_IF_EMULATION_TOO_SLOW();
  // the faults from a script: node 1's TPDOs 60 ms after their SYNC from t = 2 s (the PDO timeout is 30 ms here)
  const fs::path script = fs::current_path() / "delay.faults";
  {
    std::ofstream out(script);
    out << "# late PDOs\ndelay_pdos:1:60@2\n";
  }
  const PathRun r = run_path("delay", 4.0, "--fault-script " + script.string());
  EXPECT_NE(r.run_status, 0);
  EXPECT_NE(r.run["device_status"].get<std::string>().find("node 1: no status PDO (TPDO1) for 30 ms after a SYNC"),
            std::string::npos)
      << r.run.dump();
  // on the wire: node 1's torque goes off 30 ms (+ a tick) after the last TPDO1 it answered in time
  double torque_off = -1.0;
  bool enabled = false;
  for (const WireFrame& f : r.wire) {
    if (f.id != 0x201 || f.data.size() != 4) continue;
    if (rpdo_controlword(f) == 0x000F) enabled = true;
    if (enabled && rpdo_controlword(f) == 0x0000) {
      torque_off = f.t;
      break;
    }
  }
  ASSERT_GT(torque_off, 0.0) << "no disable voltage to node 1";
  double last_tpdo = -1.0;
  for (const WireFrame& f : r.wire) {
    if (f.id == 0x181 && f.t < torque_off) last_tpdo = f.t;
  }
  ASSERT_GT(last_tpdo, 0.0);
  const double detected_ms = 1e3 * (torque_off - last_tpdo);
  std::printf("[can path] TPDO1 of node 1 delayed 60 ms: its torque off %.1f ms after the last one (PDO timeout 30 ms)\n",
              detected_ms);
  EXPECT_GE(detected_ms, 30.0);
  EXPECT_LE(detected_ms, 30.0 + 1.0 + 10.0);
  const auto said = slurp(r.dir / "simdrive.out");
  EXPECT_NE(said.find("delay_pdos on node 1"), std::string::npos) << said;
}

TEST_F(CanPathVm, ADriveThatRefusesToEnableFailsTheBringUpAndNoTorqueIsEverCommanded) {
  const PathRun r = run_path("refuse", 3.0, "--fault refuse_enable:2");
  EXPECT_EQ(r.run_status, 4) << "device error";
  EXPECT_NE(r.run_stderr.find("CANopen bring-up failed: node 2: enable:"), std::string::npos) << r.run_stderr;
  int rpdos = 0;
  for (const WireFrame& f : r.wire) {
    if ((f.id == 0x201 || f.id == 0x202) && f.data.size() == 4) {
      ++rpdos;
      EXPECT_EQ(rpdo_torque(f), 0) << "a torque was sent at t = " << f.t;
    }
  }
  EXPECT_GT(rpdos, 0) << "the enable was tried (controlwords were sent)";
  EXPECT_EQ(r.run["ticks"], 0);
}

TEST_F(CanPathVm, AFloodOfForeignFramesIsCountedAndIgnoredAndControlContinues) {
  SKIP_IF_EMULATION_TOO_SLOW();
  // cangen at full speed for 5 s on 581h (random lengths and data), from 3 s after the drives
  // booted, with the run well under way. 581h is node 1's SDO answer: the kernel's filter passes
  // it, and with no transfer open the master takes it for nobody's.
  const PathRun r = run_path("foreign", 8.0, "", "sleep 3; timeout 5 cangen vcan0 -g 0 -I 581 -L r -D r >/dev/null 2>&1");
  std::printf("[can path] foreign flood: exit %d (%s), %s\n", r.run_status,
              r.run.value("exit_reason", std::string("?")).c_str(), r.run.contains("can") ? r.run["can"].dump().c_str() : "{}");
  ASSERT_TRUE(r.run.contains("can"));
  EXPECT_EQ(r.run_status, 0) << r.run_stderr;
  EXPECT_EQ(r.run["faults"], 0);
  EXPECT_GT(r.run["can"]["foreign_frames"].get<long>() + r.run["can"]["rx_dropped"].get<long>(), 1000)
      << "the flood is received (or dropped by the kernel when faster than a tick reads) and counted";
}

TEST_F(CanPathVm, RandomFramesFloodingTheBusAreCountedAndTheRunEndsAsTheLoopSays) {
  // cangen: random identifiers, lengths and data, as fast as it can, for 5 s, from 3 s after the drives booted
  const PathRun r = run_path("flood", 8.0, "", "sleep 3; timeout 5 cangen vcan0 -g 0 -I r -L r -D r >/dev/null 2>&1");
  std::printf("[can path] under a flood: exit %d (%s), device: '%s', %s\n", r.run_status,
              r.run.value("exit_reason", std::string("?")).c_str(), r.run.value("device_status", std::string()).c_str(),
              r.run.contains("can") ? r.run["can"].dump().c_str() : "{}");
  EXPECT_TRUE(r.run_status == 0 || r.run_status == 3 || r.run_status == 4 || r.run_status == 6)
      << "a status the loop documents, not a crash: " << r.run_status;
  ASSERT_TRUE(r.run.contains("can"));
  // Random identifiers include NMT, SYNC, EMCY and the drives' own: an EMCY-shaped frame is a
  // fault (a stop with its reason) within a few hundred frames. Some garbage is always counted first.
  EXPECT_GT(r.run["can"]["foreign_frames"].get<long>() + r.run["can"]["rx_dropped"].get<long>(), 0);
  if (r.run_status == 0) {
    // the run outlived the flood (cangen stopped before its end): its shutdown is on the wire
    for (int id : {0x201, 0x202}) {
      const auto last = std::find_if(r.wire.rbegin(), r.wire.rend(),
                                     [&](const WireFrame& f) { return f.id == id && f.data.size() == 4; });
      ASSERT_NE(last, r.wire.rend());
      EXPECT_EQ(rpdo_controlword(*last), 0x0000);
      EXPECT_EQ(rpdo_torque(*last), 0);
    }
  } else if (r.run_status == 4) {
    EXPECT_NE(r.run["device_status"].get<std::string>(), "") << "a device's stop says why";
  }
  EXPECT_FALSE(r.simdrive.is_discarded()) << "backdrive-simdrive survived the flood";
}

}  // namespace
