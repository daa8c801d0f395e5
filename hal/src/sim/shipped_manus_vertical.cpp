// The simulated plant and device for robots::ManusVertical, compiled once (robots/shipped.hpp).
#include "backdrive/hal/sim/sim_factory.hpp"

namespace backdrive::hal::sim {
BACKDRIVE_HAL_INSTANCES_PLANT(, robots::ManusVertical)
BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(, robots::ManusVertical)
BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(, robots::ManusVertical)
}  // namespace backdrive::hal::sim
