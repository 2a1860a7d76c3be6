# dozer::maptile — elevation-map tile codec (quantize, predict, range coder / zstd, CRC-32C). No IDL.
# dozer::maptile_msg — fills / reads dozer_msgs::msg::MapTile with it.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

dozer_add_library(NAME maptile
  SOURCES src/crc32c.cpp src/codec.cpp src/codec_v3.cpp
  PRIVATE_DEPS PkgConfig::ZSTD
  TESTS test/crc32c_test.cpp test/range_coder_test.cpp test/codec_test.cpp)

if(TARGET dozer::idl)
  dozer_add_library(NAME maptile_msg
    SOURCES src/msg.cpp
    DEPS dozer::maptile dozer::idl
    TESTS test/msg_test.cpp)
endif()
