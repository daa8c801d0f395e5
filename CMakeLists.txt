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
option(BACKDRIVE_BUILD_FUZZ "Build the libFuzzer targets (tests/fuzz; clang, the fuzz preset)" OFF)
option(BACKDRIVE_CHECK_HEADERS "Compile every public header alone with only its layer's include folders" ON)

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(cmake/BackdriveWarnings.cmake)
include(cmake/BackdriveDependencies.cmake)

# --- LCM message types (telemetry/lcmtypes/*.lcm -> C++ headers, and a jar for lcm-spy)
include(cmake/BackdriveLcmTypes.cmake)

# --- The layers (docs/architecture.md). Each is an INTERFACE target that sees
# its own include folder and those of the layers below it, never one above, and
# an OBJECT library of its sources compiled with exactly that view:
#
#   core (include/, src/: Eigen only)
#     <- config (config/: the YAML reader, the robot-file loaders; yaml-cpp)
#       <- controllers (controllers/)   hal (hal/)   identification (identification/: Ceres)
#         <- telemetry (telemetry/: records, ring, LCM publisher)
#           <- runtime (runtime/: estimator, task stages, the tick, the loop)
#             <- tools
#
# An upward include therefore does not compile; cmake/BackdriveLayers.cmake
# also compiles every public header on its own against its layer's view.
include(cmake/BackdriveLayers.cmake)

add_library(backdrive_core INTERFACE)
add_library(backdrive::core ALIAS backdrive_core)
set_target_properties(backdrive_core PROPERTIES EXPORT_NAME core)
target_include_directories(backdrive_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(backdrive_core INTERFACE Eigen3::Eigen)
# Debug builds of the project (debug and asan presets) arm Eigen's malloc check
# around every control tick (see runtime/include/backdrive/runtime/tick.hpp).
target_compile_definitions(backdrive_core INTERFACE
  $<BUILD_INTERFACE:$<$<CONFIG:Debug>:EIGEN_RUNTIME_NO_MALLOC>>)
target_compile_features(backdrive_core INTERFACE cxx_std_20)
backdrive_layer_headers(core ${PROJECT_SOURCE_DIR}/include DEPENDS backdrive_core)
# The core's compiled sources (src/**/*.cpp: the robot models' functions),
# against the core's view only (include/, Eigen), as backdrive_layer compiles a
# layer's sources; they are part of libbackdrive. Before, those functions were
# inline in the headers and every translation unit instantiated their Eigen code.
file(GLOB_RECURSE _core_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(backdrive_core_objects OBJECT ${_core_srcs})
target_link_libraries(backdrive_core_objects PRIVATE backdrive_core backdrive_warnings)
# In a shared library GCC takes every exported function as interposable and
# inlines none of them into another, even in its own file: pose() into
# jacobian(), turn_by() into joint_trig_near(). The models' functions are not
# meant to be replaced at load time, so let GCC inline them within each file.
target_compile_options(backdrive_core_objects PRIVATE -fno-semantic-interposition)

backdrive_layer(config DEPENDS backdrive_core HEADER_LIBS yaml-cpp PRIVATE_LIBS urdfdom::urdfdom_model)
backdrive_layer(controllers DEPENDS backdrive_config)
backdrive_layer(hal DEPENDS backdrive_config)
backdrive_layer(identification DEPENDS backdrive_core HEADER_LIBS Ceres::ceres)
# telemetry's public lcm_messages.hpp includes the generated message types and LCM's headers.
backdrive_layer(telemetry DEPENDS backdrive_config HEADER_LIBS PkgConfig::LCM)
target_include_directories(backdrive_telemetry INTERFACE $<BUILD_INTERFACE:${BACKDRIVE_LCMTYPES_INCLUDE_DIR}>)
add_dependencies(backdrive_telemetry_objects backdrive_lcmtypes)
# LCM 1.3's generated code encodes a double by reading it through an int64_t*
# (lcm_coretypes.h): undefined under strict aliasing, and at -O3 GCC moved a
# field's store past its encoding (a test's message came out with time_s 0).
# Every target that encodes or decodes lcmt_* is built with -fno-strict-aliasing
# (this, tools/CMakeLists.txt, tests/CMakeLists.txt; docs/telemetry.md).
set(BACKDRIVE_LCM_CODE_FLAGS -fno-strict-aliasing)
target_compile_options(backdrive_telemetry_objects PRIVATE ${BACKDRIVE_LCM_CODE_FLAGS})
if(TARGET backdrive_header_check_telemetry)
  add_dependencies(backdrive_header_check_telemetry backdrive_lcmtypes)
endif()
# runtime's patient record (runtime/src/patient_record.cpp) reads and writes JSON;
# nlohmann-json is header-only and stays out of the public headers.
backdrive_layer(runtime DEPENDS backdrive_controllers backdrive_hal backdrive_telemetry PRIVATE_LIBS nlohmann_json::nlohmann_json)

# --- backdrive_lib: everything compiled once (libbackdrive.so), the layers' objects.
add_library(backdrive_lib SHARED
  $<TARGET_OBJECTS:backdrive_core_objects>
  $<TARGET_OBJECTS:backdrive_config_objects>
  $<TARGET_OBJECTS:backdrive_controllers_objects>
  $<TARGET_OBJECTS:backdrive_hal_objects>
  $<TARGET_OBJECTS:backdrive_telemetry_objects>
  $<TARGET_OBJECTS:backdrive_runtime_objects>)
add_library(backdrive::lib ALIAS backdrive_lib)
set_target_properties(backdrive_lib PROPERTIES
  OUTPUT_NAME backdrive EXPORT_NAME lib
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(backdrive_lib PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/config/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/controllers/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/hal/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/telemetry/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/runtime/include>
  $<BUILD_INTERFACE:${BACKDRIVE_LCMTYPES_INCLUDE_DIR}>)
target_link_libraries(backdrive_lib
  PUBLIC backdrive_core Threads::Threads
  PRIVATE urdfdom::urdfdom_model yaml-cpp PkgConfig::LCM)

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

if(BACKDRIVE_BUILD_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

include(cmake/BackdriveInstall.cmake)
