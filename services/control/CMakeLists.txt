add_subdirectory(core)
add_subdirectory(rt)
dozer_add_executable(NAME dozer-control SOURCES main.cpp DEPS dozer::service dozer::control_rt COMPONENT control)
add_subdirectory(bench)
