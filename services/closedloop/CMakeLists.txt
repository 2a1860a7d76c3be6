# dozer::closedloop — simulator, mapping core and control core composed in one process, faster
# than real time (issue 6: in-process runs, run summary). dozer-sim --in-process uses it; the
# acceptance tests (tests/acceptance) too.
dozer_add_library(NAME closedloop
  SOURCES src/summary.cpp src/closed_loop.cpp src/recording.cpp
  DEPS dozer::sim_runner dozer::control_core dozer::mapping_core
  PRIVATE_DEPS dozer::mapping_config dozer::machine_config dozer::geometry dozer::config yaml-cpp
  TESTS test/summary_test.cpp)
