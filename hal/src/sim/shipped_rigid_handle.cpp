// The simulated plant and device for robots::RigidHandle, compiled once (robots/shipped.hpp).
#include "backdrive/hal/sim/sim_factory.hpp"

namespace backdrive::hal::sim {
BACKDRIVE_HAL_INSTANCES_PLANT(, robots::RigidHandle)
BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(, robots::RigidHandle)
BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(, robots::RigidHandle)
}  // namespace backdrive::hal::sim
