// backdrive-simdrive: the robot's drives as CANopen slaves on a SocketCAN
// interface, backed by the simulated plant (docs/can.md).
//
//   backdrive-simdrive --config robots/manus.yaml [--can-interface vcan0]
//                      [--duration S] [--fault KIND:NODE@T | ft_KIND@T ...] [--fault-script FILE] [--json]
//
// Each joint's drive (node id and scaling from the yaml's hal: section) is a
// CiA 301 slave with the CiA 402 profile: NMT and boot-up, an SDO server over
// its object dictionary (docs/can.md lists it), a heartbeat producer, the CiA 402 state
// machine, RPDO1 and TPDO1/2 on SYNC, EMCY on a fault. The plant of the
// yaml's sim: section advances one loop period per SYNC (sim_can_robot.hpp).
// With a hal.ft_sensor section it plays the F/T sensor too, on a socket of
// its own: the plant's handle force in the sensor's frames on every SYNC
// (ft_sensor.hpp).
// Faults, at T seconds after start:
//   heartbeat_stop:NODE@T   the node's heartbeat stops (its PDOs go on)
//   emcy:NODE@T             the drive faults: EMCY 2310h (continuous over-current), then fault
//   drop_pdos:NODE@T        the node's TPDOs stop (its heartbeat goes on)
//   delay_pdos:NODE:MS@T    the node's TPDOs go out MS milliseconds after the SYNC they answer
//   refuse_enable:NODE      the drive stays in switch on disabled, whatever it is told
//   ft_stop@T               the F/T sensor stops sending
//   ft_saturate@T           the F/T sensor sets its overload bit
//   ft_drop:N@T             the F/T sensor skips the frames of N SYNCs (a counter gap)
// --fault-script FILE takes the same faults from a file, one per line (# starts
// a comment), so that a campaign of faults is written once and replayed.
// Runs until --duration passes (0: until SIGINT or SIGTERM). Exit status: 0,
// or 2 on bad input (a message names file and element) or a CAN interface
// that cannot be opened.

#include <Eigen/Geometry>  // cross() in hal/sim/environment.hpp for 3-axis robots

#include "backdrive/config/error.hpp"
#include "backdrive/hal/canopen/can_hal_config.hpp"
#include "backdrive/hal/canopen/sim_can_robot.hpp"
#include "backdrive/hal/sim/sim_factory.hpp"
#include "backdrive/hal/socketcan/socketcan_bus.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/robots/robots.hpp"
#include "backdrive/runtime/system.hpp"

#include <poll.h>
#include <signal.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

