# The installed package: `cmake --install` into build/test-install (a ctest
# fixture other tests require), then an application outside the tree is
# configured, built and run against it with find_package(backdrive).
set(BACKDRIVE_TEST_PREFIX ${PROJECT_BINARY_DIR}/test-install)
add_test(NAME install.package
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${BACKDRIVE_TEST_PREFIX})
set_tests_properties(install.package PROPERTIES
  FIXTURES_SETUP installed_package LABELS "unit;install")

add_test(NAME install.consumer_builds
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
    -DBUILD=${PROJECT_BINARY_DIR}/test-install-consumer
    -DPREFIX=${BACKDRIVE_TEST_PREFIX}
    -DEXE=consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/build_against_install.cmake)
set_tests_properties(install.consumer_builds PROPERTIES
  FIXTURES_REQUIRED installed_package LABELS "unit;install"
  PASS_REGULAR_EXPRESSION "consumer ok")
