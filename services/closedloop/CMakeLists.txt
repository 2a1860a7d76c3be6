# dozer::closedloop — dozer-sim's runner, dozer-control's node and dozer-mapping's pipeline in one
# process with in-memory transports, faster than real time (in-process runs, run summary). dozer-sim --in-process uses it; the
# acceptance tests (tests/acceptance) too.
dozer_add_library(NAME closedloop
  SOURCES src/summary.cpp src/closed_loop.cpp src/recording.cpp src/volumes.cpp src/worksite.cpp src/design_figures.cpp
  DEPS dozer::sim_runner dozer::control_core dozer::mapping_core dozer::mapping_survey dozer::design
  PRIVATE_DEPS dozer::control_intake dozer::control_rt dozer::mapping_service dozer::sim_msg
               dozer::sim_lidar_msg dozer::machine_config dozer::geometry dozer::config dozer::design_io
               dozer::design_msg
  TESTS test/summary_test.cpp test/volumes_test.cpp test/intake_parity_test.cpp test/status_record_test.cpp
  TEST_DEPS dozer::control_rt dozer::control_intake)

# The in-process closed loop as a case of bench_sim (defined in services/sim, added after this
# folder: attached at the end of the configure).
set(DOZER_CLOSEDLOOP_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
function(dozer_closedloop_bench)
  if(TARGET bench_sim)
    target_sources(bench_sim PRIVATE ${DOZER_CLOSEDLOOP_DIR}/bench/bench_closed_loop.cpp)
    target_link_libraries(bench_sim PRIVATE dozer::closedloop)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL dozer_closedloop_bench)
