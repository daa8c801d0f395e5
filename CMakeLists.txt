cmake_minimum_required(VERSION 3.25)
project(backdrive VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Real-time impedance control for upper-limb rehabilitation robots")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(BACKDRIVE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BACKDRIVE_BUILD_TOOLS "Build the executables under tools/" ON)
option(BACKDRIVE_BUILD_BENCHMARKS "Build the Google Benchmark suites" ON)

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(cmake/BackdriveWarnings.cmake)
include(cmake/BackdriveDependencies.cmake)

# --- backdrive::core: the header-only core (types, math, trajectories, models, analysis)
add_library(backdrive_core INTERFACE)
add_library(backdrive::core ALIAS backdrive_core)
set_target_properties(backdrive_core PROPERTIES EXPORT_NAME core)
target_include_directories(backdrive_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/hal/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/controllers/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(backdrive_core INTERFACE Eigen3::Eigen)
# Debug builds of the project (debug and asan presets) arm Eigen's malloc check
# around every control tick (see include/backdrive/runtime/control_loop.hpp).
target_compile_definitions(backdrive_core INTERFACE
  $<BUILD_INTERFACE:$<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>>)
target_compile_features(backdrive_core INTERFACE cxx_std_20)

# --- LCM message types (src/lcmtypes/*.lcm -> C++ headers, and a jar for lcm-spy)
include(cmake/BackdriveLcmTypes.cmake)

# --- backdrive_lib: what is compiled once (config loading, real-time loop,
# telemetry, the HAL implementations). Sources are globbed so each area can grow
# without touching this file.
file(GLOB_RECURSE BACKDRIVE_LIB_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/*.cpp
  ${PROJECT_SOURCE_DIR}/hal/src/*.cpp
  ${PROJECT_SOURCE_DIR}/controllers/src/*.cpp)
add_library(backdrive_lib SHARED ${BACKDRIVE_LIB_SOURCES})
add_library(backdrive::lib ALIAS backdrive_lib)
set_target_properties(backdrive_lib PROPERTIES
  OUTPUT_NAME backdrive EXPORT_NAME lib
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(backdrive_lib
  PUBLIC $<BUILD_INTERFACE:${BACKDRIVE_LCMTYPES_INCLUDE_DIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)  # internal headers: #include "config/yaml_section.hpp"
target_link_libraries(backdrive_lib
  PUBLIC backdrive_core Threads::Threads
  PRIVATE backdrive_warnings urdfdom::urdfdom_model yaml-cpp PkgConfig::LCM)
add_dependencies(backdrive_lib backdrive_lcmtypes)

# --- backdrive::backdrive: the umbrella an application links
add_library(backdrive INTERFACE)
add_library(backdrive::backdrive ALIAS backdrive)
target_link_libraries(backdrive INTERFACE backdrive_core backdrive_lib)

if(BACKDRIVE_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(BACKDRIVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(cmake/BackdriveInstall.cmake)
