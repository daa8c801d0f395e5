// The estimator, the tick, the loop and the stages for robots::FiveBar, compiled once (robots/shipped.hpp).
#include "backdrive/runtime/system.hpp"

namespace backdrive::runtime {
BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(, robots::FiveBar)
BACKDRIVE_RUNTIME_INSTANCES_TICK(, robots::FiveBar)
BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(, robots::FiveBar)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(, robots::FiveBar)
}  // namespace backdrive::runtime
