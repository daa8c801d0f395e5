// backdrive-sysid LOG --model vertical|manus|motus: the plant's dynamics from a logged run.
//
//   backdrive-sysid LOG --model MODEL [--json] [--yaml-out FILE] [--config ROBOT.yaml]
//                   [--free-handle] [--cutoff HZ] [--prefilter HZ] [--min-speed V]
//                   [--huber S] [--decimation N] [--channel-prefix P]
//
// Reads the log's BD_STATE messages (backdrive::telemetry::LogReader) and takes
// from each tick's raw measurement what the device measured: the encoder
// positions, the motor torque and the F/T reading (rotated to the world frame
// with the measurement's own R_ws). The robot file gives the model's structure
// only (the screw's lead, the five-bar's geometry); nothing is read from the
// log's BD_CONFIG, so the simulated plant's parameters stay unknown to the fit.
// The fit is identification/include/backdrive/identification/dynamics_fit.hpp;
// docs/identification.md has the models, the parameter names and the results.
// Exit status: 0 fitted, 1 the fit failed, 2 bad input (a missing or non-LCM
// file, a log of another robot, a bad option).

#include "sysid.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/identification/dynamics_fit.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/telemetry/lcm_messages.hpp"
#include "backdrive/telemetry/log_reader.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace sysid = backdrive::identification;
using json = nlohmann::ordered_json;

struct Cli {
  std::string log;
  std::string model;
  bool json = false;
  std::string yaml_out;
  std::string config;
  std::string channel_prefix;
  sysid::DynamicsFitOptions fit;
};

/// What reading the log found besides the samples.
struct LogInfo {
  std::size_t messages = 0;      // BD_STATE messages
  std::size_t undecodable = 0;   // BD_STATE events that are not a whole lcmt_robot_state
  std::size_t bad_reads = 0;     // ticks whose read failed (not used)
  std::size_t repeated = 0;      // ticks that repeat the previous sample's device time (not used)
  std::size_t segments = 0;
  std::size_t damage = 0;        // damaged stretches of the file (LogReader)
  bool has_force = true;
};

/// The BD_STATE samples of `log` as the fit's input. Gaps (a failed read, a
/// repeated or skipped device time, an undecodable event) start a new segment.
template <int D, int T>
sysid::RunSamples<D, T> read_run(const fs::path& log, const std::string& channel, const std::string& model,
                                 LogInfo& info) {
  std::vector<backdrive::telemetry::LogDamage> damage;
  const auto events = backdrive::telemetry::read_events(log, channel, &damage);
  info.damage = damage.size();
  sysid::RunSamples<D, T> run;
  std::vector<std::int64_t> time_ns;
  bool gap = true;
  backdrive_lcm::lcmt_robot_state s;
  for (const auto& e : events) {
    if (!backdrive::telemetry::decode_message(e.data, s)) {
      ++info.undecodable;
      gap = true;
      continue;
    }
    ++info.messages;
    const auto& m = s.measurement;
    if (m.num_joints != D || m.num_task != T) {
      throw backdrive::ConfigError(log.string(), channel,
                                   "has " + std::to_string(m.num_joints) + " joints and " + std::to_string(m.num_task) +
                                       " task axes; the " + model + " model has " + std::to_string(D) + " and " +
                                       std::to_string(T) + " (--model)");
    }
    if (m.read_status != 0) {
      ++info.bad_reads;
      gap = true;
      continue;
    }
    if (!time_ns.empty() && m.device_time_ns <= time_ns.back()) {
      ++info.repeated;
      gap = true;
      continue;
    }
    backdrive::Vector<D> q, tau;
    backdrive::Vector<T> f_sensor;
    for (int j = 0; j < D; ++j) {
      q[j] = m.joint_position[static_cast<std::size_t>(j)];
      tau[j] = m.motor_torque[static_cast<std::size_t>(j)];
    }
    for (int a = 0; a < T; ++a) f_sensor[a] = m.has_force ? m.force_sensor[static_cast<std::size_t>(a)] : 0.0;
    if (!m.has_force) info.has_force = false;
    backdrive::Matrix<T> r_ws = backdrive::Matrix<T>::Identity();
    if (m.num_rotation == T * T) {
      for (int r = 0; r < T; ++r) {
        for (int c = 0; c < T; ++c) r_ws(r, c) = m.rotation_world_sensor[static_cast<std::size_t>(r * T + c)];
      }
    }
    if (!q.allFinite() || !tau.allFinite() || !f_sensor.allFinite()) {
      gap = true;
      continue;
    }
    if (gap) run.segment_starts.push_back(run.size());
    gap = false;
    run.joint_position.push_back(q);
    run.motor_torque.push_back(tau);
    run.force_world.push_back(r_ws * f_sensor);
    time_ns.push_back(m.device_time_ns);
  }
  if (run.size() < 2) {
    throw backdrive::ConfigError(log.string(), channel, "has " + std::to_string(run.size()) +
                                                            " usable samples (a log of backdrive-run --log?)");
  }
  // The sample period: the median step of the device's clock; a step that is not one period is a gap.
  std::vector<std::int64_t> steps;
  for (std::size_t i = 1; i < time_ns.size(); ++i) steps.push_back(time_ns[i] - time_ns[i - 1]);
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const std::int64_t period_ns = steps[steps.size() / 2];
  run.period_s = static_cast<double>(period_ns) * 1e-9;
  for (std::size_t i = 1; i < time_ns.size(); ++i) {
    const std::int64_t step = time_ns[i] - time_ns[i - 1];
    if (std::llabs(step - period_ns) * 4 > period_ns) run.segment_starts.push_back(i);
  }
  std::sort(run.segment_starts.begin(), run.segment_starts.end());
  run.segment_starts.erase(std::unique(run.segment_starts.begin(), run.segment_starts.end()), run.segment_starts.end());
  info.segments = run.segment_starts.size();
  return run;
}

