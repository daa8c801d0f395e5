# libFuzzer targets (docs/reliability.md): one per input that crosses a trust
# boundary. Built by the `fuzz` preset (clang, -fsanitize=fuzzer,address,undefined);
# ctest -L fuzz runs each for a fixed number of inputs from its seed corpus
# (corpus/<target>/), new inputs going to the build folder, never the source
# tree. tools/fuzz.sh runs them for longer.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "BACKDRIVE_BUILD_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
endif()
set(BACKDRIVE_FUZZ_RUNS 3000 CACHE STRING "inputs each fuzz target runs under ctest")
file(GLOB _fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${_fuzz_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE backdrive::backdrive backdrive_warnings)
  target_compile_options(${name} PRIVATE ${BACKDRIVE_LCM_CODE_FLAGS})
  target_compile_definitions(${name} PRIVATE BACKDRIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(_out ${PROJECT_BINARY_DIR}/fuzz/${name})
  file(MAKE_DIRECTORY ${_out})
  add_test(NAME fuzz.${name}
    COMMAND ${name} -runs=${BACKDRIVE_FUZZ_RUNS} -seed=1 -max_len=65536 -print_final_stats=1
            ${_out} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
