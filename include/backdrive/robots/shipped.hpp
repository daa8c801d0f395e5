#pragma once
// The robot models backdrive ships (robots.hpp), as one list for the library's
// explicit template instantiations. A class or factory template written for any
// RobotModel M (a law, the passivity layer, the supervisor, the plant, the
// simulated device, the loop) is compiled once, in libbackdrive, for each model
// below: the header that defines it ends with its instantiation list, declared
// `extern` there, and one source file per model in the layer's src/ folder
// defines them. A program that includes the header links those instead of
// compiling every law again in each of its files. A lab's own model is not in
// the list and instantiates the templates in its own program, as before.
// docs/architecture.md, "Compiled once".

#include "backdrive/robots/robots.hpp"

/// X(EXT, M) for every shipped model M; EXT is `extern` in a header (a
/// declaration) and empty in the one source file that defines the instances.
#define BACKDRIVE_FOR_EACH_SHIPPED_ROBOT(X, EXT) \
  X(EXT, ::backdrive::robots::FiveBar)           \
  X(EXT, ::backdrive::robots::ScrewModule)       \
  X(EXT, ::backdrive::robots::CartesianBelt)     \
  X(EXT, ::backdrive::robots::ManusVertical)     \
  X(EXT, ::backdrive::robots::RigidHandle)
