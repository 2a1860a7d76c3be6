# Acceptance figures of issue 6 (ctest label `acceptance`): the closed loop in one process
# (dozer::closedloop), faster than real time, on the scenarios of config/scenarios.
dozer_add_test(NAME acceptance_test
  SOURCES closed_loop_acceptance_test.cpp
  DEPS dozer::closedloop
  LABELS acceptance
  TIMEOUT 600)

# Issue 5's closed-loop lines (flat tracking, gentle load and transition), part of `make test`.
dozer_add_test(NAME closed_loop_control_test
  SOURCES closed_loop_control_test.cpp
  DEPS dozer::closedloop
  LABELS integration
  TIMEOUT 300)
