add_subdirectory(mcap)

# The TypeObjects writers announce name nested structs without their modules ("Time"): the
# recorder's schemas take the modules from the project's IDL files (pkg/msg/File.idl), a table
# made here at configure time (docs/spy.md "Schema choice").
file(GLOB_RECURSE idl_files RELATIVE ${PROJECT_SOURCE_DIR}/idl ${PROJECT_SOURCE_DIR}/idl/*/msg/*.idl)
list(SORT idl_files)
set(known_types "")
foreach(f ${idl_files})
  string(REGEX REPLACE "^([^/]+)/msg/.*" "\\1" pkg "${f}")
  file(STRINGS ${PROJECT_SOURCE_DIR}/idl/${f} structs REGEX "^[ \t]*struct[ \t]+[A-Za-z0-9_]+")
  foreach(line ${structs})
    string(REGEX REPLACE "^[ \t]*struct[ \t]+([A-Za-z0-9_]+).*" "\\1" name "${line}")
    string(APPEND known_types "    {\"${name}\", \"${pkg}::msg\"},\n")
  endforeach()
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gen/known_types.inc CONTENT "${known_types}")

# dozer-spy: DDS diagnostics (docs/spy.md). The library decodes CDR from announced TypeObjects;
# the executable is a thin CLI over it.
dozer_add_library(NAME spy
  SOURCES src/type_model.cpp src/cdr_json.cpp src/type_object.cpp src/session.cpp src/commands.cpp
          src/ros2idl.cpp src/record.cpp src/play.cpp
  DEPS dozer::dds dozer::mcap fastrtps fastcdr
  PRIVATE_DEPS dozer::maptile
  TESTS test/cdr_json_test.cpp test/type_object_test.cpp test/ros2idl_test.cpp
  TEST_DEPS dozer::idl)
target_include_directories(dozer_spy PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)

# dozer-spy metrics: Health as Prometheus text (compiled-in Health type; the decoding of other
# topics stays generic).
dozer_add_library(NAME spy_metrics
  SOURCES src/metrics.cpp
  DEPS dozer::spy dozer::dds dozer::idl
  TESTS test/metrics_test.cpp)

dozer_add_executable(NAME dozer-spy SOURCES src/main.cpp DEPS dozer::spy dozer::spy_metrics CLI11::CLI11 COMPONENT tools)

# A real publisher of every dozer type that announces type information, run as a separate process
# by spy_echo_test: the spy fetches the announced types over TypeLookup (they win over its
# compiled-in ones).
add_executable(spy_test_publisher test/spy_test_publisher.cpp)
target_link_libraries(spy_test_publisher PRIVATE dozer::dds dozer::idl)
set_target_properties(spy_test_publisher PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
dozer_warnings(spy_test_publisher)

dozer_add_test(NAME spy_echo_test SOURCES test/spy_echo_test.cpp DEPS dozer::spy
               LABELS unit dds TIMEOUT 180)
target_compile_definitions(spy_echo_test PRIVATE
  SPY_TEST_PUBLISHER="$<TARGET_FILE:spy_test_publisher>" DOZER_SPY_EXE="$<TARGET_FILE:dozer-spy>")
add_dependencies(spy_echo_test spy_test_publisher dozer-spy)

# dozer-report (docs/report.md)
add_subdirectory(report)

# dozer-sweep (docs/results.md "Sweeps")
add_subdirectory(sweep)

# dozer-remap: the in-process mapper on an MCAP recording (docs/spy.md "Remap").
if(TARGET dozer::mapping_service)
  dozer_add_executable(NAME dozer-remap SOURCES src/remap_main.cpp
    DEPS dozer::mapping_service dozer::mcap dozer::idl CLI11::CLI11 COMPONENT tools)
endif()
