# dozer-sim: the simulated plant (core library, no I/O), its YAML config reader, sensors,
# and (later) the real-time executable and the in-process runner.

dozer_add_library(NAME sim_plant
  SOURCES src/terrain.cpp src/silhouette.cpp src/validate.cpp src/models.cpp src/plant.cpp
  DEPS Eigen3::Eigen)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sensors/CMakeLists.txt)
  add_subdirectory(sensors)
endif()
