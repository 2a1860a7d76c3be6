# dozer-sim: the simulated plant (core library, no I/O), its YAML config reader, sensors,
# and (later) the real-time executable and the in-process runner.

# Plant core: Eigen + the machine description and geometry; no DDS, CAN, files or clocks.
dozer_add_library(NAME sim_plant
  SOURCES src/terrain.cpp src/silhouette.cpp src/scenario.cpp src/validate.cpp src/models.cpp src/plant.cpp src/plant_worksite.cpp src/route.cpp
  DEPS Eigen3::Eigen dozer::machine dozer::geometry dozer::time
  TESTS test/models_test.cpp test/terrain_test.cpp test/plant_test.cpp
        test/features_test.cpp test/multipass_test.cpp test/worksite_test.cpp)

# Machine and scenario YAML (dozer::config) — the plant core's file boundary.
if(TARGET dozer::config)
  dozer_add_library(NAME sim_config
    SOURCES src/sim_config.cpp
    DEPS dozer::sim_plant dozer::config dozer::machine_config dozer::design_io yaml-cpp
    TESTS test/scenario_test.cpp)
endif()

# bench_sim: plant stepping (bench/bench_plant.cpp); the lidar case is appended by listing its
# source in DOZER_SIM_BENCH_SOURCES from sensors/ (set before this point is not needed: the
# sensors CMakeLists may call target_sources(bench_sim ...) since it is added below).
if(TARGET dozer::sim_config)
  dozer_add_benchmark(NAME bench_sim SOURCES bench/bench_plant.cpp
                      DEPS dozer::sim_plant dozer::sim_config)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sensors/CMakeLists.txt)
  add_subdirectory(sensors)
endif()
add_subdirectory(app)