std::string number(double v, int digits = 6) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

const sysid::FitParameter& param(const sysid::DynamicsFit& f, const std::string& name) {
  const auto* p = f.find(name);
  if (p == nullptr) throw std::logic_error("no parameter " + name);
  return *p;
}

std::string with_std(const sysid::DynamicsFit& f, const std::string& name) {
  const auto& p = param(f, name);
  return number(p.value) + (p.fixed ? " (fixed)" : " ± " + number(p.std, 2)) + " " + p.unit;
}

/// The robot-file fragment for the identified values, in that file's units.
std::string yaml_fragment(const sysid::DynamicsFit& f, const std::string& log, const std::string& structure_file,
                          const backdrive::robots::ScrewModule& m) {
  const double r = m.ratio();
  const double g = param(f, "gravity_N").value;
  const double mass = g / m.gravity_accel;
  const double rotor = (param(f, "inertia_kg").value - mass) * r * r;
  std::ostringstream y;
  y << "# Identified by backdrive-sysid " << log << " --model vertical (structure: " << structure_file << ").\n"
    << "# At the nut: inertia " << with_std(f, "inertia_kg") << ", gravity load " << with_std(f, "gravity_N")
    << ", F/T bias " << with_std(f, "ft_bias_N") << ".\n"
    << "# The URDF holds the inertias: the carriage mass that weighs gravity_N is " << number(mass, 5)
    << " kg (<mass> of the nut's link),\n"
    << "# and the rotor inertia about the motor axis that makes up inertia_kg is " << number(rotor, 5)
    << " kg·m² (<inertia izz> of the rotor).\n"
    << "robot:\n"
    << "  friction:                # at the nut\n"
    << "    coulomb: " << number(param(f, "coulomb_N").value, 5) << "          # N (± "
    << number(param(f, "coulomb_N").std, 2) << ")\n"
    << "    viscous: " << number(param(f, "viscous_N_s_per_m").value, 5) << "          # N·s/m (± "
    << number(param(f, "viscous_N_s_per_m").std, 2) << ")\n";
  return y.str();
}

