# dozer::log — process logger on spdlog: stderr, UTC timestamps, journald-aware, optional JSON.
dozer_add_library(
  NAME log
  SOURCES src/log.cpp
  DEPS spdlog::spdlog
  TESTS test/log_test.cpp
)
