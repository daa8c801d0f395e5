#pragma once
// backdrive umbrella header: everything an application needs.
//   find_package(backdrive REQUIRED)
//   target_link_libraries(app PRIVATE backdrive::backdrive)
//   #include <backdrive/backdrive.hpp>

#include "backdrive/types.hpp"
#include "backdrive/config/error.hpp"
#include "backdrive/controller.hpp"
#include "backdrive/robots/model.hpp"
#include "backdrive/robots/robots.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/trajectory/min_jerk.hpp"
#include "backdrive/hal/device.hpp"
#include "backdrive/controllers/controller_config.hpp"
#include "backdrive/controllers/simple_impedance.hpp"
#include "backdrive/controllers/factory.hpp"
#include "backdrive/runtime/control_loop.hpp"
#include "backdrive/runtime/clock_task.hpp"
#include "backdrive/telemetry/publisher.hpp"
#include "backdrive/telemetry/telemetry_config.hpp"
