// The estimator, the tick, the loop and the stages for robots::CartesianBelt, compiled once (robots/shipped.hpp).
#include "backdrive/runtime/system.hpp"

namespace backdrive::runtime {
BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(, robots::CartesianBelt)
BACKDRIVE_RUNTIME_INSTANCES_TICK(, robots::CartesianBelt)
BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(, robots::CartesianBelt)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(, robots::CartesianBelt)
}  // namespace backdrive::runtime
