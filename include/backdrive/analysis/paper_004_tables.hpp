#pragma once
// Tables I and III of paper 004 (Zollo et al., "Design of a Planar Robotic
// Machine for Neuro-rehabilitation"): the inertia and acceleration parameters
// of MIT-MANUS at the nine clock-task points P1..P9, as printed.
//
// These numbers are MEASUREMENT DATA for the identification of the MANUS
// inertial parameters (backdrive-sysid manus-tables). Nothing else in the
// project reads them: backdrive-ellipses computes its tables from the model, and
// the tests that compare the tool with the paper hold their own copy.

#include <array>

namespace backdrive::analysis {

struct ClockTables {
  std::array<double, 9> lambda_cond;  ///< κ(Λ_v)
  std::array<double, 9> lambda_norm;  ///< ‖Λ_v‖ [kg]
  std::array<double, 9> e_cond;       ///< κ(E_v)
  std::array<double, 9> e_norm;       ///< ‖E_v‖ [s²/m]
};

/// 004 Table I (κ(Λ_vMIT), ‖Λ_vMIT‖) and Table III (κ(E_vMIT), ‖E_vMIT‖).
inline constexpr ClockTables kManusTables004{
    {2.99, 3.66, 3.32, 2.95, 2.89, 2.93, 2.89, 2.95, 3.32},
    {3.68, 4.48, 4.08, 3.64, 3.57, 3.62, 3.57, 3.64, 4.08},
    {2.20, 2.51, 2.36, 2.17, 2.14, 2.17, 2.14, 2.17, 2.36},
    {0.105, 0.113, 0.109, 0.105, 0.104, 0.104, 0.104, 0.105, 0.109},
};

/// The torque bound 004 section IV.B quotes for MIT-MANUS [N·m].
inline constexpr double kManusTorqueBound004 = 14.0;

}  // namespace backdrive::analysis
