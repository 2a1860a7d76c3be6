# dozer::sim_sensors — the simulator's sensor models (no I/O): noise processes, IMU, lift joint,
# track rpm, HST pressure, joystick, RTK-GNSS, YVT-35LX lidar ray casting.
# dozer::sim_lidar_msg — packs a lidar frame into sensor_msgs::msg::PointCloud2 (DDS types).
# dozer::sim_sensors_config — reads the scenario's `sensors:` section (dozer::config).

dozer_add_library(NAME sim_sensors
  SOURCES src/noise.cpp src/scan_pattern.cpp src/gnss.cpp src/imu.cpp src/machine_sensors.cpp
          src/raycast.cpp src/lidar.cpp src/suite.cpp
  DEPS dozer::sim_plant dozer::geometry Eigen3::Eigen
  TESTS test/noise_test.cpp test/scan_pattern_test.cpp test/gnss_test.cpp test/imu_test.cpp
        test/machine_sensors_test.cpp test/raycast_test.cpp test/lidar_test.cpp test/suite_test.cpp)

if(TARGET dozer::idl)
  dozer_add_library(NAME sim_lidar_msg
    SOURCES src/lidar_msg.cpp
    DEPS dozer::sim_sensors dozer::idl
    TESTS test/lidar_msg_test.cpp)
endif()

if(TARGET dozer::config)
  dozer_add_library(NAME sim_sensors_config
    SOURCES src/sensors_config.cpp
    DEPS dozer::sim_sensors dozer::config yaml-cpp
    TESTS test/sensors_config_test.cpp)
  if(TARGET dozer::sim_config)
    # Also checks the `sensors:` section of every shipped scenario.
    target_link_libraries(sim_sensors_config_test PRIVATE dozer::sim_config)
    target_compile_definitions(sim_sensors_config_test PRIVATE DOZER_HAVE_SIM_CONFIG)
  endif()
endif()

dozer_add_benchmark(NAME bench_sim_lidar SOURCES bench/bench_sim_lidar.cpp DEPS dozer::sim_sensors)

# The whole in-process gentle pass with the lidar, as a case of bench_sim (defined in
# services/sim/CMakeLists.txt before this folder is added).
if(TARGET bench_sim)
  target_sources(bench_sim PRIVATE bench/bench_gentle_lidar.cpp)
  target_link_libraries(bench_sim PRIVATE dozer::sim_sensors)
endif()
