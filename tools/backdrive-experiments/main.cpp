// backdrive-experiments: the reproductions of paper 000's claims on the
// shipped system (the robot file's simulated robot, sensing, latency and
// safety supervisor, through the loop's tick; experiments.hpp). `list` names
// them; `run NAME [--seed N] [--json] [--plot FILE]` runs one, compares what
// the simulation measured with the paper's (or the theory's) number within a
// stated tolerance, and exits 0 iff every check passes. With --json the last
// line of stdout is
//   {"experiment":NAME,"pass":bool,"conditions":{...},"checks":[{"name":..,"measured":..,"expected":..,
//    "tolerance":..,"pass":bool,"kind":..,"source":..},...]}

#include "experiments.hpp"

#include "backdrive/config/error.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>

namespace backdrive::experiments {

const std::vector<Experiment>& registry() {
  static const std::vector<Experiment> list = {
      {"eq7", "vertical module, force feedback K_f = 5 vs simple impedance: apparent mass, friction, gravity "
              "divided by 1 + K_f, stiffness and damping as commanded (000 eq. 7)",
       &run_eq7},
      {"fig3", "vertical module rendering a 100 N/m spring under a slow hand-driven motion: force error of "
               "simple impedance vs force feedback (000 Fig. 3)",
       &run_fig3},
      {"colgate", "two-mass plant against a 20 kN/m wall: force feedback loses passivity above K_f = m1/m2; "
                  "the passivity controller keeps K_f = 5 stable (000 §II.B, Colgate [16])",
       &run_colgate},
      {"nac", "vertical module under natural admittance control vs simple impedance: friction rejected, "
              "natural inertia kept, passive (000 §II.B, Newman [17])",
       &run_nac},
      {"manus-stiffness", "MIT-MANUS under simple impedance renders 2000 N/m stably at 1 kHz at the nine clock "
                          "points, and how far above it the rendering stays stable (000 §II.B.1)",
       &run_manus_stiffness},
      {"manus-backdrive", "000's MIT-MANUS moved by a hand under zero impedance: endpoint inertia, Coulomb friction "
                          "and viscous damping identified from the hand's force and the motion (000 §II.A)",
       &run_manus_backdrive},
      {"channel", "000's MIT-MANUS in the back-wall minimum-jerk channel: a passive arm carried by the wall, a "
                  "capable patient ahead of it with no axial force between wall and target (000 eq. 8-10)",
       &run_channel},
      {"fig5", "six weeks of therapy (18 sessions of 20 games) on 000's MIT-MANUS for a recovering and a steady "
               "simulated patient: the progressive algorithm lowers t_m and k as the patient improves (000 Fig. 5)",
       &run_fig5},
      {"mic-passive", "000's MIT-MANUS under the minimal-intervention controller carries a passive arm to the "
                      "target along the minimum-jerk reference distance, never ahead of it (002 eq. 13-17, Fig. 9-10)",
       &run_mic_passive},
      {"mic-active", "000's MIT-MANUS under the minimal-intervention controller leaves a patient who is faster "
                     "than the reference alone: no force toward the target while ahead, the target reached before "
                     "t_f (002 eq. 15, Fig. 9-10)",
       &run_mic_active},
      {"mic-adaptive-stiffness", "000's MIT-MANUS under the minimal-intervention controller: the support stiffness "
                                 "rises while the hand lags and decays while it leads, at the rates eq. (17) "
                                 "predicts from the measured lag (002 eq. 17)",
       &run_mic_adaptive_stiffness},
      {"mic-perturbed", "000's MIT-MANUS under the minimal-intervention controller: a patient pushed across the "
                        "straight path mid-move is guided to the target from where it is, not pulled back to the line "
                        "(002 Fig. 7)",
       &run_mic_perturbed},
      {"weight-support", "MIT-MANUS with the vertical module under the minimal-intervention controller: the adaptive "
                         "arm-weight support settles at the share of the arm's weight a weak patient cannot carry, "
                         "and falls toward zero as a patient recovers (002 eq. 18-21)",
       &run_weight_support},
      {"admittance-zcl", "CBM-Motus with the simple impedance law on the low-level admittance structure: the "
                         "closed-loop impedance the hand feels, measured with a swept sine, against 002 eq. (30), "
                         "and its approach to Z_e + Y_c^-1 and Z_e (eq. 31)",
       &run_admittance_zcl},
      {"moving-target", "000's MIT-MANUS under the minimal-intervention controller with a target moving along a "
                        "spline: a small reference distance holds the hand to the path, a large one leaves the "
                        "patient its own; via points switch without a force step (002 Fig. 11)",
       &run_moving_target},
      {"mic-pose", "the minimal-intervention controller on a 6-D task (position and orientation) on the simulated "
                   "rigid handle: the target pose reached, the orientation distance following its minimum-jerk "
                   "reference as the position distance follows its own (002 eq. 6-17)",
       &run_mic_pose},
  };
  return list;
}

}  // namespace backdrive::experiments