std::string yaml_fragment(const sysid::DynamicsFit& f, const std::string& log, const std::string& structure_file,
                          const backdrive::robots::CartesianBelt& m) {
  // The motor inertia that, with the URDF's translating masses and the pulleys, gives the identified masses.
  const double r2 = m.pulley_radius * m.pulley_radius;
  const double ix = (param(f, "inertia_x_kg").value - m.translating_mass[0]) * r2;
  const double iy = (param(f, "inertia_y_kg").value - m.translating_mass[1]) * r2;
  const double pulleys_x = m.shaft_inertia[0], pulleys_y = m.shaft_inertia[1];  // I_m + n I_p of the file
  std::ostringstream y;
  y << "# Identified by backdrive-sysid " << log << " --model motus (structure: " << structure_file << ").\n"
    << "# Effective masses (004 eq. (6)): x " << with_std(f, "inertia_x_kg") << ", y " << with_std(f, "inertia_y_kg")
    << "; F/T bias x " << with_std(f, "ft_bias_x_N") << ", y " << with_std(f, "ft_bias_y_N") << ".\n"
    << "# The shaft inertia (I_m + n·I_p) that gives them with the URDF's translating masses is [" << number(ix, 5)
    << ", " << number(iy, 5) << "] kg·m²\n"
    << "# (the file now gives [" << number(pulleys_x, 5) << ", " << number(pulleys_y, 5)
    << "]): set robot.cartesian_belt.motor_inertia to it minus n·pulley_inertia.\n"
    << "robot:\n"
    << "  friction:\n"
    << "    coulomb: [" << number(param(f, "coulomb_x_N").value, 5) << ", " << number(param(f, "coulomb_y_N").value, 5)
    << "]      # N (± " << number(param(f, "coulomb_x_N").std, 2) << ", " << number(param(f, "coulomb_y_N").std, 2)
    << ")\n"
    << "    viscous: [" << number(param(f, "viscous_x_N_s_per_m").value, 5) << ", "
    << number(param(f, "viscous_y_N_s_per_m").value, 5) << "]      # N·s/m (± "
    << number(param(f, "viscous_x_N_s_per_m").std, 2) << ", " << number(param(f, "viscous_y_N_s_per_m").std, 2)
    << ")\n";
  return y.str();
}

std::string yaml_fragment(const sysid::DynamicsFit& f, const std::string& log, const std::string& structure_file,
                          const backdrive::robots::FiveBar& m) {
  const auto k = backdrive::robots::five_bar_detail::parallelogram_inertia(m);
  const double l1 = m.proximal_length[0], l2 = m.handle.norm();
  std::ostringstream y;
  y << "# Identified by backdrive-sysid " << log << " --model manus (structure: " << structure_file << ").\n"
    << "# Base inertial parameters: b11 " << with_std(f, "inertia_11_kg_m2") << ", b22 "
    << with_std(f, "inertia_22_kg_m2") << ",\n"
    << "#   b12 = A cos(q2 - q1) + S sin(q2 - q1): A " << with_std(f, "inertia_12_cos_kg_m2") << ", S "
    << with_std(f, "inertia_12_sin_kg_m2") << ".\n"
    << "# The files give b11 " << number(k.b11, 5) << ", b22 " << number(k.b22, 5) << ", A " << number(k.big_a, 5)
    << ", S " << number(k.big_s, 5) << " kg·m².\n"
    << "# With the endpoint-mass model of the URDF (docs/identification.md): handle mass |A|/(l1 l2) = "
    << number(std::abs(param(f, "inertia_12_cos_kg_m2").value) / (l1 * l2), 5) << " kg; the upper arm's izz and the crank's\n"
    << "# izz then make up b11 and b22 (minus that mass times l1² and l2²; robot.actuators.rotor_inertia adds to them).\n"
    << "# F/T bias: x " << with_std(f, "ft_bias_x_N") << ", y " << with_std(f, "ft_bias_y_N") << ".\n"
    << "robot:\n"
    << "  friction:                   # per motor\n"
    << "    coulomb: [" << number(param(f, "coulomb_1_N_m").value, 5) << ", "
    << number(param(f, "coulomb_2_N_m").value, 5) << "]      # N·m (± " << number(param(f, "coulomb_1_N_m").std, 2)
    << ", " << number(param(f, "coulomb_2_N_m").std, 2) << ")\n"
    << "    viscous: [" << number(param(f, "viscous_1_N_m_s_per_rad").value, 5) << ", "
    << number(param(f, "viscous_2_N_m_s_per_rad").value, 5) << "]      # N·m·s/rad (± "
    << number(param(f, "viscous_1_N_m_s_per_rad").std, 2) << ", "
    << number(param(f, "viscous_2_N_m_s_per_rad").std, 2) << ")\n";
  return y.str();
}

