# The real system over DDS (label integration): dozer-sim (gentle, real time), dozer-control
# (VehicleState from the sim's CAN and NMEA), dozer-mapping and dozer-spy, in a private network
# namespace; reuses the harness of tests/integration.
if(NOT (TARGET dozer_itest_harness AND TARGET dozer-sim AND TARGET dozer-control AND TARGET dozer-mapping
        AND TARGET dozer-spy))
  return()
endif()

dozer_add_test(NAME integration_mapping_test SOURCES mapping_itest.cpp DEPS dozer_itest_harness
  LABELS integration TIMEOUT 90)
target_include_directories(integration_mapping_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(integration_mapping_test dozer-mapping dozer-control dozer-sim dozer-spy)
