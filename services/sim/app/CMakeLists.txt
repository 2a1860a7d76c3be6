# dozer::sim_runner — plant + sensors + encoders + valve driver as one steppable object (the
# in-process mode, deterministic for a seed), and dozer-sim, the real-time shell around it.
#   runner.cpp       the stepping core (plant → sensors → sink, valve driver, operator script)
#   bus_encoder.cpp  sensor samples → CAN frames of config/can/dozer.dbc and NMEA sentences
#   open_loop.cpp    the --open-loop valve script
#   truth_log.cpp    ground truth: truth.csv, profile_before/after.csv, meta.json
#   lidar_worker.cpp the lidar on its own thread (LidarMode::kWorker, real time)
#   lidar_thread.cpp the lidar on its own thread, deterministic (LidarMode::kThreaded, in-process)
if(NOT (TARGET dozer::sim_config AND TARGET dozer::sim_sensors_config AND TARGET dozer::can
        AND TARGET dozer::nmea))
  return()
endif()

dozer_add_library(NAME sim_runner
  SOURCES src/runner.cpp src/bus_encoder.cpp src/open_loop.cpp src/truth_log.cpp src/lidar_worker.cpp
          src/lidar_thread.cpp
  DEPS dozer::sim_plant dozer::sim_config dozer::sim_sensors dozer::sim_sensors_config dozer::can
       dozer::nmea Threads::Threads
  TESTS test/runner_test.cpp test/bus_encoder_test.cpp)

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

# The runner (plant + sensors, lidar off / inline / threaded) as cases of bench_sim (defined in
# services/sim/CMakeLists.txt before this folder is added).
if(TARGET bench_sim)
  target_sources(bench_sim PRIVATE bench/bench_runner.cpp)
  target_link_libraries(bench_sim PRIVATE dozer::sim_runner)
endif()
