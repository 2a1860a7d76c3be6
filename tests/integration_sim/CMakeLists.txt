# dozer-sim over DDS, the CAN tunnel and NMEA/UDP, in private network namespaces (needs root and
# iproute2, like tests/integration, whose harness library this links). See docs/simulator.md.
if(NOT (TARGET dozer-sim AND TARGET dozer_itest_harness))
  return()
endif()

# The control side's stand-in: receives every stream in the namespace, decodes it with
# common/can and common/nmea, sends valve commands, prints a JSON summary.
add_executable(sim_probe sim_probe.cpp)
target_link_libraries(sim_probe PRIVATE dozer::can dozer::nmea dozer::dds dozer::idl)
set_target_properties(sim_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
dozer_warnings(sim_probe)

dozer_add_test(NAME integration_sim_test
  SOURCES sim_streams_test.cpp
  DEPS dozer_itest_harness
  LABELS integration
  TIMEOUT 90)
target_compile_definitions(integration_sim_test PRIVATE SIM_PROBE="$<TARGET_FILE:sim_probe>")
# dozer_itest.hpp (where the executables are, how services start) sits beside the harness.
target_include_directories(integration_sim_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(integration_sim_test dozer-sim sim_probe)
# tests/integration's nothing-leaves-loopback check runs dozer-sim too.
if(TARGET integration_test)
  add_dependencies(integration_test dozer-sim)
endif()

# dozer-sim --candump read by independent tools (python-can, canmatrix with the project's DBC),
# signals checked against the simulator's ground truth.
add_test(NAME sim_candump_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/candump_test.py $<TARGET_FILE:dozer-sim>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(sim_candump_test PROPERTIES LABELS integration TIMEOUT 120)
