// backdrive-sysid manus-tables: the MIT-MANUS inertias from paper 004's tables.
//
//   backdrive-sysid manus-tables [--json] [--write-yaml FILE] [--variant endpoint-mass|distal-mass]
//                                [--start I1,I2,m_e,r_c[,m_d]] [--torque-bound N·m]
//
// manus-tables identifies the MIT-MANUS inertial parameters (motor-axis
// inertias, endpoint mass), the clock centre's distance from the motor axis and
// which target is P2 from Tables I and III of paper 004 with Ceres; see
// include/backdrive/identification/manus_tables.hpp and docs/identification.md.

#include "sysid.hpp"

#include "backdrive/identification/manus_tables.hpp"
#include "backdrive/config/error.hpp"
#include "backdrive/robots/load.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace {

namespace ba = backdrive::analysis;
namespace sysid = backdrive::identification;

constexpr std::array<const char*, 4> kQuantity{"k(Lambda_v)", "|Lambda_v| [kg]", "k(E_v)", "|E_v| [s^2/m]"};
constexpr std::array<const char*, 4> kKey{"lambda_cond", "lambda_norm", "e_cond", "e_norm"};

std::string fmt(double v, int prec) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

void print_fit(const sysid::SideFit& f, sysid::Variant v, std::ostream& os) {
  os << "P2 " << (f.side == sysid::P2Side::kNear ? "nearer to" : "farther from") << " the motor axis: "
     << (f.ok ? "" : "(no usable solution) ") << f.report << "\n";
  os << "  I1 = " << fmt(f.params.i1, 4) << " kg m^2, I2 = " << fmt(f.params.i2, 4) << " kg m^2, m_e = "
     << fmt(f.params.m_e, 4) << " kg";
  if (v == sysid::Variant::kDistalMass) os << ", m_d = " << fmt(f.params.m_d, 4) << " kg";
  os << ", r_c = " << fmt(f.params.r_c, 4) << " m";
  if (!f.at_bounds.empty()) {
    os << "  (at a bound:";
    for (const auto& n : f.at_bounds) os << ' ' << n;
    os << ')';
  }
  os << "\n  max |relative error| over the 36 entries: " << fmt(100.0 * f.max_rel_error, 2) << " %\n";
}

void print_table(const sysid::SideFit& f, const std::array<double, 36>& table, std::ostream& os) {
  os << "                     ";
  for (int k = 0; k < 9; ++k) os << "      P" << k + 1;
  os << '\n';
  for (int q = 0; q < 4; ++q) {
    const int prec = q == 3 ? 4 : 3;
    os << "  " << kQuantity[static_cast<std::size_t>(q)] << " 004";
    for (std::size_t s = std::string(kQuantity[static_cast<std::size_t>(q)]).size(); s < 15; ++s) os << ' ';
    for (int k = 0; k < 9; ++k) {
      std::string c = fmt(table[static_cast<std::size_t>(9 * q + k)], prec);
      os << std::string(8 - std::min<std::size_t>(8, c.size()), ' ') << c;
    }
    os << "\n  " << kQuantity[static_cast<std::size_t>(q)] << " fit";
    for (std::size_t s = std::string(kQuantity[static_cast<std::size_t>(q)]).size(); s < 15; ++s) os << ' ';
    for (int k = 0; k < 9; ++k) {
      std::string c = fmt(f.predicted[static_cast<std::size_t>(9 * q + k)], prec);
      os << std::string(8 - std::min<std::size_t>(8, c.size()), ' ') << c;
    }
    os << "\n  error %            ";
    for (int k = 0; k < 9; ++k) {
      std::string c = fmt(100.0 * f.rel_error[static_cast<std::size_t>(9 * q + k)], 2);
      os << std::string(8 - std::min<std::size_t>(8, c.size()), ' ') << c;
    }
    os << '\n';
  }
}

nlohmann::json fit_json(const sysid::SideFit& f, sysid::Variant v, const ba::ClockSpec& clock) {
  nlohmann::json j;
  j["p2"] = sysid::to_string(f.side);
  j["ok"] = f.ok;
  j["converged"] = f.converged;
  j["iterations"] = f.iterations;
  j["cost"] = f.cost;
  j["max_rel_error"] = f.max_rel_error;
  j["I1"] = f.params.i1;
  j["I2"] = f.params.i2;
  j["m_e"] = f.params.m_e;
  if (v == sysid::Variant::kDistalMass) j["m_d"] = f.params.m_d;
  j["r_c"] = f.params.r_c;
  j["at_bounds"] = f.at_bounds;
  const auto pts = ba::clock_points(clock);
  nlohmann::json points = nlohmann::json::array();
  for (int k = 0; k < 9; ++k) {
    nlohmann::json p;
    p["name"] = ba::clock_point_name(k);
    p["x"] = pts[static_cast<std::size_t>(k)].x();
    p["y"] = pts[static_cast<std::size_t>(k)].y();
    for (int q = 0; q < 4; ++q) {
      p[kKey[static_cast<std::size_t>(q)]] = f.predicted[static_cast<std::size_t>(9 * q + k)];
      p[std::string(kKey[static_cast<std::size_t>(q)]) + "_rel_error"] = f.rel_error[static_cast<std::size_t>(9 * q + k)];
    }
    points.push_back(p);
  }
  j["points"] = points;
  return j;
}

