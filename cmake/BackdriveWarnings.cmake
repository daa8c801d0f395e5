# Warnings as errors on project code only (never on third-party headers, which
# are included as SYSTEM through their imported targets).
add_library(backdrive_warnings INTERFACE)
target_compile_options(backdrive_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wimplicit-fallthrough
  -Werror)
