# LCM message definitions live in telemetry/lcmtypes/*.lcm. lcm-gen turns them into
# C++ headers at build time (build/lcmtypes/include/backdrive_lcm/*.hpp) and,
# when a JDK and lcm.jar are present, into build/lcmtypes.jar for lcm-spy.
file(GLOB BACKDRIVE_LCM_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/telemetry/lcmtypes/*.lcm)
set(BACKDRIVE_LCMTYPES_INCLUDE_DIR ${PROJECT_BINARY_DIR}/lcmtypes/include)
set(_cpp_out ${BACKDRIVE_LCMTYPES_INCLUDE_DIR})
set(_headers "")
foreach(f ${BACKDRIVE_LCM_FILES})
  get_filename_component(_name ${f} NAME_WE)
  list(APPEND _headers ${_cpp_out}/backdrive_lcm/${_name}.hpp)
endforeach()
if(BACKDRIVE_LCM_FILES)
  add_custom_command(OUTPUT ${_headers}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_cpp_out}
    COMMAND ${LCM_GEN} --cpp --cpp-hpath ${_cpp_out} ${BACKDRIVE_LCM_FILES}
    COMMAND ${CMAKE_COMMAND} -DDIR=${_cpp_out} -P ${PROJECT_SOURCE_DIR}/cmake/lcm_gen_harden.cmake
    DEPENDS ${BACKDRIVE_LCM_FILES} ${PROJECT_SOURCE_DIR}/cmake/lcm_gen_harden.cmake
    COMMENT "lcm-gen --cpp: backdrive message types")
endif()
add_custom_target(backdrive_lcmtypes ALL DEPENDS ${_headers})

if(Java_FOUND AND LCM_JAR AND BACKDRIVE_LCM_FILES)
  include(UseJava)
  set(_java_out ${PROJECT_BINARY_DIR}/lcmtypes/java)
  set(_jar ${PROJECT_BINARY_DIR}/lcmtypes.jar)
  # lcm-gen writes one file per type at a known path: list them (no shell glob).
  set(_java_sources "")
  foreach(f ${BACKDRIVE_LCM_FILES})
    get_filename_component(_name ${f} NAME_WE)
    list(APPEND _java_sources backdrive_lcm/${_name}.java)
  endforeach()
  add_custom_command(OUTPUT ${_jar}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${_java_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_java_out}
    COMMAND ${LCM_GEN} --java --jpath ${_java_out} ${BACKDRIVE_LCM_FILES}
    COMMAND ${CMAKE_COMMAND} -E chdir ${_java_out} ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d . ${_java_sources}
    COMMAND ${CMAKE_COMMAND} -E chdir ${_java_out} ${Java_JAR_EXECUTABLE} cf ${_jar} .
    DEPENDS ${BACKDRIVE_LCM_FILES}
    COMMENT "lcm-gen --java: build/lcmtypes.jar for lcm-spy")
  add_custom_target(backdrive_lcmtypes_jar ALL DEPENDS ${_jar})
endif()
