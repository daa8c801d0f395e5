// Reading the clock task (task.clock) and the `analysis:` section of a robot yaml.
#include "backdrive/analysis/analysis_config.hpp"

#include "backdrive/config/yaml_section.hpp"

#include <numbers>

namespace backdrive::analysis {

ClockSpec read_clock_spec(const config::YamlSection& clock) {
  clock.allow_only({"centre", "radius", "targets", "p2_direction_deg", "order", "move_time_s", "dwell_time_s",
                    "hit_radius_m", "initiation_speed_fraction", "initiation_timeout_s", "reach_timeout_s"});
  ClockSpec c;
  if (clock.has("centre")) {
    const auto centre = clock.number_list("centre", -10.0, 10.0);
    if (centre.size() > 3) clock.fail("centre", "expected 1 to 3 numbers (m, world frame), got " + std::to_string(centre.size()));
    c.centre_size = static_cast<int>(centre.size());
    for (std::size_t i = 0; i < centre.size(); ++i) c.centre[static_cast<Eigen::Index>(i)] = centre[i];
  }
  c.radius = clock.number_or("radius", c.radius, 0.0, 1.0);
  c.targets = static_cast<int>(clock.integer_or("targets", c.targets, 1, kMaxClockTargets));
  c.p2_direction = clock.number_or("p2_direction_deg", c.p2_direction * 180.0 / std::numbers::pi, -360.0, 360.0) *
                   std::numbers::pi / 180.0;
  const std::string order = clock.choice_or("order", "clockwise", {"clockwise", "counterclockwise"});
  c.order = order == "clockwise" ? ClockOrder::kClockwise : ClockOrder::kCounterclockwise;
  c.move_time_s = clock.number_or("move_time_s", c.move_time_s, 0.05, 60.0);
  c.dwell_time_s = clock.number_or("dwell_time_s", c.dwell_time_s, 0.0, 60.0);
  c.hit_radius_m = clock.number_or("hit_radius_m", c.hit_radius_m, 1e-4, 0.2);
  c.initiation_speed_fraction = clock.number_or("initiation_speed_fraction", c.initiation_speed_fraction, 0.0, 1.0);
  c.initiation_timeout_s = clock.number_or("initiation_timeout_s", c.initiation_timeout_s, 0.0, 600.0);
  c.reach_timeout_s = clock.number_or("reach_timeout_s", c.reach_timeout_s, 0.0, 600.0);
  return c;
}

ClockSpec load_clock_spec(const std::filesystem::path& yaml_file) {
  const config::YamlSection doc = config::load_yaml_file(yaml_file);
  return read_clock_spec(doc.section_or_empty("task").section_or_empty("clock"));
}

AnalysisConfig load_analysis_config(const std::filesystem::path& yaml_file, int dof) {
  using config::YamlSection;
  const YamlSection doc = config::load_yaml_file(yaml_file);
  const YamlSection a = doc.section("analysis");
  a.allow_only({"torque_bound", "bound_convention", "physical_torque_bound", "note"});

  AnalysisConfig c;
  const YamlSection clock = doc.section("task").section("clock");
  c.clock = read_clock_spec(clock);
  if (c.clock.centre_size != 2) clock.fail("centre", "the tables need the clock centre P1 as 2 numbers (x, y) in m");
  if (c.clock.targets != 8) clock.fail("targets", "the tables of 004 are for the 8-target clock");

  const auto n = static_cast<std::size_t>(dof);
  c.torque_bound = a.numbers("torque_bound", n, 1e-9, 1e9);
  const std::string conv = a.choice_or("bound_convention", "paper", {"paper", "physical"});
  c.convention = conv == "paper" ? BoundConvention::kPaper : BoundConvention::kPhysical;
  if (a.has("physical_torque_bound")) c.physical_torque_bound = a.numbers("physical_torque_bound", n, 1e-9, 1e9);
  c.note = a.word_or("note", "");
  return c;
}

}  // namespace backdrive::analysis
