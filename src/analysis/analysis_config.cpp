// Reading the `analysis:` section of a robot yaml (backdrive-ellipses).
#include "backdrive/analysis/analysis_config.hpp"

#include "config/yaml_section.hpp"

#include <numbers>

namespace backdrive::analysis {

AnalysisConfig load_analysis_config(const std::filesystem::path& yaml_file, int dof) {
  using config::YamlSection;
  const YamlSection doc = config::load_yaml_file(yaml_file);
  const YamlSection a = doc.section("analysis");
  a.allow_only({"task", "clock", "torque_bound", "bound_convention", "physical_torque_bound", "note"});

  AnalysisConfig c;
  c.task = a.word_or("task", "clock");
  if (c.task != "clock") a.fail("task", "unknown task '" + c.task + "' (expected: clock)");

  const YamlSection clock = a.section("clock");
  clock.allow_only({"centre", "radius", "p2_direction_deg", "order"});
  const auto centre = clock.numbers("centre", 2, -10.0, 10.0);
  c.clock.centre = Vector2(centre[0], centre[1]);
  c.clock.radius = clock.number("radius", 1e-3, 10.0);
  c.clock.p2_direction = clock.number("p2_direction_deg", -360.0, 360.0) * std::numbers::pi / 180.0;
  const std::string order = clock.word_or("order", "clockwise");
  if (order == "clockwise") {
    c.clock.order = ClockOrder::kClockwise;
  } else if (order == "counterclockwise") {
    c.clock.order = ClockOrder::kCounterclockwise;
  } else {
    clock.fail("order", "expected clockwise or counterclockwise, got '" + order + "'");
  }

  const auto n = static_cast<std::size_t>(dof);
  c.torque_bound = a.numbers("torque_bound", n, 1e-9, 1e9);
  const std::string conv = a.word_or("bound_convention", "paper");
  if (conv == "paper") {
    c.convention = BoundConvention::kPaper;
  } else if (conv == "physical") {
    c.convention = BoundConvention::kPhysical;
  } else {
    a.fail("bound_convention", "expected paper or physical, got '" + conv + "'");
  }
  if (a.has("physical_torque_bound")) c.physical_torque_bound = a.numbers("physical_torque_bound", n, 1e-9, 1e9);
  c.note = a.word_or("note", "");
  return c;
}

}  // namespace backdrive::analysis