json fit_json(const sysid::DynamicsFit& f, const Cli& cli, const std::string& structure_file, const LogInfo& info,
              double read_time_s, double total_time_s) {
  json j;
  j["model"] = f.model;
  j["log"] = cli.log;
  j["structure"] = structure_file;
  json params = json::object();
  for (const auto& p : f.parameters) {
    json e;
    e["value"] = p.value;
    e["std"] = std::isfinite(p.std) ? json(p.std) : json(nullptr);
    e["unit"] = p.unit;
    if (p.fixed) e["fixed"] = true;
    if (p.quantization_correction != 0.0) e["quantization_correction"] = p.quantization_correction;
    if (!p.note.empty()) e["note"] = p.note;
    params[p.name] = e;
  }
  j["parameters"] = params;
  j["residual_rms"] = f.residual_rms;
  j["residual_unit"] = f.residual_unit;
  j["residual_rms_per_joint"] = f.residual_rms_joint;
  j["samples_used"] = f.samples_used;
  j["samples_total"] = f.samples_total;
  j["residuals"] = f.residuals;
  j["fit_time_s"] = total_time_s;
  j["read_time_s"] = read_time_s;
  j["solve_time_s"] = f.fit_time_s;
  j["converged"] = f.converged;
  j["iterations"] = f.iterations;
  j["covariance_ok"] = f.covariance_ok;
  j["std_widening"] = f.std_widening;
  j["newey_west_lag"] = f.newey_west_lag;
  j["robust_sigma"] = f.robust_sigma;
  j["encoder_quantum"] = f.encoder_quantum;
  j["options"] = {{"cutoff_hz", f.cutoff_hz},     {"prefilter_hz", f.prefilter_hz}, {"min_speed", f.min_speed},
                  {"speed_unit", f.speed_unit},   {"decimation", f.decimation},     {"huber_scale", f.huber_scale},
                  {"free_handle", cli.fit.free_handle}};
  j["log_info"] = {{"messages", info.messages}, {"undecodable", info.undecodable}, {"bad_reads", info.bad_reads},
                   {"repeated", info.repeated}, {"segments", info.segments},       {"damage", info.damage}};
  j["report"] = f.report;
  return j;
}

void print_text(const sysid::DynamicsFit& f, const Cli& cli, const std::string& structure_file, const LogInfo& info,
                double total_time_s) {
  std::cout << "backdrive-sysid: " << cli.log << ", model " << f.model << " (structure from " << structure_file
            << ")\n";
  std::cout << "  " << f.samples_total << " samples in " << info.segments << " segment(s); " << f.samples_used
            << " used after decimation by " << f.decimation << " and |qd| >= " << f.min_speed << " " << f.speed_unit
            << " (" << f.residuals << " residuals)\n";
  std::cout << "  filters: pre-filter " << f.prefilter_hz << " Hz, regression low-pass " << f.cutoff_hz
            << " Hz (zero-phase); Huber at " << f.huber_scale << " robust sigma\n\n";
  for (const auto& p : f.parameters) {
    std::printf("  %-26s %14.6g", p.name.c_str(), p.value);
    if (p.fixed) {
      std::printf("   (fixed)        ");
    } else {
      std::printf(" ± %-12.3g  ", p.std);
    }
    std::printf("%-10s %s\n", p.unit.c_str(), p.note.c_str());
  }
  std::cout << "\n  residual rms " << f.residual_rms << " " << f.residual_unit << "; " << f.report << "\n";
  std::cout << "  time " << total_time_s << " s (reading the log and fitting)\n";
}

template <class Model, int D, int T>
int identify(const Cli& cli, const Model& structure, const std::string& structure_file) {
  const auto t0 = std::chrono::steady_clock::now();
  LogInfo info;
  const auto run = read_run<D, T>(cli.log, cli.channel_prefix + "BD_STATE", cli.model, info);
  const double read_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!info.has_force && !cli.fit.free_handle) {
    std::cerr << "backdrive-sysid: warning: the log has no F/T reading; the force is taken as zero\n";
  }
  const sysid::DynamicsFit f = sysid::fit_dynamics(structure, run, cli.fit);
  const double total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!cli.yaml_out.empty()) {
    std::ofstream out(cli.yaml_out);
    if (!out) throw backdrive::ConfigError(cli.yaml_out, "--yaml-out", "cannot open the file for writing");
    out << yaml_fragment(f, cli.log, structure_file, structure);
  }
  if (cli.json) {
    std::cout << fit_json(f, cli, structure_file, info, read_time_s, total_time_s).dump() << std::endl;
  } else {
    print_text(f, cli, structure_file, info, total_time_s);
  }
  if (!f.converged) {
    std::cerr << "backdrive-sysid: Ceres did not converge: " << f.report << '\n';
    return 1;
  }
  return 0;
}

}  // namespace

