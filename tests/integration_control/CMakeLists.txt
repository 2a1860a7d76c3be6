# dozer-control integration test: the service over the CAN tunnel and NMEA against a machine
# stand-in, in a private network namespace (needs root and iproute2; docs/control.md "Service").
if(NOT TARGET dozer_itest_harness OR NOT TARGET dozer-control)
  return()
endif()

# Plays dozer-sim's protocol side (CAN tunnel, NMEA, DDS operator command and readers).
add_executable(control_itest_machine machine.cpp)
target_link_libraries(control_itest_machine PRIVATE dozer::can dozer::nmea dozer::rt dozer::dds
                      dozer::idl dozer::control_core dozer::geometry dozer::maptile_msg dozer::spline_msg)
dozer_warnings(control_itest_machine)

dozer_add_test(NAME integration_control_test
  SOURCES control_itest.cpp
  DEPS dozer_itest_harness
  LABELS integration
  TIMEOUT 90)
target_include_directories(integration_control_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(integration_control_test PRIVATE
  CONTROL_ITEST_MACHINE="$<TARGET_FILE:control_itest_machine>")
add_dependencies(integration_control_test dozer-control control_itest_machine)

# The real dozer-sim (flat, real time) in place of the stand-in: STANDBY, AUTO on the scenario's
# engage, valve frames accepted by the sim at the cycle rate, loop timing published and printed.
if(TARGET dozer-sim AND TARGET dozer-spy)
  dozer_add_test(NAME integration_control_sim_test
    SOURCES sim_control_itest.cpp
    DEPS dozer_itest_harness
    LABELS integration
    TIMEOUT 90)
  target_include_directories(integration_control_sim_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  add_dependencies(integration_control_sim_test dozer-control dozer-sim dozer-spy)
endif()
