// The controllers layer for robots::FiveBar, compiled once (robots/shipped.hpp).
#include "backdrive/controllers/factory.hpp"

namespace backdrive::controllers {
BACKDRIVE_CONTROLLERS_INSTANCES(, robots::FiveBar)
}  // namespace backdrive::controllers
