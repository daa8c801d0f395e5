# Used by tests/*.cmake (never included: it is run with cmake -P).
# cmake -DSOURCE=dir -DBUILD=dir -DPREFIX=dir -DEXE=name [-DARGS=...] -P build_against_install.cmake
# Configures SOURCE against the installed package at PREFIX, builds it, runs EXE.
file(REMOVE_RECURSE ${BUILD})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE} -B ${BUILD} -G Ninja
                  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX}
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configure against ${PREFIX} failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD} RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "build against ${PREFIX} failed")
endif()
separate_arguments(_args UNIX_COMMAND "${ARGS}")
execute_process(COMMAND ${BUILD}/${EXE} ${_args} RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "${EXE} exited with ${rc}")
endif()
