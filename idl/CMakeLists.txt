# Every DDS type of DESIGN §5, generated at build time by fastddsgen into one target.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(DOZER_IDL_FILES
  builtin_interfaces/msg/Time.idl
  std_msgs/msg/Header.idl
  geometry_msgs/msg/Vector3.idl
  geometry_msgs/msg/Point.idl
  geometry_msgs/msg/Quaternion.idl
  geometry_msgs/msg/Pose.idl
  sensor_msgs/msg/PointField.idl
  sensor_msgs/msg/PointCloud2.idl
  dozer_msgs/msg/Health.idl
  dozer_msgs/msg/VehicleState.idl
  dozer_msgs/msg/MapTile.idl
  dozer_msgs/msg/NominalPath.idl
  dozer_msgs/msg/ControlStatus.idl
  dozer_msgs/msg/OperatorCommand.idl
  dozer_msgs/msg/DesignSurface.idl
  # Standard ROS 2 / Foxglove types dozer-viz publishes for the ecosystem's viewers.
  geometry_msgs/msg/Transform.idl
  geometry_msgs/msg/TransformStamped.idl
  geometry_msgs/msg/PoseStamped.idl
  geometry_msgs/msg/Point32.idl
  geometry_msgs/msg/Polygon.idl
  geometry_msgs/msg/PolygonStamped.idl
  tf2_msgs/msg/TFMessage.idl
  nav_msgs/msg/Path.idl
  diagnostic_msgs/msg/KeyValue.idl
  diagnostic_msgs/msg/DiagnosticStatus.idl
  diagnostic_msgs/msg/DiagnosticArray.idl
  foxglove_msgs/msg/Vector2.idl
  foxglove_msgs/msg/PackedElementField.idl
  foxglove_msgs/msg/Grid.idl)

set(gen_root "${CMAKE_CURRENT_BINARY_DIR}/gen")
set(all_idl "")
foreach(idl IN LISTS DOZER_IDL_FILES)
  list(APPEND all_idl "${CMAKE_CURRENT_SOURCE_DIR}/${idl}")
endforeach()

set(gen_sources "")
set(type_object_registrations "")
foreach(idl IN LISTS DOZER_IDL_FILES)
  get_filename_component(rel_dir "${idl}" DIRECTORY)
  get_filename_component(name "${idl}" NAME_WE)
  set(outputs "")
  foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx TypeObject.h TypeObject.cxx)
    list(APPEND outputs "${gen_root}/${rel_dir}/${name}${suffix}")
  endforeach()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL_ROOT=${CMAKE_CURRENT_SOURCE_DIR}
            -DIDL_REL=${idl} -DOUT_ROOT=${gen_root}
            -P ${PROJECT_SOURCE_DIR}/common/cmake/fastddsgen_one.cmake
    DEPENDS ${all_idl} ${PROJECT_SOURCE_DIR}/common/cmake/fastddsgen_one.cmake
    COMMENT "fastddsgen ${idl}"
    VERBATIM)
  list(APPEND gen_sources ${outputs})
  string(APPEND type_object_registrations "    register${name}Types();\n")
  # Alias under the ROS 2 type name the topics use, so writers announce type information.
  string(REPLACE "/" "::" ns "${rel_dir}")
  string(APPEND type_object_registrations
    "    alias(\"${ns}::dds_::${name}_\", ${ns}::Get${name}Identifier(true), ${ns}::Get${name}Object(true));\n"
    "    alias(\"${ns}::dds_::${name}_\", ${ns}::Get${name}Identifier(false), ${ns}::Get${name}Object(false));\n")
  string(APPEND type_object_includes "#include \"${rel_dir}/${name}TypeObject.h\"\n")
endforeach()

# One function that registers every TypeObject with the factory, so a process can announce
# type information for all our types (dozer-spy decodes samples from it).
configure_file(register_types.cpp.in "${gen_root}/dozer_msgs/register_all_types.cpp" @ONLY)

add_library(dozer_idl STATIC ${gen_sources} "${gen_root}/dozer_msgs/register_all_types.cpp")
add_library(dozer::idl ALIAS dozer_idl)
target_include_directories(dozer_idl SYSTEM PUBLIC "${gen_root}" "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(dozer_idl PUBLIC fastrtps fastcdr)
set_target_properties(dozer_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Generated code is not ours: no warnings-as-errors, quiet warnings.
target_compile_options(dozer_idl PRIVATE -w)
# clang 14 in C++20 finds `uint8_t == Cdr::Endianness` in fastcdr's templates ambiguous with
# the reversed form of Fast DDS's operator==(T, const ReturnCode_t&) (TypesBase.h); the
# generated sources are C++17 code, so they are compiled as such there.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set_target_properties(dozer_idl PROPERTIES CXX_STANDARD 17)
endif()

dozer_add_test(NAME idl_test SOURCES test/idl_test.cpp DEPS dozer::idl)
