# The fault-injection matrix of issue 12 (ctest label `faults`; docs/reliability.md): the real
# processes in private network namespaces (needs root, iproute2, nftables), one fault per case.
# Each test records its cases (fault_report.hpp) in <build>/faults/; `make reliability` runs
# the label and regenerates the table of docs/reliability.md with faults_table. The longest
# cases carry the extra label `faults_long` (developers: ctest -L faults -LE faults_long).
# (tests/CMakeLists.txt adds tests/integration, which defines dozer_itest_harness, first.)

add_library(dozer_faults_report STATIC fault_report.cpp)
target_include_directories(dozer_faults_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dozer_faults_report PRIVATE DOZER_BINARY_DIR="${CMAKE_BINARY_DIR}")
dozer_warnings(dozer_faults_report)

add_executable(faults_table faults_table.cpp)
target_link_libraries(faults_table PRIVATE dozer_itest_harness)
dozer_warnings(faults_table)

dozer_add_test(NAME faults_report_test SOURCES fault_report_test.cpp DEPS dozer_faults_report dozer_itest_harness)

# dozer_add_fault_test(NAME x SOURCES ... [DEPS ...] [TIMEOUT s] [LONG]): a fault-matrix test
# (label `faults`, plus `faults_long` with LONG), run alone (real time), building every
# executable it starts.
function(dozer_add_fault_test)
  cmake_parse_arguments(A "LONG" "NAME;TIMEOUT" "SOURCES;DEPS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(labels faults)
  if(A_LONG)
    list(APPEND labels faults_long)
  endif()
  dozer_add_test(NAME ${A_NAME} SOURCES ${A_SOURCES}
                 DEPS dozer_faults_report dozer_itest_harness ${A_DEPS}
                 LABELS ${labels} TIMEOUT ${A_TIMEOUT} RUN_SERIAL)
  target_include_directories(${A_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  foreach(exe dozer-mapping dozer-control dozer-sim dozer-spy)
    if(TARGET ${exe})
      add_dependencies(${A_NAME} ${exe})
    endif()
  endforeach()
endfunction()

# Test tools (a second DDS participant that forges inputs, a fault proxy on the CAN tunnel and
# NMEA) live in tools/.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()

# The fault tests, one line each (keep in name order).
dozer_add_fault_test(NAME faults_link_loss_test SOURCES link_loss_test.cpp TIMEOUT 180)
dozer_add_fault_test(NAME faults_forge_map_test SOURCES forge_map_test.cpp TIMEOUT 400 LONG)
add_dependencies(faults_forge_map_test fault_forge_map)
dozer_add_fault_test(NAME faults_obstacle_test SOURCES obstacle_test.cpp TIMEOUT 180 LONG)
dozer_add_fault_test(NAME faults_engage_test SOURCES engage_test.cpp TIMEOUT 240)
if(TARGET fault_forge_operator)
  add_dependencies(faults_engage_test fault_forge_operator)
endif()
dozer_add_fault_test(NAME faults_mapping_test SOURCES mapping_test.cpp TIMEOUT 300 LONG)
add_dependencies(faults_mapping_test fault_forge_state)
dozer_add_fault_test(NAME faults_sensors_test SOURCES sensors_test.cpp TIMEOUT 400)
dozer_add_fault_test(NAME faults_sensors_values_test SOURCES sensors_test.cpp TIMEOUT 400)
foreach(t faults_sensors_test faults_sensors_values_test)
  add_dependencies(${t} fault_proxy)
endforeach()
target_compile_definitions(faults_sensors_test PRIVATE DOZER_SENSORS_PART=1)
target_compile_definitions(faults_sensors_values_test PRIVATE DOZER_SENSORS_PART=2)
