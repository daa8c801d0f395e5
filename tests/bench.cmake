# backdrive-bench (issue 12, docs/performance.md). The full suite is label
# `perf` (not in the default run: `ctest --preset perf`); one short smoke run of
# every benchmark is in the default run, so none can rot: each must run without
# error (the KDL agreement, the replayed tick that must not stop, the log that
# must decode back), and bench_summary.py must find every row's benchmark.
if(TARGET backdrive-bench)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(_bench $<TARGET_FILE:backdrive-bench>)
  set(_summary ${PROJECT_SOURCE_DIR}/tools/bench_summary.py)
  add_test(NAME bench.smoke_every_benchmark
    COMMAND /bin/sh -c "\"$0\" --benchmark_min_time=0.0005 --benchmark_format=json --benchmark_out=\"$2\" >/dev/null && \"$3\" \"$1\" \"$2\""
      ${_bench} ${_summary} ${PROJECT_BINARY_DIR}/bench-smoke.json ${Python3_EXECUTABLE})
  set_tests_properties(bench.smoke_every_benchmark PROPERTIES
    LABELS sim ENVIRONMENT BACKDRIVE_BENCH_SMOKE=1 TIMEOUT 600
    PASS_REGULAR_EXPRESSION "full tick, MIT-MANUS \\+ vertical")
  add_test(NAME bench.help COMMAND ${_bench} --help)
  set_tests_properties(bench.help PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "backdrive-bench: backdrive's benchmark suite")
  add_test(NAME bench.summary_rejects_non_json COMMAND ${Python3_EXECUTABLE} ${_summary} ${PROJECT_SOURCE_DIR}/README.md)
  set_tests_properties(bench.summary_rejects_non_json PROPERTIES LABELS unit WILL_FAIL TRUE)

  # The full suite and its table (perf): medians of 3 repetitions.
  add_test(NAME bench.full_suite
    COMMAND /bin/sh -c "\"$0\" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_format=json --benchmark_out=\"$2\" >/dev/null && \"$3\" \"$1\" \"$2\""
      ${_bench} ${_summary} ${PROJECT_BINARY_DIR}/bench.json ${Python3_EXECUTABLE})
  set_tests_properties(bench.full_suite PROPERTIES LABELS perf TIMEOUT 1800 RUN_SERIAL TRUE)
endif()
