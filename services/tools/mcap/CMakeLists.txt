# dozer::mcap — MCAP writer and streaming reader from the specification (docs/spy.md "File
# layout"); pure file I/O, zstd or lz4 chunks. Used by `dozer-spy record` and `dozer-spy play`.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

dozer_add_library(NAME mcap
  SOURCES src/mcap.cpp
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4
  TESTS test/mcap_test.cpp)
