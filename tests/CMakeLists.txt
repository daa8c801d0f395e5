# Test layout: tests/<label>/test_NAME.cpp is one GoogleTest executable, its
# tests registered with ctest under the label <label> (unit, sim, vm, perf).
# tests/common/*.cpp is a helper library every suite links.
include(GoogleTest)
file(GLOB _common CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(backdrive_test_common STATIC ${_common} ${CMAKE_CURRENT_SOURCE_DIR}/common/empty.cpp)
target_include_directories(backdrive_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(backdrive_test_common PUBLIC
  backdrive::backdrive backdrive_identification backdrive_warnings GTest::gtest GTest::gmock
  nlohmann_json::nlohmann_json Ceres::ceres PkgConfig::LCM urdfdom::urdfdom_model yaml-cpp)
target_compile_options(backdrive_test_common PUBLIC ${BACKDRIVE_LCM_CODE_FLAGS})  # lcmt_* code (CMakeLists.txt)
target_compile_definitions(backdrive_test_common PUBLIC
  BACKDRIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BACKDRIVE_BINARY_DIR="${PROJECT_BINARY_DIR}"
  BACKDRIVE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  BACKDRIVE_LCM_JAR="${LCM_JAR}")
# The code the tools share (tools/common: gnuplot, the therapist's report), with
# its include folder; absent when the tools are not built (BACKDRIVE_BUILD_TOOLS=OFF).
if(TARGET backdrive_tool_common)
  target_link_libraries(backdrive_test_common PUBLIC backdrive_tool_common)
endif()

# backdrive_unit_tests builds just the unit-labelled suites and the one tool a
# unit suite runs (test_sysid_manus_tables runs backdrive-sysid): the sanitizer
# job builds only this, so it does not compile the experiments, the replay or the
# runner a second time. A unit suite that starts another tool adds it here.
find_program(BACKDRIVE_XVFB_RUN xvfb-run)
find_program(BACKDRIVE_IP ip PATHS /usr/sbin /sbin)
find_program(BACKDRIVE_LCM_LOGGER lcm-logger)
find_program(BACKDRIVE_XDOTOOL xdotool)
add_custom_target(backdrive_unit_tests)
# backdrive_thread_tests: the suites that run threads against each other (the
# loop's real-time thread, the telemetry ring and publisher, the command
# listener, the CAN device's loop): labelled `threads` too, and all the tsan
# preset builds and runs (ThreadSanitizer; docs/reliability.md).
add_custom_target(backdrive_thread_tests)
set(BACKDRIVE_THREAD_SUITES test_loop_schedule test_loop_stats test_loop_commands test_loop_alloc
    test_telemetry_publisher test_telemetry_commands test_canopen_loop test_faults_loop test_run_alloc)
foreach(_tool backdrive-sysid)
  if(TARGET ${_tool})
    add_dependencies(backdrive_unit_tests ${_tool})
  endif()
endforeach()
if(TARGET backdrive_lcmtypes_jar)
  add_dependencies(backdrive_unit_tests backdrive_lcmtypes_jar)  # TelemetryJar checks it
endif()
foreach(label unit sim vm perf)
  file(GLOB _suites CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/test_*.cpp)
  foreach(src ${_suites})
    get_filename_component(name ${src} NAME_WE)
    if((name STREQUAL "test_therapy_report" OR name STREQUAL "test_view_model") AND NOT TARGET backdrive_tool_common)
      continue()  # it tests tools/common
    endif()
    if(name STREQUAL "test_view_screenshot" AND (NOT BACKDRIVE_BUILD_VIEW OR NOT BACKDRIVE_XVFB_RUN))
      message(STATUS "test_view_screenshot left out: needs backdrive-view and xvfb-run (tools/quickstart.sh deps)")
      continue()
    endif()
    if(name STREQUAL "test_two_hosts" AND (NOT BACKDRIVE_BUILD_VIEW OR NOT BACKDRIVE_XVFB_RUN OR NOT BACKDRIVE_IP OR NOT BACKDRIVE_LCM_LOGGER OR NOT BACKDRIVE_XDOTOOL))
      message(STATUS "test_two_hosts left out: needs backdrive-view, xvfb-run, xdotool, ip and lcm-logger (tools/quickstart.sh deps)")
      continue()
    endif()
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE backdrive_test_common GTest::gtest_main)
    # Suites that read machine-wide state another test's run would change
    # (the PM QoS request of a real-time loop) run alone, and so do the perf
    # suites' throughput floors (test_rerun_speed: x919 alone, x455 beside
    # another suite on this two-core host).
    set(_serial FALSE)
    if(name STREQUAL "test_realtime_pm_qos" OR label STREQUAL "perf")
      set(_serial TRUE)
    endif()
    if(label STREQUAL "vm")
      # A vm suite runs inside the CAN VM (tools/vm/can-vm.sh: a Debian kernel
      # with can, can-raw, vcan; `prepare`, which tools/quickstart.sh runs,
      # builds it). One boot per suite; the VM's own timeout is below ctest's.
      add_test(NAME vm_${name}
        COMMAND ${PROJECT_SOURCE_DIR}/tools/vm/can-vm.sh run --timeout 280
                --out ${PROJECT_BINARY_DIR}/vm/${name} -- $<TARGET_FILE:${name}>)
      # Alone: the VM emulates its CPU, and its 1 kHz loop needs both cores.
      set_tests_properties(vm_${name} PROPERTIES LABELS vm TIMEOUT 300 RUN_SERIAL TRUE)
      continue()
    endif()
    set(_labels ${label})
    if(name IN_LIST BACKDRIVE_THREAD_SUITES)
      list(APPEND _labels threads)
      add_dependencies(backdrive_thread_tests ${name})
    endif()
    gtest_discover_tests(${name}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
      PROPERTIES LABELS "${_labels}" RUN_SERIAL ${_serial}
      DISCOVERY_TIMEOUT 60)
    if(label STREQUAL "unit")
      add_dependencies(backdrive_unit_tests ${name})
    endif()
  endforeach()
endforeach()

if(TARGET test_view_screenshot)
  target_compile_definitions(test_view_screenshot PRIVATE BACKDRIVE_XVFB_RUN="${BACKDRIVE_XVFB_RUN}")
endif()
if(TARGET test_two_hosts)
  target_compile_definitions(test_two_hosts PRIVATE BACKDRIVE_XVFB_RUN="${BACKDRIVE_XVFB_RUN}" BACKDRIVE_IP="${BACKDRIVE_IP}"
                             BACKDRIVE_LCM_LOGGER="${BACKDRIVE_LCM_LOGGER}")
endif()

# (tests/scripts/*.cmake are cmake -P helpers, not included.)
# Tests that are whole programs rather than GoogleTest cases (the installed
# package, tools' exit codes) are added by the .cmake files in this folder.
file(GLOB _extra CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_extra})
  include(${f})
endforeach()

# The KDL side-by-side's agreement test shares the benchmark's chains (tools/bench/).
if(TARGET test_kdl_agreement)
  target_include_directories(test_kdl_agreement PRIVATE ${PROJECT_SOURCE_DIR}/tools/bench)
  target_link_libraries(test_kdl_agreement PRIVATE PkgConfig::KDL)
endif()

# Under the sanitizers (the asan preset builds at -O0) the Ceres fits of
# test_sysid_dynamics ran 100-130 s each, half the sanitizer stage's test time:
# Ceres' Jets and Eigen are slow without inlining. That one suite is built at
# -O1 there (the sanitizers check it all the same).
if(TARGET test_sysid_dynamics AND CMAKE_CXX_FLAGS MATCHES "-fsanitize=" AND CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(test_sysid_dynamics PRIVATE -O1)
endif()
