# bench_control: the whole control step and the EKF predict / update, on one core.
dozer_add_benchmark(NAME bench_control SOURCES bench_control.cpp DEPS dozer::control_core)
target_include_directories(bench_control PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../core/test)
