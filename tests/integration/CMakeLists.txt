# Integration tests: real dozer processes over DDS, each test inside private network namespaces
# it creates (needs root and iproute2). See docs/testing.md.
add_library(dozer_itest_harness STATIC harness/process.cpp harness/netns.cpp harness/json.cpp
            harness/spy_json.cpp)
target_include_directories(dozer_itest_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/harness)
target_link_libraries(dozer_itest_harness PUBLIC GTest::gtest Threads::Threads)
dozer_warnings(dozer_itest_harness)

# The JSON reader needs nothing from the system: a unit test.
dozer_add_test(NAME itest_json_test SOURCES harness/json_test.cpp DEPS dozer_itest_harness)

# Every test here starts processes in fresh namespaces; each is a few seconds long.
dozer_add_test(NAME integration_test
  SOURCES harness/harness_test.cpp
          discovery_test.cpp
          liveliness_test.cpp
          spy_test.cpp
          bad_input_test.cpp
          loopback_only_test.cpp
  DEPS dozer_itest_harness
  LABELS integration
  TIMEOUT 60)
# Building the tests builds what they run.
foreach(exe dozer-mapping dozer-control dozer-spy)
  if(TARGET ${exe})
    add_dependencies(integration_test ${exe})
  endif()
endforeach()

# deploy/systemd units checked by systemd-analyze verify and security --offline (no root, no
# running systemd needed).
dozer_add_test(NAME systemd_units_test SOURCES systemd_units_test.cpp DEPS dozer_itest_harness
  LABELS deploy integration TIMEOUT 60)
foreach(exe dozer-mapping dozer-control)
  if(TARGET ${exe})
    add_dependencies(systemd_units_test ${exe})
  endif()
endforeach()
