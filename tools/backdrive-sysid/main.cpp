// backdrive-sysid: system identification with Ceres.
//
//   backdrive-sysid LOG --model vertical|manus|motus [--json] [--yaml-out FILE] [...]
//       the plant's inertia, friction, gravity load, F/T bias and torque scale
//       from a logged run (backdrive-run --task excite --log LOG); from_log.cpp,
//       include/backdrive/identification/dynamics_fit.hpp
//   backdrive-sysid manus-tables [...]
//       the MIT-MANUS inertias from Tables I and III of paper 004;
//       manus_tables.cpp, include/backdrive/identification/manus_tables.hpp
//
// docs/identification.md.

#include "sysid.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/telemetry/log_reader.hpp"

#include <iostream>
#include <string>

int main(int argc, char** argv) {
  // Bad input of either part (a config, a log that is missing or not an LCM
  // log) is exit 2 with the message; anything else that fails is exit 1.
  try {
    if (argc > 1 && std::string(argv[1]) == "manus-tables") return manus_tables_main(argc, argv);
    return from_log_main(argc, argv);
  } catch (const backdrive::telemetry::LogError& e) {
    std::cerr << "backdrive-sysid: " << e.what() << '\n';
    return backdrive::kExitBadInput;
  } catch (const backdrive::ConfigError& e) {
    std::cerr << "backdrive-sysid: " << e.what() << '\n';
    return backdrive::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "backdrive-sysid: " << e.what() << '\n';
    return 1;
  }
}
