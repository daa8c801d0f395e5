// The controllers layer for robots::RigidHandle, compiled once (robots/shipped.hpp).
#include "backdrive/controllers/factory.hpp"

namespace backdrive::controllers {
BACKDRIVE_CONTROLLERS_INSTANCES(, robots::RigidHandle)
}  // namespace backdrive::controllers
