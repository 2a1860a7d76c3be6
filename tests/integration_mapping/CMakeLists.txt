# dozer-mapping over DDS (label integration): the simulator's plant and lidar published by a
# small feeder, dozer-mapping, dozer-spy; reuses the harness of tests/integration.
if(NOT (TARGET dozer_itest_harness AND TARGET dozer::sim_lidar_msg AND TARGET dozer::sim_config
        AND TARGET dozer::dds))
  return()
endif()

dozer_add_executable(NAME itest_mapping_feeder SOURCES feeder.cpp
  DEPS dozer::sim_plant dozer::sim_config dozer::sim_sensors dozer::sim_lidar_msg dozer::dds dozer::idl
       CLI11::CLI11)
set_target_properties(itest_mapping_feeder PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

dozer_add_test(NAME integration_mapping_test SOURCES mapping_itest.cpp DEPS dozer_itest_harness
  LABELS integration TIMEOUT 120)
target_include_directories(integration_mapping_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
foreach(exe dozer-mapping dozer-spy itest_mapping_feeder)
  if(TARGET ${exe})
    add_dependencies(integration_mapping_test ${exe})
  endif()
endforeach()
