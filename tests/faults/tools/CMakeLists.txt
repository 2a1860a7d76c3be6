# Tools the fault tests start as separate processes (build/bin/), never installed:
#   fault_forge_operator  a second DDS participant publishing OperatorCommand as told
#   fault_forge_map       a second DDS participant publishing forged MapTile / NominalPath
#   fault_proxy           a UDP proxy on the CAN tunnel and NMEA that drops, freezes, corrupts,
#                         replays or delays chosen frame ids / sentences
# One add_executable block per tool below.

add_executable(fault_proxy fault_proxy.cpp)
target_link_libraries(fault_proxy PRIVATE dozer::can)
dozer_warnings(fault_proxy)
