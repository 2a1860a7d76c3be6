# dozer::nmea — NMEA 0183 GGA/HDT/GST writer and allocation-free parser with rejection counters.
dozer_add_library(
  NAME nmea
  SOURCES src/nmea.cpp
  TESTS test/nmea_test.cpp)