void write_yaml(const std::string& file, const sysid::IdentificationResult& r, const sysid::IdentificationOptions& opt,
                const backdrive::robots::FiveBar& geometry) {
  const auto& f = r.chosen();
  const auto clock = sysid::manus_clock(f.params.r_c, f.side, opt.radius);
  YAML::Emitter y;
  y.SetDoublePrecision(6);
  y << YAML::Comment("MIT-MANUS inertial parameters identified by `backdrive-sysid manus-tables` from Tables I and III "
                     "of paper 004 (see docs/identification.md)");
  y << YAML::BeginMap;
  y << YAML::Key << "identification" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "source" << YAML::Value << "004 Tables I and III (36 entries), torque bound " + fmt(opt.tau_bound, 1) + " N m";
  y << YAML::Key << "model" << YAML::Value << sysid::to_string(r.variant);
  y << YAML::Key << "link_lengths" << YAML::Value << YAML::Flow << YAML::BeginSeq
    << geometry.proximal_length[0] << geometry.handle.norm() << YAML::EndSeq;
  y << YAML::Key << "motor_axis_inertia" << YAML::Value << YAML::Flow << YAML::BeginSeq << f.params.i1
    << f.params.i2 << YAML::EndSeq << YAML::Comment("kg m^2, I1 I2 (rotor_inertia)");
  y << YAML::Key << "endpoint_mass" << YAML::Value << f.params.m_e << YAML::Comment("kg, at the handle");
  if (r.variant == sysid::Variant::kDistalMass) {
    y << YAML::Key << "forearm_mid_mass" << YAML::Value << f.params.m_d << YAML::Comment("kg, at the forearm's middle");
  }
  y << YAML::Key << "clock_centre_distance" << YAML::Value << f.params.r_c << YAML::Comment("m from the motor axis");
  y << YAML::Key << "p2" << YAML::Value << sysid::to_string(f.side);
  y << YAML::Key << "max_relative_error" << YAML::Value << f.max_rel_error;
  y << YAML::EndMap;
  y << YAML::Key << "task" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "clock" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "centre" << YAML::Value << YAML::Flow << YAML::BeginSeq << clock.centre.x() << clock.centre.y()
    << YAML::EndSeq;
  y << YAML::Key << "radius" << YAML::Value << clock.radius;
  y << YAML::Key << "targets" << YAML::Value << clock.targets;
  y << YAML::Key << "p2_direction_deg" << YAML::Value << clock.p2_direction * 180.0 / std::numbers::pi;
  y << YAML::Key << "order" << YAML::Value << "clockwise";
  y << YAML::EndMap;
  y << YAML::EndMap;
  y << YAML::Key << "analysis" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "torque_bound" << YAML::Value << YAML::Flow << YAML::BeginSeq << opt.tau_bound << opt.tau_bound
    << YAML::EndSeq;
  y << YAML::EndMap;
  y << YAML::EndMap;
  std::ofstream out(file);
  if (!out) throw backdrive::ConfigError(file, "--write-yaml", "cannot open the file for writing");
  out << y.c_str() << '\n';
}

}  // namespace

