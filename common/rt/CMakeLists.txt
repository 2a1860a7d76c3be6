# dozer::rt — real-time helpers: periodic loop on absolute deadlines with timing statistics,
# SPSC queue, mlockall / SCHED_FIFO helpers, CPU time and resident memory (usage.hpp). dozer::rt_alloc_hook counts heap allocations (tests).
dozer_add_library(
  NAME rt
  SOURCES src/periodic.cpp src/realtime.cpp src/stats.cpp src/usage.cpp
  DEPS Threads::Threads
  TESTS test/stats_test.cpp test/spsc_test.cpp test/periodic_test.cpp test/alloc_hook_test.cpp test/usage_test.cpp
  TEST_DEPS dozer_rt_alloc_hook
)
dozer_add_library(NAME rt_alloc_hook SOURCES src/alloc_hook.cpp)
target_include_directories(dozer_rt_alloc_hook PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
