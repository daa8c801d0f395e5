// The simulated plant and device for robots::ScrewModule, compiled once (robots/shipped.hpp).
#include "backdrive/hal/sim/sim_factory.hpp"

namespace backdrive::hal::sim {
BACKDRIVE_HAL_INSTANCES_PLANT(, robots::ScrewModule)
BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(, robots::ScrewModule)
BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(, robots::ScrewModule)
}  // namespace backdrive::hal::sim