int manus_tables_main(int argc, char** argv) {
  CLI::App app{"backdrive-sysid: identification of robot parameters with Ceres"};
  app.require_subcommand(1);

  auto* manus = app.add_subcommand(
      "manus-tables",
      "Identify MIT-MANUS motor-axis inertias, endpoint mass, clock centre and P2 from 004 Tables I and III");
  bool json = false;
  std::string yaml_file;
  std::string variant = "endpoint-mass";
  std::vector<double> start;
  double tau_bound = ba::kManusTorqueBound004;
  std::string robot = "manus";
  std::string config;
  bool builtin = false;
  manus->add_option("--robot", robot, "robot whose five-bar geometry is used (robots/NAME.yaml)");
  manus->add_option("--config", config, "robot yaml file to take the five-bar geometry from instead of --robot");
  manus->add_flag("--builtin-geometry", builtin,
                  "use the built-in parallelogram geometry (l1 = 0.4064 m, l2 = 0.51435 m) instead of a robot file");
  manus->add_flag("--json", json, "print the result as one JSON line (the last line of stdout)");
  manus->add_option("--write-yaml", yaml_file, "write the identified parameters and the task.clock and analysis sections to FILE");
  manus->add_option("--variant", variant, "model: endpoint-mass (default) or distal-mass")
      ->check(CLI::IsMember({"endpoint-mass", "distal-mass"}));
  manus->add_option("--start", start, "start point I1,I2,m_e,r_c[,m_d] (kg m^2, kg, m)")->delimiter(',');
  manus->add_option("--torque-bound", tau_bound, "torque bound tau_bound of 004 eq. (12) [N m]")
      ->check(CLI::PositiveNumber);

  CLI11_PARSE(app, argc, argv);

  {  // errors: main.cpp
    sysid::IdentificationOptions opt;
    opt.variant = variant == "distal-mass" ? sysid::Variant::kDistalMass : sysid::Variant::kEndpointMass;
    opt.tau_bound = tau_bound;
    if (!start.empty()) {
      const auto n = static_cast<std::size_t>(sysid::parameter_count(opt.variant));
      if (start.size() != n && start.size() != 4) {
        throw backdrive::ConfigError("(command line)", "--start", "expected " + std::to_string(n) + " comma-separated values");
      }
      opt.start.i1 = start[0];
      opt.start.i2 = start[1];
      opt.start.m_e = start[2];
      opt.start.r_c = start[3];
      if (start.size() > 4) opt.start.m_d = start[4];
    }
    std::string geometry_source = "built-in parallelogram";
    backdrive::robots::FiveBar geometry = sysid::manus_geometry();
    if (!builtin) {
      const std::filesystem::path yaml =
          !config.empty() ? std::filesystem::path(config)
                          : backdrive::robots::find_robot_yaml(
                                robot, {std::filesystem::path(BACKDRIVE_SOURCE_DIR) / "robots",
                                        std::filesystem::path(BACKDRIVE_INSTALL_ROBOTS_DIR)});
      geometry = backdrive::robots::load_five_bar(yaml);
      if (geometry.loop != backdrive::robots::FiveBarLoop::kParallelogram ||
          (geometry.base[0] - geometry.base[1]).norm() > 1e-12 || geometry.base[0].norm() > 1e-12) {
        throw backdrive::ConfigError(yaml.string(), "robot.five_bar.loop",
                                     "manus-tables needs the coaxial parallelogram five-bar with the motor axis at the origin");
      }
      geometry_source = yaml.string();
    }
    const auto result = sysid::identify_manus(geometry, opt);
    const auto table = sysid::flatten(opt.tables);
    const auto& best = result.chosen();

    if (!json) {
      std::cout << "MIT-MANUS identification from 004 Tables I and III (model: " << sysid::to_string(result.variant)
                << ", parallelogram l1 = " << geometry.proximal_length[0] << " m, l2 = " << geometry.handle.norm()
                << " m from " << geometry_source << ", torque bound " << opt.tau_bound << " N m)\n";
      std::cout << "Convention: motor axis at the origin, P1 = (0, r_c), P2 on the y axis, P3..P9 clockwise.\n\n";
      for (const auto& f : result.fits) print_fit(f, result.variant, std::cout);
      std::cout << "\nKept: P2 " << (best.side == sysid::P2Side::kNear ? "nearer to" : "farther from")
                << " the motor axis (the lower cost).\n";
      print_table(best, table, std::cout);
    }
    if (!yaml_file.empty()) write_yaml(yaml_file, result, opt, geometry);
    if (json) {
      nlohmann::json j;
      j["robot"] = "manus";
      j["source"] = "004 Tables I and III";
      j["model"] = sysid::to_string(result.variant);
      j["torque_bound"] = opt.tau_bound;
      j["l1"] = geometry.proximal_length[0];
      j["l2"] = geometry.handle.norm();
      j["geometry"] = geometry_source;
      j["chosen"] = fit_json(best, result.variant, sysid::manus_clock(best.params.r_c, best.side, opt.radius));
      j["alternatives"] = nlohmann::json::array();
      for (const auto& f : result.fits) {
        j["alternatives"].push_back(fit_json(f, result.variant, sysid::manus_clock(f.params.r_c, f.side, opt.radius)));
      }
      std::cout << j.dump() << std::endl;
    }
    if (!best.ok) {
      std::cerr << "backdrive-sysid: no usable fit\n";
      return 1;
    }
    return 0;
  }
}
