# Tools the fault tests start as separate processes (build/bin/), never installed:
#   fault_forge_operator  a second DDS participant publishing OperatorCommand as told
#   fault_forge_map       a second DDS participant publishing forged MapTile / NominalPath
#   fault_proxy           a UDP proxy on the CAN tunnel and NMEA that drops, freezes, corrupts,
#                         replays or delays chosen frame ids / sentences
# One add_executable block per tool below.
add_executable(fault_forge_map forge_map.cpp)
target_link_libraries(fault_forge_map PRIVATE dozer::dds dozer::idl dozer::maptile_msg dozer::spline_msg)
dozer_warnings(fault_forge_map)
add_executable(fault_forge_operator forge_operator.cpp)
target_link_libraries(fault_forge_operator PRIVATE dozer::dds dozer::idl)
dozer_warnings(fault_forge_operator)

# fault_forge_state: forged VehicleState (future stamp, NaN pose, localization not OK, huge
# covariance) from a second participant (the mapping cases of mapping_test.cpp).
add_executable(fault_forge_state fault_forge_state.cpp)
target_link_libraries(fault_forge_state PRIVATE dozer::dds dozer::idl)
set_target_properties(fault_forge_state PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
dozer_warnings(fault_forge_state)

add_executable(fault_proxy fault_proxy.cpp)
target_link_libraries(fault_proxy PRIVATE dozer::can)
dozer_warnings(fault_proxy)
