// The controllers layer for robots::ScrewModule, compiled once (robots/shipped.hpp).
#include "backdrive/controllers/factory.hpp"

namespace backdrive::controllers {
BACKDRIVE_CONTROLLERS_INSTANCES(, robots::ScrewModule)
}  // namespace backdrive::controllers
