# Interop with Cyclone DDS (issue 14, label interop): Debian's Cyclone DDS 0.10 peers, built here
# from the project's IDL with Debian's idlc, against dozer-mapping in a private network
# namespace. See docs/interop.md.
find_package(CycloneDDS QUIET CONFIG)
find_program(CYCLONE_IDLC idlc)
if(NOT (TARGET dozer_itest_harness AND TARGET dozer-mapping AND TARGET dozer::maptile))
  return()
endif()
if(NOT CycloneDDS_FOUND OR NOT CYCLONE_IDLC)
  # Not skipped silently: the test exists and says what is missing.
  message(WARNING "Cyclone DDS (cyclonedds-dev, cyclonedds-tools) not found: interop_test fails; "
                  "run deploy/install-deps.sh")
  add_test(NAME interop_test COMMAND ${CMAKE_COMMAND} -E echo
           "Cyclone DDS not installed (cyclonedds-dev cyclonedds-tools; deploy/install-deps.sh)")
  set_tests_properties(interop_test PROPERTIES LABELS interop WILL_FAIL TRUE)
  return()
endif()

# The IDL of the types the Cyclone peers use (with what they include), compiled by idlc.
# -f case-sensitive: PointField's constants INT8, UINT8, ... would otherwise collide with the
# IDL 4 keywords int8, uint8 (idlc matches keywords case-insensitively); -x final: the default
# for structs without an annotation, stated (dozer's own types say @final).
set(cyclone_idl
  builtin_interfaces/msg/Time.idl std_msgs/msg/Header.idl geometry_msgs/msg/Point.idl
  geometry_msgs/msg/Quaternion.idl geometry_msgs/msg/Pose.idl geometry_msgs/msg/Vector3.idl
  sensor_msgs/msg/PointField.idl sensor_msgs/msg/PointCloud2.idl dozer_msgs/msg/VehicleState.idl
  dozer_msgs/msg/MapTile.idl dozer_msgs/msg/NominalPath.idl)
set(idl_root "${PROJECT_SOURCE_DIR}/idl")
set(cyclone_gen "${CMAKE_CURRENT_BINARY_DIR}/cyclone_gen")
set(cyclone_sources "")
set(all_idl "")
foreach(idl IN LISTS cyclone_idl)
  list(APPEND all_idl "${idl_root}/${idl}")
endforeach()
foreach(idl IN LISTS cyclone_idl)
  get_filename_component(rel_dir "${idl}" DIRECTORY)
  get_filename_component(name "${idl}" NAME_WE)
  set(out "${cyclone_gen}/${rel_dir}")
  add_custom_command(
    OUTPUT "${out}/${name}.c" "${out}/${name}.h"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${out}"
    COMMAND ${CYCLONE_IDLC} -f case-sensitive -x final -I "${idl_root}" -o "${out}" "${idl_root}/${idl}"
    DEPENDS ${all_idl}
    COMMENT "idlc ${idl}"
    VERBATIM)
  list(APPEND cyclone_sources "${out}/${name}.c")
endforeach()
add_library(dozer_cyclone_types STATIC ${cyclone_sources})
target_include_directories(dozer_cyclone_types PUBLIC "${cyclone_gen}")
target_link_libraries(dozer_cyclone_types PUBLIC CycloneDDS::ddsc)
target_compile_options(dozer_cyclone_types PRIVATE -w)  # generated

foreach(peer cyclone_listen cyclone_cloud)
  add_executable(${peer} ${peer}.c)
  target_link_libraries(${peer} PRIVATE dozer_cyclone_types m)
  target_compile_options(${peer} PRIVATE -Wall -Wextra -Werror
                         $<$<C_COMPILER_ID:GNU>:-Wno-discarded-qualifiers>
                         $<$<C_COMPILER_ID:Clang>:-Wno-incompatible-pointer-types-discards-qualifiers>)
  set_target_properties(${peer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
endforeach()

dozer_add_test(NAME interop_test SOURCES interop_test.cpp DEPS dozer_itest_harness dozer::maptile
  LABELS interop TIMEOUT 120)
target_include_directories(interop_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
target_compile_definitions(interop_test PRIVATE
  CYCLONE_LISTEN="$<TARGET_FILE:cyclone_listen>" CYCLONE_CLOUD="$<TARGET_FILE:cyclone_cloud>")
add_dependencies(interop_test cyclone_listen cyclone_cloud dozer-mapping dozer-spy)
