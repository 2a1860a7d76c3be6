# dozer::machine — the machine description (body, tracks, linkage, valve, HST, blade, sensor
# mounts, self-filter envelope, geodetic origin) that the simulator, dozer-control and
# dozer-mapping all take from config/machine/*.yaml. Eigen + dozer::geometry only, so the cores
# can take it; dozer::machine_config reads it from YAML (the shells' boundary).
dozer_add_library(
  NAME machine
  SOURCES src/machine.cpp
  DEPS Eigen3::Eigen dozer::geometry
)
dozer_add_library(
  NAME machine_config
  SOURCES src/machine_config.cpp
  DEPS dozer::machine dozer::config yaml-cpp
  TESTS test/machine_config_test.cpp
)
