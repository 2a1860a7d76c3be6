# dozer::sim_runner — plant + sensors + encoders + valve driver as one steppable object (the
# in-process mode, deterministic for a seed), and dozer-sim, the real-time shell around it.
if(NOT (TARGET dozer::sim_config AND TARGET dozer::sim_sensors_config AND TARGET dozer::can
        AND TARGET dozer::nmea))
  return()
endif()

dozer_add_library(NAME sim_runner
  SOURCES src/runner.cpp
  DEPS dozer::sim_plant dozer::sim_config dozer::sim_sensors dozer::sim_sensors_config dozer::can
       dozer::nmea Threads::Threads
  TESTS test/runner_test.cpp)

# The simulator's messages on the DDS side (the operator station's command).
dozer_add_library(NAME sim_msg
  SOURCES src/operator_msg.cpp
  DEPS dozer::sim_runner dozer::idl dozer::dds)

if(TARGET dozer::service AND TARGET dozer::sim_lidar_msg AND TARGET dozer::rt)
  dozer_add_executable(NAME dozer-sim
    SOURCES main.cpp
    DEPS dozer::sim_runner dozer::sim_msg dozer::sim_lidar_msg dozer::service dozer::rt dozer::idl CLI11::CLI11
         dozer::closedloop
    COMPONENT tools)
endif()
