# dozer-sweep SPEC (docs/results.md "Sweeps"): in-process closed-loop runs over scenarios ×
# override sets × feedforward on/off × seeds, each a dozer-sim --in-process child process, and
# their statistics (median, p90, worst), on/off ratios and goals. The library is the pure part
# (spec, statistics, tables); main.cpp starts the processes and draws the progress.
dozer_add_library(NAME sweep
  SOURCES src/spec.cpp src/stats.cpp src/table.cpp
  DEPS dozer::config
  TESTS test/spec_test.cpp test/stats_test.cpp test/table_test.cpp)

dozer_add_executable(NAME dozer-sweep SOURCES src/main.cpp DEPS dozer::sweep CLI11::CLI11 COMPONENT tools)

if(TARGET dozer-sim)
  # dozer-sim's --control-set / --scenario-set on short in-process runs, and dozer-sweep end to end
  # on a tiny spec (a failing run recorded, not dropped).
  dozer_add_test(NAME sweep_run_test SOURCES test/sweep_run_test.cpp DEPS dozer::sweep
                 LABELS unit TIMEOUT 180)
  target_compile_definitions(sweep_run_test PRIVATE
    DOZER_SIM_EXE="$<TARGET_FILE:dozer-sim>" DOZER_SWEEP_EXE="$<TARGET_FILE:dozer-sweep>")
  add_dependencies(sweep_run_test dozer-sim dozer-sweep)

  # The CI sweep (config/sweeps/ci.yaml): the shipped scenarios and the classes over 3 seeds,
  # feedforward on and off, every goal of the spec asserted (--check). Two dozer-sim at a time.
  set(sweep_timeout 900)  # 102 runs: about 3 min 25 s on 2 free cores
  if(DOZER_TEST_TIMEOUT_SCALE AND NOT DOZER_TEST_TIMEOUT_SCALE EQUAL 1)
    math(EXPR sweep_timeout "${sweep_timeout} * ${DOZER_TEST_TIMEOUT_SCALE}")
  endif()
  add_test(NAME sweep_ci
           COMMAND dozer-sweep config/sweeps/ci.yaml --check --jobs 2 --out ${CMAKE_BINARY_DIR}/sweep-ci
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sweep_ci PROPERTIES LABELS "sweep;acceptance" TIMEOUT ${sweep_timeout} PROCESSORS 2)
endif()
