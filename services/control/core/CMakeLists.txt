dozer_add_library(
  NAME control_core
  SOURCES src/localization.cpp src/geodetic.cpp
  DEPS Eigen3::Eigen dozer::config
  PRIVATE_DEPS GeographicLib
  TESTS test/localization_test.cpp
)
