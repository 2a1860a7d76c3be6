# dozer::nmea — NMEA 0183 GGA/HDT/GST writer and allocation-free parser with rejection counters.
dozer_add_library(
  NAME nmea
  SOURCES src/nmea.cpp
  TESTS test/nmea_test.cpp)

# Proves parse/write/split do not allocate (the hook replaces the global allocator).
dozer_add_test(NAME nmea_noalloc_test SOURCES test/noalloc_test.cpp DEPS dozer_nmea dozer_rt_alloc_hook)

dozer_add_benchmark(NAME bench_nmea SOURCES bench/nmea_bench.cpp DEPS dozer_nmea)
