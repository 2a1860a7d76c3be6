add_subdirectory(core)
dozer_add_executable(NAME dozer-control SOURCES main.cpp DEPS dozer::service dozer::control_core COMPONENT control)
add_subdirectory(bench)
