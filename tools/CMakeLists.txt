# Every tools/backdrive-NAME.cpp (or tools/backdrive-NAME/*.cpp) becomes the
# executable build/bin/backdrive-NAME. tools/examples/ is built separately, as
# a lab would build it, against the installed package (see tests/).
# tools/common/*.cpp is code the tools share (running gnuplot, the therapist's
# report): the static library backdrive_tool_common, which every tool links
# through backdrive_tool_deps. Its folder is not named backdrive-*, so the
# globs below do not take it for a tool.
file(GLOB _tool_common CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(backdrive_tool_common STATIC ${_tool_common})
target_include_directories(backdrive_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(backdrive_tool_common PUBLIC backdrive::backdrive PRIVATE backdrive_warnings)

add_library(backdrive_tool_deps INTERFACE)
target_link_libraries(backdrive_tool_deps INTERFACE
  backdrive::backdrive backdrive_tool_common backdrive_identification backdrive_warnings CLI11::CLI11 nlohmann_json::nlohmann_json
  Ceres::ceres PkgConfig::LCM urdfdom::urdfdom_model yaml-cpp)
target_compile_definitions(backdrive_tool_deps INTERFACE
  BACKDRIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  BACKDRIVE_INSTALL_ROBOTS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/backdrive/robots")

file(GLOB _single CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/backdrive-*.cpp)
foreach(src ${_single})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE backdrive_tool_deps)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
file(GLOB _dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/backdrive-*)
foreach(dir ${_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    file(GLOB _srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(NOT _srcs)
      continue()
    endif()
    add_executable(${name} ${_srcs})
    target_link_libraries(${name} PRIVATE backdrive_tool_deps)
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()


# backdrive-bench: the Google Benchmark suite (tools/bench/*.cpp, one binary;
# docs/performance.md). tools/bench_summary.py turns its JSON into the targets table.
if(BACKDRIVE_BUILD_BENCHMARKS)
  file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_executable(backdrive-bench ${_bench_srcs})
  target_link_libraries(backdrive-bench PRIVATE backdrive_tool_deps benchmark::benchmark PkgConfig::KDL)
  target_include_directories(backdrive-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  install(TARGETS backdrive-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
