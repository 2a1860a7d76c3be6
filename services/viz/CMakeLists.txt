# dozer-viz (docs/visualization.md): dozer's topics as standard ROS 2 / Foxglove types for viewers.
dozer_add_library(NAME viz
  SOURCES src/convert.cpp src/config.cpp
  DEPS dozer::idl dozer::dds dozer::maptile_msg dozer::spline_msg dozer::machine_config dozer::service Eigen3::Eigen
  TESTS test/convert_test.cpp)
dozer_add_executable(NAME dozer-viz SOURCES main.cpp DEPS dozer::viz dozer::service COMPONENT tools)
