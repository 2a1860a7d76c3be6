# Acceptance figures of issue 6 (ctest label `acceptance`): the closed loop in one process
# (dozer::closedloop), faster than real time, on the scenarios of config/scenarios.
dozer_add_test(NAME acceptance_test
  SOURCES closed_loop_acceptance_test.cpp
  DEPS dozer::closedloop
  LABELS acceptance
  TIMEOUT 600)
