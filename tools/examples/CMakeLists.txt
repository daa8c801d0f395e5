# A lab's own 1 kHz program, built against the INSTALLED backdrive package:
#   cmake -S tools/examples -B build-example -DCMAKE_PREFIX_PATH=<backdrive prefix>
#   cmake --build build-example && build-example/my_lab_loop 5
cmake_minimum_required(VERSION 3.25)
project(my_lab_loop LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(backdrive REQUIRED)
add_executable(my_lab_loop my_lab_loop.cpp)
target_link_libraries(my_lab_loop PRIVATE backdrive::backdrive)
# Where the package installed the robot files (robots/manus.yaml and its URDF).
target_compile_definitions(my_lab_loop PRIVATE BACKDRIVE_ROBOTS_DIR="${backdrive_ROBOTS_DIR}")
target_compile_options(my_lab_loop PRIVATE -Wall -Wextra -Werror)
