# Evicted map tiles leave the DDS history (issue 4): the mapping service's TilePublisher with real
# Fast DDS participants on the loopback profile, in this process (no namespaces, no root).
if(TARGET dozer::mapping_service)
  dozer_add_test(NAME tile_eviction_test SOURCES tile_eviction_test.cpp DEPS dozer::mapping_service
    TIMEOUT 60)
  # The cut/fill twin of each map tile with a design (issue 16 item 3): TilePublisher with real
  # Fast DDS participants on the loopback profile, on a DDS domain each test process holds alone.
  dozer_add_test(NAME cut_fill_test SOURCES cut_fill_test.cpp DEPS dozer::mapping_service TIMEOUT 60)
endif()

# The in-process mapper and dozer-mapping give the same tiles and paths for the same recorded
# input (issue 11, label integration): a real dozer-mapping on the loopback profile, fed by Fast
# DDS writers in this process, against a MappingPipeline fed the same messages.
if(TARGET dozer_itest_harness AND TARGET dozer-mapping AND TARGET dozer::mapping_service AND TARGET dozer::sim_runner
   AND TARGET dozer::sim_lidar_msg)
  dozer_add_test(NAME mapper_parity_test SOURCES mapper_parity_test.cpp
    DEPS dozer_itest_harness dozer::mapping_service dozer::sim_runner dozer::sim_lidar_msg LABELS integration
    TIMEOUT 90)
  target_include_directories(mapper_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  add_dependencies(mapper_parity_test dozer-mapping)
endif()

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

# The design surface through the real processes (issue 16, label integration): a LandXML file the
# test writes goes to dozer-mapping, dozer-control takes and follows it while dozer-sim drives
# design_pad_gentle in real time, the cut/fill tiles twin the map tiles; a malformed file stops
# dozer-mapping with the file, line and element.
dozer_add_test(NAME integration_design_test SOURCES design_itest.cpp DEPS dozer_itest_harness
  LABELS integration TIMEOUT 120)
target_include_directories(integration_design_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(integration_design_test dozer-mapping dozer-control dozer-sim dozer-spy)
