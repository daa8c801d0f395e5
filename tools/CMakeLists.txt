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
target_compile_options(backdrive_tool_common PUBLIC ${BACKDRIVE_LCM_CODE_FLAGS})  # lcmt_* code (CMakeLists.txt)

add_library(backdrive_tool_deps INTERFACE)
target_link_libraries(backdrive_tool_deps INTERFACE
  backdrive::backdrive backdrive_tool_common backdrive_identification backdrive_warnings CLI11::CLI11 nlohmann_json::nlohmann_json
  Ceres::ceres PkgConfig::LCM urdfdom::urdfdom_model yaml-cpp)
target_compile_options(backdrive_tool_deps INTERFACE ${BACKDRIVE_LCM_CODE_FLAGS})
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
# backdrive-view (the live view) needs Dear ImGui with its GLFW and OpenGL 3
# backends (Debian's libimgui-dev carries both in libimgui.a), GLFW and OpenGL;
# without them it is left out with a note, and so is its screenshot test.
pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)  # with stb, which libimgui.a's font code needs
pkg_check_modules(GLFW3 QUIET IMPORTED_TARGET glfw3)
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL QUIET)
if(IMGUI_FOUND AND GLFW3_FOUND AND TARGET OpenGL::GL)
  set(BACKDRIVE_BUILD_VIEW ON)
else()
  set(BACKDRIVE_BUILD_VIEW OFF)
  message(STATUS "backdrive-view left out: needs libimgui-dev, libglfw3-dev and libgl-dev (tools/quickstart.sh deps)")
endif()
set(BACKDRIVE_BUILD_VIEW ${BACKDRIVE_BUILD_VIEW} PARENT_SCOPE)

file(GLOB _dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/backdrive-*)
foreach(dir ${_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    if(name STREQUAL "backdrive-view" AND NOT BACKDRIVE_BUILD_VIEW)
      continue()
    endif()
    file(GLOB _srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(NOT _srcs)
      continue()
    endif()
    add_executable(${name} ${_srcs})
    target_link_libraries(${name} PRIVATE backdrive_tool_deps)
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
if(BACKDRIVE_BUILD_VIEW)
  target_link_libraries(backdrive-view PRIVATE PkgConfig::IMGUI PkgConfig::GLFW3 OpenGL::GL ${CMAKE_DL_LIBS})
endif()


# backdrive-bench: the Google Benchmark suite (tools/bench/*.cpp, one binary;
# docs/performance.md). tools/bench_summary.py turns its JSON into the targets table.
if(BACKDRIVE_BUILD_BENCHMARKS)
  file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_executable(backdrive-bench ${_bench_srcs})
  target_link_libraries(backdrive-bench PRIVATE backdrive_tool_deps benchmark::benchmark PkgConfig::KDL)
  target_include_directories(backdrive-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  install(TARGETS backdrive-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
