#pragma once
// All robot models: the five-bar (MIT-MANUS), the screw-driven vertical module,
// the Cartesian belt robot (CBM-Motus), MANUS with the vertical module, and the
// 6-D rigid handle (the full-pose test body).

#include "backdrive/robots/cartesian_belt.hpp"
#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/friction.hpp"
#include "backdrive/robots/manus_vertical.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/model_terms.hpp"
#include "backdrive/robots/rigid_handle.hpp"
#include "backdrive/robots/screw_module.hpp"

namespace backdrive::robots {
static_assert(RobotModel<FiveBar>);
static_assert(RobotModel<ScrewModule>);
static_assert(RobotModel<CartesianBelt>);
static_assert(RobotModel<ManusVertical>);
static_assert(RobotModel<RigidHandle>);
}  // namespace backdrive::robots
