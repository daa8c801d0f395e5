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

#include <string>

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "manus-tables") return manus_tables_main(argc, argv);
  return from_log_main(argc, argv);
}
