// The estimator, the tick and the loop for robots::RigidHandle, compiled once (robots/shipped.hpp).
#include "backdrive/runtime/system.hpp"

namespace backdrive::runtime {
BACKDRIVE_RUNTIME_INSTANCES_ESTIMATOR(, robots::RigidHandle)
BACKDRIVE_RUNTIME_INSTANCES_TICK(, robots::RigidHandle)
BACKDRIVE_RUNTIME_INSTANCES_CONTROL_LOOP(, robots::RigidHandle)
// (no make_stages: system.hpp)
}  // namespace backdrive::runtime
