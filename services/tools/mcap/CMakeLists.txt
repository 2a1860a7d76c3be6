# dozer::mcap — MCAP writer and streaming reader from the specification (docs/spy.md "File
# layout"); pure file I/O, zstd chunks. Used by `dozer-spy record` and `dozer-spy play`.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

dozer_add_library(NAME mcap
  SOURCES src/mcap.cpp
  PRIVATE_DEPS PkgConfig::ZSTD
  TESTS test/mcap_test.cpp)