namespace {

using namespace backdrive;
using namespace backdrive::experiments;

nlohmann::ordered_json to_json(const Result& r) {
  nlohmann::ordered_json checks = nlohmann::ordered_json::array();
  for (const auto& c : r.checks) {
    checks.push_back({{"name", c.name},
                      {"measured", c.measured},
                      {"expected", c.expected},
                      {"tolerance", c.tolerance},
                      {"pass", c.pass},
                      {"kind", c.kind},
                      {"source", c.source}});
  }
  return {{"experiment", r.experiment}, {"pass", r.pass()}, {"conditions", r.conditions}, {"checks", checks}};
}

void print_human(const Result& r) {
  std::printf("experiment %s\n", r.experiment.c_str());
  for (const auto& n : r.notes) std::printf("  %s\n", n.c_str());
  for (const auto& c : r.checks) {
    const char* rel = c.kind == "within" ? "±" : (c.kind == "at_least" ? ">=" : "<=");
    if (c.kind == "within") {
      std::printf("  %-28s measured %-12.6g expected %g %s %g  %s\n", c.name.c_str(), c.measured, c.expected, rel,
                  c.tolerance, c.pass ? "PASS" : "FAIL");
    } else {
      std::printf("  %-28s measured %-12.6g expected %s %g  %s\n", c.name.c_str(), c.measured, rel, c.expected,
                  c.pass ? "PASS" : "FAIL");
    }
    std::printf("  %-28s   (%s)\n", "", c.source.c_str());
  }
  std::printf("%s\n", r.pass() ? "PASS" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Reproductions of paper 000's interaction-control claims on the simulated plant"};
  app.require_subcommand(1);
  auto* list = app.add_subcommand("list", "list the experiments");
  auto* run = app.add_subcommand("run", "run one experiment");
  std::string name;
  Options opt;
  bool json = false;
  std::string plot_file;
  std::string robots_dir = std::string(BACKDRIVE_SOURCE_DIR) + "/robots";
  run->add_option("name", name, "experiment name (see list)")->required();
  run->add_option("--seed", opt.seed, "seed of the simulated sensors' noise")->capture_default_str();
  run->add_flag("--json", json, "print the result as one JSON line (last line of stdout)");
  run->add_option("--plot", plot_file, "write the paper's figure as SVG to FILE");
  run->add_option("--robots", robots_dir, "folder with the robot yaml/urdf files")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }
  if (list->parsed()) {
    for (const auto& e : registry()) std::printf("%-16s %s\n", e.name, e.description);
    return 0;
  }
  (void)run;
  const Experiment* exp = nullptr;
  for (const auto& e : registry()) {
    if (name == e.name) exp = &e;
  }
  if (exp == nullptr) {
    std::fprintf(stderr, "backdrive-experiments: unknown experiment '%s' (see list)\n", name.c_str());
    return kExitBadInput;
  }
  opt.plot = !plot_file.empty();
  opt.robots_dir = robots_dir;
  Result r;
  try {
    r = exp->run(opt);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "backdrive-experiments: %s\n", e.what());
    return kExitBadInput;
  }
  if (opt.plot) {
    if (r.plot) {
      write_svg(*r.plot, plot_file);
      r.notes.push_back("figure written to " + plot_file);
    } else {
      r.notes.push_back("this experiment has no figure; --plot ignored");
    }
  }
  print_human(r);
  if (json) std::cout << to_json(r).dump() << std::endl;
  return r.pass() ? 0 : 1;
}
