# dozer::config — YAML config files into validated plain structs (yaml-cpp).
dozer_add_library(
  NAME config
  SOURCES src/config.cpp
  DEPS yaml-cpp Eigen3::Eigen
  TESTS test/config_test.cpp test/overlay_test.cpp
)