double monotonic_s() {
  ::timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Fault {
  std::string kind;
  int node = 0;
  double arg = 0.0;  // delay_pdos: the delay [ms]
  double t_s = 0.0;
  bool done = false;
};

bool is_ft_fault(const std::string& kind) { return kind == "ft_stop" || kind == "ft_saturate" || kind == "ft_drop"; }

Fault parse_fault(const std::string& spec) {
  const std::string head = spec.substr(0, spec.find_first_of(":@"));
  if (head == "ft_stop" || head == "ft_saturate") {  // ft_KIND@T: the sensor has no node
    Fault f;
    f.kind = head;
    const std::string rest = spec.substr(head.size());
    try {
      std::size_t used = 0;
      if (rest.empty()) return f;
      if (rest[0] != '@') throw std::invalid_argument("form");
      const std::string t = rest.substr(1);
      f.t_s = std::stod(t, &used);
      if (used != t.size() || !(f.t_s >= 0.0)) throw std::invalid_argument("time");
    } catch (const std::exception&) {
      throw backdrive::ConfigError("(command line)", "--fault", "'" + spec + "': expected " + head + "@T, T seconds >= 0");
    }
    return f;
  }
  const auto colon = spec.find(':');
  if (colon == std::string::npos) {
    throw backdrive::ConfigError("(command line)", "--fault", "'" + spec + "': expected KIND:NODE@T (see --help)");
  }
  Fault f;
  f.kind = spec.substr(0, colon);
  if (f.kind != "heartbeat_stop" && f.kind != "emcy" && f.kind != "drop_pdos" && f.kind != "delay_pdos" &&
      f.kind != "refuse_enable" && f.kind != "ft_drop") {
    throw backdrive::ConfigError("(command line)", "--fault",
                                 "unknown fault '" + f.kind +
                                     "' (known: heartbeat_stop, emcy, drop_pdos, delay_pdos, refuse_enable, ft_stop, "
                                     "ft_saturate, ft_drop)");
  }
  const std::string rest = spec.substr(colon + 1);
  const auto at = rest.find('@');
  try {
    std::size_t used = 0;
    std::string node = rest.substr(0, at);
    if (f.kind == "delay_pdos") {  // NODE:MS
      const auto c = node.find(':');
      if (c == std::string::npos) throw std::invalid_argument("delay");
      const std::string ms = node.substr(c + 1);
      f.arg = std::stod(ms, &used);
      if (used != ms.size() || !(f.arg > 0.0 && f.arg <= 1000.0)) throw std::invalid_argument("delay");
      node = node.substr(0, c);
    }
    f.node = std::stoi(node, &used);
    if (used != node.size()) throw std::invalid_argument("node");
    if (at != std::string::npos) {
      const std::string t = rest.substr(at + 1);
      f.t_s = std::stod(t, &used);
      if (used != t.size() || !(f.t_s >= 0.0)) throw std::invalid_argument("time");
    }
  } catch (const std::exception&) {
    throw backdrive::ConfigError("(command line)", "--fault",
                                 "'" + spec + "': expected " +
                                     (f.kind == "delay_pdos" ? "delay_pdos:NODE:MS@T, 0 < MS <= 1000" : "KIND:NODE@T") +
                                     ", T seconds >= 0");
  }
  if (f.kind == "ft_drop" && f.node < 1) {
    throw backdrive::ConfigError("(command line)", "--fault", "'" + spec + "': ft_drop:N@T drops the frames of N >= 1 SYNCs");
  }
  return f;
}

/// The faults of a script: one spec per line, # to the end of a line is a comment.
std::vector<Fault> read_fault_script(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw backdrive::ConfigError(path, "(file)", "cannot be read");
  std::vector<Fault> faults;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    line = line.substr(0, line.find('#'));
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos) continue;
    const auto e = line.find_last_not_of(" \t\r");
    try {
      faults.push_back(parse_fault(line.substr(b, e - b + 1)));
    } catch (const backdrive::ConfigError& err) {
      throw backdrive::ConfigError(path, "line " + std::to_string(n), err.problem());
    }
  }
  return faults;
}

struct Cli {
  std::string config;
  std::string can_interface;
  double duration_s = 0.0;
  std::vector<std::string> faults;
  std::string fault_script;
  bool json = false;
};

