# tools/examples/my_lab_loop: a lab's own program, configured, built and run
# (0.5 s on the real-time clock, telemetry on memq://) against the INSTALLED
# package, as a lab would build it.
add_test(NAME example.my_lab_loop
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE=${PROJECT_SOURCE_DIR}/tools/examples
    -DBUILD=${PROJECT_BINARY_DIR}/test-example
    -DPREFIX=${PROJECT_BINARY_DIR}/test-install
    -DEXE=my_lab_loop
    "-DARGS=0.5 memq://"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/build_against_install.cmake)
set_tests_properties(example.my_lab_loop PROPERTIES
  FIXTURES_REQUIRED installed_package LABELS "unit;install"
  PASS_REGULAR_EXPRESSION "my_lab_loop: completed, [0-9]+ ticks")
