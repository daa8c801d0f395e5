// A robot file (the yaml, with the shipped URDFs beside it): the model
// (robots::load_robot: robot section and URDF), every section's loader
// (runtime::load_robot_file: controller, sim, loop, task, telemetry), and
// the stages built from them (runtime::make_stages: the law by name, the
// passivity layer, the supervisor, the task). Properties: either all of it
// loads and builds, or the project's ConfigError comes out, naming the file
// and an element ("FILE: element: problem"); nothing else escapes.
#include "fuzz_support.hpp"

#include "backdrive/config/error.hpp"
#include "backdrive/robots/load.hpp"
#include "backdrive/runtime/system.hpp"

#include <variant>

namespace {

void copy_urdfs_once() {
  static const bool done = [] {
    for (const auto& e : std::filesystem::directory_iterator(BACKDRIVE_SOURCE_DIR "/robots")) {
      if (e.path().extension() == ".urdf") {
        std::filesystem::copy_file(e.path(), backdrive::fuzz::scratch_dir() / e.path().filename(),
                                   std::filesystem::copy_options::overwrite_existing);
      }
    }
    return true;
  }();
  (void)done;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  copy_urdfs_once();
  const auto path = backdrive::fuzz::write_input("robot.yaml", data, size);
  try {
    const auto model = backdrive::robots::load_robot(path);
    const auto file = backdrive::runtime::load_robot_file(path);
    std::visit([&](const auto& m) { (void)backdrive::runtime::make_stages(m, file, "", 1); }, model);
  } catch (const backdrive::ConfigError& e) {
    backdrive::fuzz::check(!e.file().empty() && !e.element().empty() && !e.problem().empty(),
                           "a ConfigError without its file, element and problem", e.what());
  }
  return 0;
}
