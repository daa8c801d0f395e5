// The simulated plant and device for robots::FiveBar, compiled once (robots/shipped.hpp).
#include "backdrive/hal/sim/sim_factory.hpp"

namespace backdrive::hal::sim {
BACKDRIVE_HAL_INSTANCES_PLANT(, robots::FiveBar)
BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(, robots::FiveBar)
BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(, robots::FiveBar)
}  // namespace backdrive::hal::sim
