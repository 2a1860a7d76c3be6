# dozer-mapping: lidar → Bayesian elevation map → nominal path (DESIGN §6).
find_package(octomap REQUIRED)

# Core (no DDS, no file I/O): Eigen + OctoMap.
dozer_add_library(NAME mapping_core
  SOURCES core/src/params.cpp core/src/pose_history.cpp core/src/elevation_map.cpp
          core/src/integrator.cpp core/src/nominal_path.cpp core/src/obstacles.cpp
          core/src/machine_model.cpp
  DEPS Eigen3::Eigen dozer::spline dozer::machine
  PRIVATE_DEPS ${OCTOMAP_LIBRARIES}
  TESTS core/test/elevation_map_test.cpp core/test/integrator_test.cpp core/test/integrator_parity_test.cpp
        core/test/pose_history_test.cpp
        core/test/nominal_path_test.cpp core/test/obstacles_test.cpp core/test/machine_model_test.cpp)
target_include_directories(dozer_mapping_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_include_directories(dozer_mapping_core SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
# The integrator's fast loop equals its reference loop bit for bit only if neither has its
# multiply-adds contracted (GCC contracts by default where the target has FMA, e.g. arm64).
set_source_files_properties(core/src/integrator.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# As-built surface (map + the blade edge's path, dust left out) and volumes per pass (issue 16).
dozer_add_library(NAME mapping_survey
  SOURCES core/src/as_built.cpp core/src/volumes.cpp
  DEPS dozer::mapping_core
  TESTS core/test/as_built_test.cpp core/test/volumes_test.cpp)

# sensor_msgs PointCloud2 → the core's SoA cloud.
dozer_add_library(NAME mapping_cloud_msg
  SOURCES core/msg/cloud_msg.cpp
  DEPS dozer::mapping_core dozer::idl
  TESTS core/test/cloud_msg_test.cpp)

# YAML reading of the core's parameters (config/mapping.yaml `mapping:`).
dozer_add_library(NAME mapping_config
  SOURCES core/config/config.cpp
  DEPS dozer::mapping_core dozer::config
  TESTS core/test/config_test.cpp)

# File-backed TileStore (map persistence) with the common/maptile codec.
dozer_add_library(NAME mapping_store
  SOURCES store/src/file_store.cpp
  DEPS dozer::mapping_core
  PRIVATE_DEPS dozer::maptile
  TESTS store/test/file_store_test.cpp)
target_include_directories(dozer_mapping_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/store/include)

# PointCloud2 → pcl::PointCloud → PCL self/range filters (the service's intake path).
# PCL stays private: only pcl/src includes it.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)
dozer_add_library(NAME mapping_pcl
  SOURCES pcl/src/pcl_filter.cpp
  DEPS dozer::mapping_cloud_msg
  PRIVATE_DEPS ${PCL_LIBRARIES})
target_include_directories(dozer_mapping_pcl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/pcl/include)
target_include_directories(dozer_mapping_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(dozer_mapping_pcl PRIVATE ${PCL_DEFINITIONS})

# The service without the shell: pipeline (filter → integrate → tiles → path → store) and the
# DDS wiring with its worker thread; main.cpp only starts it.
dozer_add_library(NAME mapping_service
  SOURCES app/src/service_config.cpp app/src/pipeline.cpp app/src/service.cpp app/src/design_publisher.cpp
  DEPS dozer::mapping_core dozer::mapping_survey dozer::mapping_config dozer::mapping_cloud_msg dozer::mapping_pcl
       dozer::mapping_store dozer::maptile_msg dozer::spline_msg dozer::service dozer::dds
       dozer::machine_config dozer::geometry dozer::rt dozer::design dozer::design_io dozer::design_msg Threads::Threads)
target_include_directories(dozer_mapping_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app/include)

dozer_add_executable(NAME dozer-mapping SOURCES main.cpp DEPS dozer::mapping_service
  COMPONENT mapping)

# In-process tests with the simulator's plant and lidar (ground-truth labels). services/sim is
# added after this folder, so the test is defined at the end of the top-level configure.
set(DOZER_MAPPING_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
function(dozer_mapping_sim_test)
  if(TARGET dozer::sim_sensors AND TARGET dozer::sim_lidar_msg AND TARGET dozer::sim_config)
    dozer_add_test(NAME mapping_sim_test
      SOURCES ${DOZER_MAPPING_DIR}/test/pcl_filter_test.cpp ${DOZER_MAPPING_DIR}/test/pipeline_test.cpp
              ${DOZER_MAPPING_DIR}/test/sim_mapping_test.cpp
      DEPS dozer::mapping_service dozer::sim_sensors dozer::sim_lidar_msg dozer::sim_config
      TIMEOUT 120)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL dozer_mapping_sim_test)

dozer_add_benchmark(NAME bench_mapping SOURCES bench/bench_mapping.cpp bench/bench_lidar128.cpp
  DEPS dozer::mapping_core dozer::mapping_service dozer::maptile ${OCTOMAP_LIBRARIES})
target_include_directories(bench_mapping SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
