# dozer-viz as a process on the loopback profile, fed and read by Fast DDS endpoints of the test.
if(NOT (TARGET dozer_itest_harness AND TARGET dozer-viz))
  return()
endif()
dozer_add_test(NAME viz_itest SOURCES viz_test.cpp DEPS dozer_itest_harness dozer::maptile_msg dozer::dds dozer::idl
  LABELS integration TIMEOUT 60)
target_include_directories(viz_itest PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
add_dependencies(viz_itest dozer-viz)

# The shipped Foxglove layout names only topics dozer writes and fields their types have.
add_test(NAME foxglove_layout_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layout_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(foxglove_layout_test PROPERTIES LABELS unit TIMEOUT 30)
