// backdrive-replay on logs of backdrive-run --fast:
// - rerun reproduces the logged torques to the bit for every law on every
//   robot file, and differs when a gain or the law changes (so the comparison
//   can fail);
// - info, csv, plot, summary and play work on a 60 s log; lcm-logplayer and
//   play republish the same messages (both into LCM's file:// provider);
// - a log cut at an arbitrary byte reads to its last whole event with a warning;
// - --help everywhere, exit 2 with the file's name on a missing or non-LCM file,
//   and rerun names what a log lacks.
#include "lcm_log.hpp"
#include "process.hpp"

#include "backdrive/controllers/laws.hpp"
#include "backdrive/telemetry/log_reader.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace backdrive::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string replay() { return std::string(BACKDRIVE_BIN_DIR) + "/backdrive-replay"; }

json last_json(const ProcessResult& r) {
  json j = json::parse(r.last_line(), nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << "not JSON: " << r.last_line() << "\nstderr: " << r.err;
  return j;
}

fs::path fast_log(const fs::path& dir, const std::string& robot, const std::string& law, double seconds,
                  const std::string& seed = "1") {
  const fs::path log = dir / (robot + "_" + law + ".lcmlog");
  const auto r = run_process({backdrive_run(), "--config", source_path("robots/" + robot + ".yaml"), "--fast", "--duration",
                              std::to_string(seconds), "--seed", seed, "--controller", law, "--log", log.string(), "--json"});
  EXPECT_EQ(r.status, 0) << robot << " " << law << ": " << r.err;
  return log;
}

/// The 60 s demo log (manus, simple impedance, clock task, simulated patient), made once.
const fs::path& demo_log() {
  struct Demo {
    fs::path dir = temp_dir("replay_demo");
    fs::path log = fast_log(dir, "manus", "simple", 60.0);
    ~Demo() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  };
  static const Demo demo;
  return demo.log;
}

TEST(Rerun, EveryLawOnEveryRobotReproducesTheLoggedTorquesToTheBit) {
  const fs::path dir = temp_dir("replay_rerun");
  for (const char* robot : {"manus", "vertical", "motus", "manus_vertical"}) {
    for (const auto& law : {"simple", "joint", "force-feedback", "nac"}) {
      ASSERT_TRUE(controllers::visit_law(law, [](auto) {})) << law;
      const fs::path log = fast_log(dir, robot, law, 4.0, "3");
      const auto r = run_process({replay(), "rerun", log.string(), "--json", "--expect-exact"});
      EXPECT_EQ(r.status, 0) << robot << " " << law << ": " << r.out << r.err;
      const json j = last_json(r);
      EXPECT_EQ(j["ticks"].get<int>(), 4000) << robot << " " << law;
      EXPECT_EQ(j["max_abs_torque_diff"].get<double>(), 0.0) << robot << " " << law;
      EXPECT_EQ(j["max_abs_controller_torque_diff"].get<double>(), 0.0) << robot << " " << law;
      EXPECT_EQ(j["controller"], law);
      EXPECT_TRUE(j["exact"].get<bool>());
    }
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Rerun, AnotherGainOrLawActsDifferentlyOnTheSameMeasurements) {
  const auto stiffer = run_process({replay(), "rerun", demo_log().string(), "--json", "--expect-exact", "--set",
                                    "controller.simple.stiffness=[3000, 3000]"});
  EXPECT_EQ(stiffer.status, 1) << "--expect-exact must fail when the torques differ: " << stiffer.err;
  const json j = last_json(stiffer);
  EXPECT_GT(j["max_abs_torque_diff"].get<double>(), 0.1);
  EXPECT_FALSE(j["exact"].get<bool>());
  EXPECT_EQ(j["first_different_tick"].get<int>(), 0);

  const auto other = run_process({replay(), "rerun", demo_log().string(), "--json", "--controller", "joint"});
  EXPECT_EQ(other.status, 0) << other.err;
  const json k = last_json(other);
  EXPECT_EQ(k["controller"], "joint");
  EXPECT_EQ(k["logged_controller"], "simple");
  EXPECT_GT(k["max_abs_controller_torque_diff"].get<double>(), 0.0);

  const auto bad = run_process({replay(), "rerun", demo_log().string(), "--controller", "no-such-law"});
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("unknown controller 'no-such-law'"), std::string::npos) << bad.err;
  const auto bad_set = run_process({replay(), "rerun", demo_log().string(), "--set", "controller.simple.stiffness"});
  EXPECT_EQ(bad_set.status, 2);
  EXPECT_NE(bad_set.err.find("KEY=VALUE"), std::string::npos) << bad_set.err;
  const auto bad_value = run_process({replay(), "rerun", demo_log().string(), "--set", "controller.simple.stiffness=[-5, 1]"});
  EXPECT_EQ(bad_value.status, 2) << bad_value.out;
  EXPECT_NE(bad_value.err.find("stiffness"), std::string::npos) << bad_value.err;
}

TEST(Rerun, NamesWhatALogLacks) {
  const fs::path dir = temp_dir("replay_lacks");
  // The same session without its BD_CONFIG (play republishes only BD_STATE into a file).
  const fs::path no_config = dir / "no_config.lcmlog";
  const auto p = run_process({replay(), "play", demo_log().string(), "--speed", "1e9", "--channels", "BD_STATE", "--to", "1",
                              "--lcm-url", "file://" + no_config.string() + "?mode=w"});
  ASSERT_EQ(p.status, 0) << p.err;
  const auto r = run_process({replay(), "rerun", no_config.string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("no BD_CONFIG"), std::string::npos) << r.err;
  // A log with the configuration but no state.
  const fs::path no_state = dir / "no_state.lcmlog";
  const auto q = run_process({replay(), "play", demo_log().string(), "--speed", "1e9", "--channels", "BD_CONFIG|BD_EVENT",
                              "--lcm-url", "file://" + no_state.string() + "?mode=w"});
  ASSERT_EQ(q.status, 0) << q.err;
  const auto s = run_process({replay(), "rerun", no_state.string()});
  EXPECT_EQ(s.status, 2);
  EXPECT_NE(s.err.find("no BD_STATE"), std::string::npos) << s.err;
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, InfoCountsChannelsRatesAndTheConfiguration) {
  const auto r = run_process({replay(), "info", demo_log().string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = last_json(r);
  EXPECT_NEAR(j["duration_s"].get<double>(), 60.0, 0.01);
  std::map<std::string, json> by_name;
  for (const auto& c : j["channels"]) by_name[c["channel"].get<std::string>()] = c;
  ASSERT_EQ(by_name.count("BD_STATE"), 1U);
  EXPECT_EQ(by_name["BD_STATE"]["count"].get<int>(), 60000);
  EXPECT_NEAR(by_name["BD_STATE"]["rate_hz"].get<double>(), 1000.0, 0.1);
  EXPECT_EQ(by_name["BD_STATE"]["type"], "backdrive_lcm.lcmt_robot_state");
  EXPECT_EQ(by_name["BD_CONFIG"]["count"].get<int>(), 1);
  EXPECT_EQ(by_name["BD_LOOP_STATS"]["count"].get<int>(), 60);
  EXPECT_EQ(j["configuration"]["robot"], "manus");
  EXPECT_EQ(j["configuration"]["controller"], "simple");
  EXPECT_EQ(j["configuration"]["files"], json::array({"manus.urdf"}));
  EXPECT_EQ(j["ended"], "completed");
  EXPECT_TRUE(j["damage"].empty());
  EXPECT_EQ(j["undecodable"].get<int>(), 0);
  // The same log read by the tests' own reader (lcm::LogFile): the counts agree.
  const DecodedLog d = read_log(demo_log());
  EXPECT_EQ(static_cast<int>(d.states.size()), 60000);
  const auto text = run_process({replay(), "info", demo_log().string()});
  EXPECT_EQ(text.status, 0);
  EXPECT_NE(text.out.find("BD_STATE"), std::string::npos);
  EXPECT_NE(text.out.find("robot manus (five_bar), controller simple"), std::string::npos) << text.out;
}

TEST(Replay, CsvHasOneRowPerMessageAndTheLoggedValues) {
  const fs::path dir = temp_dir("replay_csv");
  const fs::path csv = dir / "state.csv";
  const auto r = run_process({replay(), "csv", demo_log().string(), "--channel", "BD_STATE", "-o", csv.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> cols;
  {
    std::stringstream ss(header);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name << " is not a column";
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t c_tick = col("tick"), c_x1 = col("x[1]"), c_tau0 = col("tau_commanded[0]"),
                    c_raw = col("measurement.joint_position[1]"), c_rot = col("measurement.rotation_world_sensor[3]");
  const DecodedLog d = read_log(demo_log());
  std::string line;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    ASSERT_EQ(cells.size(), cols.size()) << "row " << rows;
    if (rows % 997 == 0) {
      const auto& m = d.states[rows];
      EXPECT_EQ(std::stoll(cells[c_tick]), m.tick);
      EXPECT_EQ(std::stod(cells[c_x1]), m.x[1]) << "17 significant digits give the logged double back";
      EXPECT_EQ(std::stod(cells[c_tau0]), m.tau_commanded[0]);
      EXPECT_EQ(std::stod(cells[c_raw]), m.measurement.joint_position[1]);
      EXPECT_EQ(std::stod(cells[c_rot]), m.measurement.rotation_world_sensor[3]);
    }
    ++rows;
  }
  EXPECT_EQ(rows, 60000U);
  const auto none = run_process({replay(), "csv", demo_log().string(), "--channel", "NO_SUCH"});
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("BD_STATE"), std::string::npos) << "names the channels the log has: " << none.err;
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, PlotDrawsAPngAndAnSvg) {
  const fs::path dir = temp_dir("replay_plot");
  for (const char* ext : {".png", ".svg"}) {
    const fs::path out = dir / (std::string("page") + ext);
    const auto r = run_process({replay(), "plot", demo_log().string(), "-o", out.string()});
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_TRUE(fs::exists(out));
    const std::string bytes = slurp(out);
    if (std::string(ext) == ".png") {
      EXPECT_EQ(bytes.substr(1, 3), "PNG");
      EXPECT_GT(bytes.size(), 30000U) << "six panels of curves";
    } else {
      EXPECT_NE(bytes.find("<svg"), std::string::npos);
      for (const char* title : {"hand path over the targets", "distance to the current target", "interaction force",
                                "commanded joint torque", "stiffness applied", "loop period"}) {
        EXPECT_NE(bytes.find(title), std::string::npos) << title;
      }
    }
  }
  const auto some = run_process({replay(), "plot", demo_log().string(), "-o", (dir / "two.svg").string(), "--signals", "path,force"});
  EXPECT_EQ(some.status, 0) << some.err;
  EXPECT_EQ(slurp(dir / "two.svg").find("commanded joint torque"), std::string::npos);
  const auto bad = run_process({replay(), "plot", demo_log().string(), "--signals", "path,colour"});
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("unknown figure 'colour'"), std::string::npos) << bad.err;
  const auto bad_ext = run_process({replay(), "plot", demo_log().string(), "-o", (dir / "x.jpg").string()});
  EXPECT_EQ(bad_ext.status, 2);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, SummaryTellsTheSessionInWords) {
  const auto r = run_process({replay(), "summary", demo_log().string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = last_json(r);
  // 60 s of the clock task (move 1.2 s + dwell 1.0 s: a move every 2.2 s) with a patient who follows.
  EXPECT_GE(j["moves"].get<int>(), 20);
  EXPECT_LE(j["moves"].get<int>(), 28);
  EXPECT_EQ(j["targets_reached"].get<int>(), j["moves"].get<int>());
  EXPECT_GT(j["mean_move_time_s"].get<double>(), 0.6);
  EXPECT_LT(j["mean_move_time_s"].get<double>(), 2.2);
  EXPECT_GT(j["peak_force_N"].get<double>(), 1.0);
  EXPECT_TRUE(j["faults"].empty());
  const auto text = run_process({replay(), "summary", demo_log().string()});
  EXPECT_NE(text.out.find("targets"), std::string::npos);
  EXPECT_NE(text.out.find("peak force"), std::string::npos);
}

TEST(Replay, PlayAndLcmLogplayerRepublishTheSameMessages) {
  const fs::path dir = temp_dir("replay_play");
  const fs::path a = dir / "logplayer.lcmlog";
  const fs::path b = dir / "replay.lcmlog";
  // LCM's file:// provider in write mode: whatever is published lands in a log, off any network.
  const auto lp = run_process({"/usr/bin/lcm-logplayer", "-s", "1000", "-l", "file://" + a.string() + "?mode=w",
                               demo_log().string()});
  ASSERT_EQ(lp.status, 0) << lp.err;
  const auto pl = run_process({replay(), "play", demo_log().string(), "--speed", "1000", "--lcm-url",
                               "file://" + b.string() + "?mode=w", "--json"});
  ASSERT_EQ(pl.status, 0) << pl.err;
  const json j = last_json(pl);
  const auto source = telemetry::read_events(demo_log());
  const auto by_logplayer = telemetry::read_events(a);
  const auto by_replay = telemetry::read_events(b);
  EXPECT_EQ(j["published"].get<std::size_t>(), source.size());
  EXPECT_EQ(by_logplayer.size(), source.size());
  ASSERT_EQ(by_replay.size(), by_logplayer.size());
  for (std::size_t i = 0; i < by_replay.size(); i += 101) {
    EXPECT_EQ(by_replay[i].channel, by_logplayer[i].channel);
    EXPECT_EQ(by_replay[i].data, by_logplayer[i].data);
  }
  // The original timing, scaled: 60 s at 1000x take at least 60 ms.
  EXPECT_GE(pl.wall_s, 0.06);
  // --from/--to/--channels select.
  const fs::path c = dir / "window.lcmlog";
  const auto win = run_process({replay(), "play", demo_log().string(), "--speed", "1e9", "--from", "10", "--to", "12",
                                "--channels", "BD_STATE", "--lcm-url", "file://" + c.string() + "?mode=w"});
  ASSERT_EQ(win.status, 0) << win.err;
  const auto w = telemetry::read_events(c);
  EXPECT_NEAR(static_cast<double>(w.size()), 2001.0, 1.0);
  for (const auto& e : w) EXPECT_EQ(e.channel, "BD_STATE");
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, ALogCutAtAnArbitraryByteReadsToItsLastWholeEvent) {
  const fs::path dir = temp_dir("replay_cut");
  const fs::path log = fast_log(dir, "vertical", "force-feedback", 5.0);
  const std::string bytes = slurp(log);
  const fs::path cut = dir / "cut.lcmlog";
  {
    std::ofstream out(cut, std::ios::binary);
    out << bytes.substr(0, bytes.size() * 2 / 3 + 13);  // a killed run: the last event is cut
  }
  const auto whole = telemetry::read_events(cut);
  const auto r = run_process({replay(), "info", cut.string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = last_json(r);
  EXPECT_EQ(j["events"].get<std::size_t>(), whole.size());
  ASSERT_EQ(j["damage"].size(), 1U);
  EXPECT_NE(j["damage"][0]["what"].get<std::string>().find("truncated"), std::string::npos);
  EXPECT_EQ(j["damage"][0]["offset"].get<std::int64_t>() + j["damage"][0]["bytes"].get<std::int64_t>(),
            static_cast<std::int64_t>(bytes.size() * 2 / 3 + 13));
  EXPECT_NE(r.err.find("warning"), std::string::npos) << "the cut is reported on stderr";
  EXPECT_TRUE(j["ended"].is_null()) << "no stop event in a killed run's log";
  // The ticks that are there re-run exactly, and the csv has them all.
  const auto rr = run_process({replay(), "rerun", cut.string(), "--json", "--expect-exact"});
  EXPECT_EQ(rr.status, 0) << rr.err;
  const auto csv = run_process({replay(), "csv", cut.string(), "--channel", "BD_STATE"});
  EXPECT_EQ(csv.status, 0);
  const long rows = std::count(csv.out.begin(), csv.out.end(), '\n') - 1;
  EXPECT_EQ(rows, last_json(rr)["ticks"].get<long>());
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, HelpEverywhereAndExit2OnAMissingOrNonLcmFile) {
  const auto top = run_process({replay(), "--help"});
  EXPECT_EQ(top.status, 0);
  for (const char* sub : {"info", "play", "csv", "plot", "summary", "rerun"}) {
    EXPECT_NE(top.out.find(sub), std::string::npos) << sub;
    const auto h = run_process({replay(), sub, "--help"});
    EXPECT_EQ(h.status, 0) << sub;
    EXPECT_NE(h.out.find("LOG"), std::string::npos) << sub;
  }
  EXPECT_EQ(run_process({replay()}).status, 2) << "a subcommand is required";
  const fs::path dir = temp_dir("replay_bad");
  const fs::path text = dir / "robot.yaml";
  {
    std::ofstream out(text);
    out << "robot: {name: x}\n";
  }
  for (const char* sub : {"info", "play", "csv", "plot", "summary", "rerun"}) {
    std::vector<std::string> args{replay(), sub, (dir / "missing.lcmlog").string()};
    if (std::string(sub) == "csv") args.insert(args.end(), {"--channel", "BD_STATE"});
    const auto m = run_process(args);
    EXPECT_EQ(m.status, 2) << sub;
    EXPECT_NE(m.err.find("missing.lcmlog: does not exist"), std::string::npos) << sub << ": " << m.err;
    args[2] = text.string();
    const auto n = run_process(args);
    EXPECT_EQ(n.status, 2) << sub;
    EXPECT_NE(n.err.find("is not an LCM log"), std::string::npos) << sub << ": " << n.err;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST(Replay, ThePythonExampleOfTheDocsReadsTheLog) {
  // docs/telemetry.md: lcm-gen --python from the project's .lcm files, and docs/examples/read_log.py.
  const fs::path dir = temp_dir("replay_python");
  std::vector<std::string> gen{"/usr/bin/lcm-gen", "--python", "--ppath", dir.string()};
  for (const auto& e : fs::directory_iterator(source_path("telemetry/lcmtypes"))) gen.push_back(e.path().string());
  const auto g = run_process(gen);
  ASSERT_EQ(g.status, 0) << g.err;
  const fs::path log = fast_log(dir, "manus", "simple", 3.0);
  const auto py = run_process({"/usr/bin/env", "PYTHONPATH=" + dir.string(), "/usr/bin/python3",
                               source_path("docs/examples/read_log.py"), log.string()});
  ASSERT_EQ(py.status, 0) << py.err;
  const json j = last_json(py);
  const DecodedLog d = read_log(log);
  ASSERT_EQ(j["states"].get<std::size_t>(), d.states.size());
  EXPECT_EQ(j["last_tick"].get<std::int64_t>(), d.states.back().tick);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(j["last_tau_commanded"][static_cast<std::size_t>(i)].get<double>(), d.states.back().tau_commanded[static_cast<std::size_t>(i)]);
    EXPECT_EQ(j["last_raw_joint_position"][static_cast<std::size_t>(i)].get<double>(),
              d.states.back().measurement.joint_position[static_cast<std::size_t>(i)]);
  }
  double mean_y = 0.0;
  for (const auto& m : d.states) mean_y += m.x[1];
  EXPECT_NEAR(j["mean_x"][1].get<double>(), mean_y / static_cast<double>(d.states.size()), 1e-12);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace backdrive::test
