// The estimator, the tick, the loop and the stages for robots::ScrewModule, compiled once (robots/shipped.hpp).
#include "backdrive/runtime/system.hpp"

namespace backdrive::runtime {
BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(, robots::ScrewModule)
BACKDRIVE_RUNTIME_INSTANCES_TICK(, robots::ScrewModule)
BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(, robots::ScrewModule)
BACKDRIVE_RUNTIME_INSTANCES_SYSTEM(, robots::ScrewModule)
}  // namespace backdrive::runtime
