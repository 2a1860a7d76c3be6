# MCAP recording and replay over the real system (label integration; docs/spy.md "Record",
# "Play"): dozer-sim, dozer-control, dozer-mapping and dozer-spy in private network namespaces;
# the files are read by an independent reader from the npm registry (node, @mcap/core), which
# node/setup.sh installs into build/node-mcap on the first run.
if(NOT (TARGET dozer_itest_harness AND TARGET dozer-sim AND TARGET dozer-control AND TARGET dozer-mapping
        AND TARGET dozer-spy AND TARGET dozer-remap AND TARGET dozer::maptile_msg))
  return()
endif()

dozer_add_test(NAME integration_record_test SOURCES record_itest.cpp
  DEPS dozer_itest_harness dozer::mcap dozer::maptile_msg dozer::idl LABELS integration TIMEOUT 420)
target_include_directories(integration_record_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(integration_record_test dozer-mapping dozer-control dozer-sim dozer-spy dozer-remap)
