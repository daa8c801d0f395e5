// The controllers layer for robots::ManusVertical, compiled once (robots/shipped.hpp).
#include "backdrive/controllers/factory.hpp"

namespace backdrive::controllers {
BACKDRIVE_CONTROLLERS_INSTANCES(, robots::ManusVertical)
}  // namespace backdrive::controllers