int from_log_main(int argc, char** argv) {
  CLI::App app{
      "backdrive-sysid: identification with Ceres.\n"
      "  backdrive-sysid LOG --model vertical|manus|motus [options]\n"
      "      the plant's inertia, friction, gravity load, F/T bias, torque scale and delays from a log of\n"
      "      backdrive-run (best: --task excite), by the measured encoder, motor torque and F/T signals only\n"
      "  backdrive-sysid manus-tables [options]   (see backdrive-sysid manus-tables --help)\n"
      "      the MIT-MANUS inertias from Tables I and III of paper 004\n"
      "docs/identification.md"};
  Cli cli;
  app.add_option("log", cli.log, "LCM log of a run (backdrive-run --log FILE)")->required();
  app.add_option("--model", cli.model, "model structure: vertical (the screw module, at the nut), motus, manus")
      ->required()
      ->check(CLI::IsMember({"vertical", "manus", "motus"}));
  app.add_flag("--json", cli.json, "print one JSON object (the last line of stdout)");
  app.add_option("--yaml-out", cli.yaml_out, "write a robot-file fragment (robot.friction and the inertias) to FILE");
  app.add_option("--config", cli.config,
                 "robot yaml that gives the model's structure (lead, geometry; default: robots/MODEL.yaml)");
  app.add_flag("--free-handle", cli.fit.free_handle,
               "nothing touched the handle during the log: the F/T bias is its mean reading, the torque scale "
               "and the F/T delay are fixed");
  app.add_option("--cutoff", cli.fit.cutoff_hz, "zero-phase low-pass of both sides of the regression [Hz]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--prefilter", cli.fit.prefilter_hz, "zero-phase pre-filter of the raw signals [Hz]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--min-speed", cli.fit.min_speed,
                 "samples slower than this are not used [m/s, rad/s for manus; default 0.05 m/s, 0.15 rad/s]: "
                 "about 3 x the Stribeck velocity")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--huber", cli.fit.huber_scale, "Huber loss threshold in robust sigma")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--decimation", cli.fit.decimation, "keep every N-th sample (default: about 4 x the cutoff)")
      ->check(CLI::PositiveNumber);
  app.add_option("--channel-prefix", cli.channel_prefix, "prefix of the BD_STATE channel (backdrive-run --channel-prefix)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : backdrive::kExitBadInput;
  }

  {  // errors: main.cpp
    if (!(cli.fit.prefilter_hz >= cli.fit.cutoff_hz)) {
      throw backdrive::ConfigError("(command line)", "--prefilter", "must be at least --cutoff");
    }
    const fs::path yaml = !cli.config.empty()
                              ? fs::path(cli.config)
                              : backdrive::robots::find_robot_yaml(
                                    cli.model, {fs::path(BACKDRIVE_SOURCE_DIR) / "robots",
                                                fs::path(BACKDRIVE_INSTALL_ROBOTS_DIR)});
    if (cli.model == "vertical") {
      return identify<backdrive::robots::ScrewModule, 1, 1>(cli, backdrive::robots::load_screw_module(yaml),
                                                            yaml.string());
    }
    if (cli.model == "motus") {
      return identify<backdrive::robots::CartesianBelt, 2, 2>(cli, backdrive::robots::load_cartesian_belt(yaml),
                                                              yaml.string());
    }
    const auto five_bar = backdrive::robots::load_five_bar(yaml);
    if (five_bar.loop != backdrive::robots::FiveBarLoop::kParallelogram) {
      throw backdrive::ConfigError(yaml.string(), "robot.five_bar.loop", "the manus model needs the parallelogram");
    }
    return identify<backdrive::robots::FiveBar, 2, 2>(cli, five_bar, yaml.string());
  }
}
