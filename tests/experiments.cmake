# Every reproduction of tools/backdrive-experiments is a ctest test (label sim):
# `backdrive-experiments run NAME --json` exits 0 iff all its checks pass.
if(TARGET backdrive-experiments)
  foreach(exp eq7 fig3 colgate nac manus-stiffness manus-backdrive channel mic-passive mic-active mic-adaptive-stiffness mic-perturbed weight-support admittance-zcl moving-target mic-pose)
    add_test(NAME experiment_${exp}
             COMMAND $<TARGET_FILE:backdrive-experiments> run ${exp} --json
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(experiment_${exp} PROPERTIES LABELS sim TIMEOUT 120)
  endforeach()
  # fig5 runs 36 therapy sessions (2 × 18 × 20 games, ~16 h of simulated
  # therapy) as backdrive-run processes, two at a time: minutes, not seconds.
  add_test(NAME experiment_fig5
           COMMAND $<TARGET_FILE:backdrive-experiments> run fig5 --json
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(experiment_fig5 PROPERTIES LABELS sim TIMEOUT 1500)
  add_test(NAME experiment_list COMMAND $<TARGET_FILE:backdrive-experiments> list)
  set_tests_properties(experiment_list PROPERTIES LABELS sim)
  add_test(NAME experiment_unknown_is_bad_input COMMAND $<TARGET_FILE:backdrive-experiments> run no-such-experiment)
  set_tests_properties(experiment_unknown_is_bad_input PROPERTIES LABELS sim WILL_FAIL TRUE)
endif()
