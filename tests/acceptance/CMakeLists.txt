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

# Issue 6 item 4, last sentence: gentle in real time, dozer-mapping in one network namespace and
# dozer-sim + dozer-control in another over veth (machine.xml), figures within 20 % of the
# in-process run (needs root and iproute2; uses the harness of tests/integration; ≈ 2.5 min).
if(TARGET dozer-sim AND TARGET dozer-control AND TARGET dozer-mapping AND TARGET dozer-spy)
  dozer_add_test(NAME acceptance_distributed_test
    SOURCES distributed_test.cpp
    DEPS dozer::closedloop dozer_itest_harness
    LABELS acceptance
    TIMEOUT 300
    RUN_SERIAL)
  target_include_directories(acceptance_distributed_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  add_dependencies(acceptance_distributed_test dozer-mapping dozer-control dozer-sim dozer-spy)
endif()

# Issue 12 item 6: a person in the blade's path (obstacle.yaml) and one that walks away again
# (obstacle_leaves.yaml), the closed loop in one process (≈ 1 min).
dozer_add_test(NAME obstacle_acceptance_test
  SOURCES obstacle_acceptance_test.cpp
  DEPS dozer::closedloop dozer::control_core
  LABELS acceptance
  TIMEOUT 600)

# Issue 16 items 3 and 4: two passes with the operator backing up between them
# (multipass.yaml) and gentle; volumes per pass from the as-built survey against the plant's
# truth (≈ 3 min).
dozer_add_test(NAME multipass_acceptance_test
  SOURCES multipass_acceptance_test.cpp
  DEPS dozer::closedloop
  LABELS acceptance
  TIMEOUT 900)

# Issue 17 item 5: the worksite route, bounded version (two 70 m passes; ≈ 1.5 min CPU): memory of
# each part bounded, tiles evicted to and restored from the store, tile traffic reported.
dozer_add_test(NAME worksite_acceptance_test
  SOURCES worksite_acceptance_test.cpp
  DEPS dozer::closedloop
  LABELS acceptance worksite
  TIMEOUT 900)

# Issue 16 item 4: digging to a design surface in three passes in the same lane — a level pad
# over gentle ground (plane YAML) and a 2 % slope over undulating ground (LandXML TIN); the
# plant's true final surface against the design (≈ 30 s).
dozer_add_test(NAME design_acceptance_test
  SOURCES design_acceptance_test.cpp
  DEPS dozer::closedloop
  LABELS acceptance
  TIMEOUT 900)
