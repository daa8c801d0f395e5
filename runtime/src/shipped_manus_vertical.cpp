// The estimator, the tick, the loop and the stages for robots::ManusVertical, compiled once (robots/shipped.hpp).
#include "backdrive/runtime/system.hpp"

namespace backdrive::runtime {
BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(, robots::ManusVertical)
BACKDRIVE_RUNTIME_INSTANCES_TICK(, robots::ManusVertical)
BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(, robots::ManusVertical)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(, robots::ManusVertical)
}  // namespace backdrive::runtime
