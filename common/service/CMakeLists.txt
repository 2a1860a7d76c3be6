# DOZER_SYSCONFDIR: where installed services find their default config (dozer/service/paths.hpp);
# deploy/ installs config/*.yaml there.
set(DOZER_SYSCONFDIR "/etc/dozer" CACHE PATH "Installed system config directory of dozer")

dozer_add_library(NAME service
  SOURCES src/shell.cpp src/health.cpp src/paths.cpp src/machine.cpp
  DEPS dozer::dds dozer::config dozer::machine_config dozer::log CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD
  TESTS test/health_test.cpp test/paths_test.cpp test/shell_test.cpp test/machine_test.cpp)
target_compile_definitions(dozer_service PRIVATE DOZER_SYSCONFDIR="${DOZER_SYSCONFDIR}")