template <backdrive::RobotModel M>
int run(const M& model, const Cli& cli, const backdrive::runtime::RobotFile& file,
        const backdrive::hal::canopen::CanHalConfig& hal_cfg, std::vector<Fault> faults) {
  using namespace backdrive;
  namespace co = hal::canopen;
  const std::string iface = cli.can_interface.empty() ? hal_cfg.can_interface : cli.can_interface;
  for (const Fault& f : faults) {
    if (is_ft_fault(f.kind)) {
      if (!hal_cfg.ft_sensor.present) {
        throw ConfigError("(command line)", "--fault", f.kind + " needs an F/T sensor: " + file.path.string() +
                                                          " has no hal.ft_sensor section");
      }
      continue;
    }
    if (std::none_of(hal_cfg.drives.begin(), hal_cfg.drives.end(), [&](const auto& d) { return d.node == f.node; })) {
      throw ConfigError("(command line)", "--fault", "node " + std::to_string(f.node) + " is not a drive of " + file.path.string());
    }
  }
  // One socket per drive, each passing only what its node is sent (NMT, SYNC, its SDO and RPDO1).
  std::vector<std::unique_ptr<hal::can::SocketCanBus>> sockets;
  std::vector<hal::can::CanBus*> buses;
  for (const co::DriveScaling& d : hal_cfg.drives) {
    hal::can::SocketCanOptions o;
    const auto n = static_cast<canid_t>(d.node);
    o.filters = {{0x000, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}, {0x080, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                 {0x600 + n, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}, {0x200 + n, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
    o.error_frames = false;
    sockets.push_back(std::make_unique<hal::can::SocketCanBus>(iface, o));
    buses.push_back(sockets.back().get());
  }
  // The F/T sensor's socket only sends: its filter passes nothing (an extended remote frame of an id no one uses).
  std::unique_ptr<hal::can::SocketCanBus> sensor_socket;
  if (hal_cfg.ft_sensor.present) {
    hal::can::SocketCanOptions o;
    o.filters = {{CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK, CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK}};
    o.error_frames = false;
    sensor_socket = std::make_unique<hal::can::SocketCanBus>(iface, o);
  }
  auto params = hal::sim::make_sim_device_params(file.sim, model);
  params.latency_ticks = 0;  // the SYNC is the cycle of latency (sim_can_robot.hpp)
  auto plant = std::make_unique<hal::sim::SimDevice<M>>(model, std::move(params),
                                                        hal::sim::make_environment<M::kTaskDim>(file.sim));
  const double period_s = 1.0 / file.loop.rate_hz;
  co::SimCanRobot<M> robot(buses, hal_cfg, std::move(plant), period_s, sensor_socket.get());

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const double t0 = monotonic_s();
  robot.power_on(0.0);
  for (Fault& f : faults) {
    if (f.kind == "refuse_enable") {
      for (int i = 0; i < M::kDof; ++i) {
        if (hal_cfg.drives[static_cast<std::size_t>(i)].node == f.node) robot.drive(i).set_refuse_enable(true);
      }
      f.done = true;
    }
  }
  if (!cli.json) {
    std::printf("backdrive-simdrive: %zu drives (nodes", hal_cfg.drives.size());
    for (const auto& d : hal_cfg.drives) std::printf(" %d", d.node);
    std::printf(") on %s, plant %s at %.0f Hz per SYNC", iface.c_str(), file.info.name.c_str(), file.loop.rate_hz);
    if (hal_cfg.ft_sensor.present) {
      std::printf(", F/T sensor at %03Xh", static_cast<unsigned>(hal_cfg.ft_sensor.force_id));
      if (hal_cfg.ft_sensor.torque_id >= 0) std::printf(" and %03Xh", static_cast<unsigned>(hal_cfg.ft_sensor.torque_id));
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::vector<::pollfd> fds;
  for (const auto& s : sockets) fds.push_back({s->fd(), POLLIN, 0});
  std::uint64_t last_cycles = 0;
  double last_sync_s = -1.0, min_p = 1e9, max_p = 0.0, sum_p = 0.0;
  std::uint64_t periods = 0;
  while (!g_stop.load()) {
    const double now = monotonic_s() - t0;
    if (cli.duration_s > 0.0 && now >= cli.duration_s) break;
    (void)::poll(fds.data(), fds.size(), 2);  // wakes on a frame; 2 ms for the heartbeats
    const double t = monotonic_s() - t0;
    for (Fault& f : faults) {
      if (f.done || t < f.t_s) continue;
      if (f.kind == "ft_stop") robot.set_ft_silent(true);
      if (f.kind == "ft_saturate") robot.set_ft_saturated(true);
      if (f.kind == "ft_drop") robot.ft_drop_frames(f.node);
      if (is_ft_fault(f.kind)) {
        f.done = true;
        if (!cli.json) std::printf("backdrive-simdrive: t = %.3f s: %s on the F/T sensor\n", t, f.kind.c_str());
        continue;
      }
      for (int i = 0; i < M::kDof; ++i) {
        if (hal_cfg.drives[static_cast<std::size_t>(i)].node != f.node) continue;
        if (f.kind == "heartbeat_stop") robot.drive(i).set_heartbeat_silent(true);
        if (f.kind == "emcy") robot.drive(i).raise_fault(0x2310);
        if (f.kind == "drop_pdos") robot.drive(i).set_pdos_silent(true);
        if (f.kind == "delay_pdos") robot.drive(i).set_pdo_delay(1e-3 * f.arg);
      }
      f.done = true;
      if (!cli.json) std::printf("backdrive-simdrive: t = %.3f s: %s on node %d\n", t, f.kind.c_str(), f.node);
    }
    robot.step(t);
    if (robot.cycles() != last_cycles) {
      if (last_sync_s >= 0.0 && robot.cycles() == last_cycles + 1) {
        const double p = t - last_sync_s;
        min_p = std::min(min_p, p);
        max_p = std::max(max_p, p);
        sum_p += p;
        ++periods;
      }
      last_cycles = robot.cycles();
      last_sync_s = t;
    }
  }
  std::uint64_t rx_dropped = 0, tx_dropped = 0;
  for (const auto& s : sockets) {
    rx_dropped += s->counters().rx_dropped;
    tx_dropped += s->counters().tx_dropped;
  }
  if (sensor_socket) {
    rx_dropped += sensor_socket->counters().rx_dropped;
    tx_dropped += sensor_socket->counters().tx_dropped;
  }
  json out = {{"interface", iface},
              {"drives", hal_cfg.drives.size()},
              {"syncs", robot.cycles()},
              {"sync_period_mean_ms", periods > 0 ? 1e3 * sum_p / static_cast<double>(periods) : 0.0},
              {"sync_period_min_ms", periods > 0 ? 1e3 * min_p : 0.0},
              {"sync_period_max_ms", periods > 0 ? 1e3 * max_p : 0.0},
              {"batched_syncs", robot.batched_syncs()},
              {"rx_dropped", rx_dropped},
              {"tx_dropped", tx_dropped}};
  if (robot.plays_ft_sensor()) {
    out["ft_frames_sent"] = robot.ft_frames_sent();
    out["ft_frames_withheld"] = robot.ft_frames_withheld();
  }
  std::printf("%s\n", cli.json ? out.dump().c_str() : ("backdrive-simdrive: " + out.dump()).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace backdrive;
  CLI::App app{"backdrive-simdrive: the robot's drives as CANopen (CiA 301/402) slaves on a SocketCAN interface, "
               "and its F/T sensor when the yaml has hal.ft_sensor, backed by the simulated plant (docs/can.md)"};
  Cli cli;
  app.add_option("--config", cli.config, "robot yaml with a hal: section (drives, scaling) and a sim: section (the plant)")
      ->required();
  app.add_option("--can-interface", cli.can_interface, "SocketCAN interface (default: hal.can_interface)");
  app.add_option("--duration", cli.duration_s, "seconds to run (0: until SIGINT/SIGTERM)")->check(CLI::NonNegativeNumber);
  app.add_option("--fault", cli.faults,
                 "inject a fault: heartbeat_stop:NODE@T, emcy:NODE@T, drop_pdos:NODE@T, delay_pdos:NODE:MS@T (TPDOs "
                 "MS ms after their SYNC), refuse_enable:NODE; with "
                 "hal.ft_sensor: ft_stop@T (the F/T sensor falls silent), ft_saturate@T (its overload bit), "
                 "ft_drop:N@T (it skips N SYNCs' frames)");
  app.add_option("--fault-script", cli.fault_script,
                 "a file of faults, one --fault spec per line (# starts a comment), added to those of --fault");
  app.add_flag("--json", cli.json, "print only the final statistics as JSON");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }
  try {
    const fs::path config(cli.config);
    if (!fs::is_regular_file(config)) throw ConfigError(cli.config, "(file)", "does not exist or is not a file");
    std::vector<Fault> faults;
    for (const std::string& f : cli.faults) faults.push_back(parse_fault(f));
    if (!cli.fault_script.empty()) {
      for (Fault& f : read_fault_script(cli.fault_script)) faults.push_back(std::move(f));
    }
    const runtime::RobotFile file = runtime::load_robot_file(config);
    const hal::canopen::CanHalConfig hal_cfg = hal::canopen::load_can_hal_config(config);
    if (!hal_cfg.present) throw ConfigError(config.string(), "hal", "missing: the drives' node ids and scaling (docs/can.md)");
    const robots::AnyRobot robot = robots::load_robot(config);
    return std::visit([&](const auto& model) { return run(model, cli, file, hal_cfg, faults); }, robot);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "backdrive-simdrive: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const hal::can::CanOpenError& e) {
    std::fprintf(stderr, "backdrive-simdrive: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "backdrive-simdrive: error: %s\n", e.what());
    return kExitBadInput;
  }
}
