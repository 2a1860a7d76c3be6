# The benchmark binaries' command line: Google Benchmark's own output flags work on each.
add_test(NAME bench_flags_test
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_flags_test.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(bench_flags_test PROPERTIES LABELS integration TIMEOUT 120)
