dozer_add_library(NAME service
  SOURCES src/shell.cpp src/health.cpp
  DEPS dozer::dds dozer::config dozer::log CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD
  TESTS test/health_test.cpp)
