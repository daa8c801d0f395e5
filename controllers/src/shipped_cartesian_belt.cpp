// The controllers layer for robots::CartesianBelt, compiled once (robots/shipped.hpp).
#include "backdrive/controllers/factory.hpp"

namespace backdrive::controllers {
BACKDRIVE_CONTROLLERS_INSTANCES(, robots::CartesianBelt)
}  // namespace backdrive::controllers
