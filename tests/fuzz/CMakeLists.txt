# Fuzz targets for every decoder of outside input: NMEA sentences, UDP-tunnel datagrams, CAN frames.
# clang: libFuzzer binaries (with ASan/UBSan) and a ctest per target running -runs=20000 from the
# seed corpus. Other compilers (gcc): the same entry points linked with replay_main.cpp, which
# replays the seed corpus and deterministic variants of it, so `make test` exercises them anyway.
set(fuzz_targets nmea tunnel can)
set(fuzz_sources_nmea ${PROJECT_SOURCE_DIR}/common/nmea/src/nmea.cpp)
set(fuzz_sources_tunnel ${PROJECT_SOURCE_DIR}/common/can/src/udp_tunnel.cpp)
set(fuzz_sources_can ${PROJECT_SOURCE_DIR}/common/can/src/messages.cpp
                     ${PROJECT_SOURCE_DIR}/common/can/src/safety.cpp)
set(fuzz_lib_nmea dozer::nmea)
set(fuzz_lib_tunnel dozer::can)
set(fuzz_lib_can dozer::can)

foreach(t IN LISTS fuzz_targets)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # The library sources are compiled into the fuzzer so that they carry coverage instrumentation.
    add_executable(fuzz_${t} fuzz_${t}.cpp ${fuzz_sources_${t}})
    target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR}/common/can/include
                                                 ${PROJECT_SOURCE_DIR}/common/nmea/include)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined
                                             -fno-sanitize-recover=undefined)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus-${t})
    file(MAKE_DIRECTORY ${work})
    # New inputs go to the first (build-tree) directory; the source corpus is only read.
    add_test(NAME fuzz_${t} COMMAND fuzz_${t} -runs=20000 -seed=1 -max_len=4096
                                    -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/ ${work} ${corpus})
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp replay_main.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${fuzz_lib_${t}})
    add_test(NAME fuzz_${t} COMMAND fuzz_${t} ${corpus})
  endif()
  dozer_warnings(fuzz_${t})
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
  set_tests_properties(fuzz_${t} PROPERTIES LABELS "fuzz" TIMEOUT 300
                                            WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endforeach()
