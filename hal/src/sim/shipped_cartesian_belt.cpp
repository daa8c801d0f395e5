// The simulated plant and device for robots::CartesianBelt, compiled once (robots/shipped.hpp).
#include "backdrive/hal/sim/sim_factory.hpp"

namespace backdrive::hal::sim {
BACKDRIVE_HAL_INSTANCES_PLANT(, robots::CartesianBelt)
BACKDRIVE_HAL_INSTANCES_SIM_DEVICE(, robots::CartesianBelt)
BACKDRIVE_HAL_INSTANCES_SIM_FACTORY(, robots::CartesianBelt)
}  // namespace backdrive::hal::sim
