# bench_control: the whole control step on the live loop's inputs (the gentle scenario run
# in-process once, dozer::closedloop) and the EKF predict / update, on one core.
dozer_add_benchmark(NAME bench_control SOURCES bench_control.cpp DEPS dozer::control_core dozer::closedloop)
