# dozer-mapping: lidar → Bayesian elevation map → nominal path (DESIGN §6).
find_package(octomap REQUIRED)

# Core (no DDS, no file I/O): Eigen + OctoMap.
dozer_add_library(NAME mapping_core
  SOURCES core/src/params.cpp core/src/pose_history.cpp core/src/elevation_map.cpp
          core/src/integrator.cpp core/src/nominal_path.cpp core/src/obstacles.cpp
  DEPS Eigen3::Eigen dozer::spline
  PRIVATE_DEPS ${OCTOMAP_LIBRARIES}
  TESTS core/test/elevation_map_test.cpp core/test/integrator_test.cpp
        core/test/nominal_path_test.cpp core/test/obstacles_test.cpp)
target_include_directories(dozer_mapping_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_include_directories(dozer_mapping_core SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# sensor_msgs PointCloud2 → the core's SoA cloud.
dozer_add_library(NAME mapping_cloud_msg
  SOURCES core/msg/cloud_msg.cpp
  DEPS dozer::mapping_core dozer::idl
  TESTS core/test/cloud_msg_test.cpp)

# YAML reading of the core's parameters (config/mapping.yaml `mapping:`).
dozer_add_library(NAME mapping_config
  SOURCES core/config/config.cpp
  DEPS dozer::mapping_core dozer::config
  TESTS core/test/config_test.cpp
  TEST_DEPS dozer::service)

dozer_add_executable(NAME dozer-mapping SOURCES main.cpp DEPS dozer::service dozer::mapping_config
  COMPONENT mapping)

dozer_add_benchmark(NAME bench_mapping SOURCES bench/bench_mapping.cpp
  DEPS dozer::mapping_core dozer::maptile ${OCTOMAP_LIBRARIES})
target_include_directories(bench_mapping SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
