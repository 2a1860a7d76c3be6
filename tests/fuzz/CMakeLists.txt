# Fuzz targets for every decoder of outside input (docs/testing.md "Fuzzing"): NMEA, CAN tunnel
# datagrams, CAN frames + safety checker, MapTile codec data, the DDS intakes (PointCloud2,
# VehicleState, MapTile, NominalPath, OperatorCommand: raw CDR bytes decoded with the generated
# PubSubType, as a reader does), map store files, config YAML and LandXML design files.
#
# DOZER_FUZZ (preset `fuzz`: clang, ASan + UBSan, all project code coverage-instrumented):
# libFuzzer binaries, and a ctest per target (label `fuzz`) that fuzzes for DOZER_FUZZ_SECONDS
# from its seed corpus (tests/fuzz/corpus/<target>, only read; new inputs go to the build tree).
# Otherwise (gcc, or clang without DOZER_FUZZ): the same entry points linked with replay_main.cpp,
# which replays the seed corpus and deterministic variants of it, so `make test` exercises them.
set(DOZER_FUZZ_SECONDS 25 CACHE STRING "Seconds each fuzz ctest runs its target (DOZER_FUZZ)")

set(fuzz_targets nmea tunnel can maptile cloud mapping_intake control_tiles control_path operator
                 store config landxml)
set(fuzz_deps_nmea dozer::nmea)
set(fuzz_deps_tunnel dozer::can)
set(fuzz_deps_can dozer::can)
set(fuzz_deps_maptile dozer::maptile)
set(fuzz_deps_cloud dozer::mapping_cloud_msg dozer::dds)
set(fuzz_deps_mapping_intake dozer::mapping_service dozer::dds)
set(fuzz_deps_control_tiles dozer::control_rt dozer::dds)
set(fuzz_deps_control_path dozer::control_rt dozer::dds)
set(fuzz_deps_operator dozer::control_intake dozer::dds)
set(fuzz_deps_store dozer::mapping_store dozer::maptile)
set(fuzz_deps_config dozer::control_rt dozer::mapping_service)
set(fuzz_deps_landxml dozer::design_io)
# Largest input libFuzzer makes [bytes]: a sample or a record stream of a few tiles.
set(fuzz_max_len_default 4096)
set(fuzz_max_len_maptile 16384)
set(fuzz_max_len_cloud 16384)
set(fuzz_max_len_mapping_intake 65536)
set(fuzz_max_len_control_tiles 65536)
set(fuzz_max_len_store 16384)
set(fuzz_max_len_config 8192)
set(fuzz_max_len_landxml 8192)

set(DOZER_FUZZ_TARGETS "" CACHE INTERNAL "")
foreach(t IN LISTS fuzz_targets)
  set(have TRUE)
  foreach(d IN LISTS fuzz_deps_${t})
    if(NOT TARGET ${d})
      set(have FALSE)  # cut by DOZER_ONLY
    endif()
  endforeach()
  if(NOT have)
    continue()
  endif()
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  if(DOZER_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp replay_main.cpp)
  endif()
  target_link_libraries(fuzz_${t} PRIVATE ${fuzz_deps_${t}})
  dozer_warnings(fuzz_${t})
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
  set(max_len ${fuzz_max_len_default})
  if(DEFINED fuzz_max_len_${t})
    set(max_len ${fuzz_max_len_${t}})
  endif()
  if(DOZER_FUZZ)
    set(work ${CMAKE_BINARY_DIR}/fuzz/corpus-${t})
    set(artifacts ${CMAKE_BINARY_DIR}/fuzz/artifacts)
    file(MAKE_DIRECTORY ${work} ${artifacts})
    # -timeout: one input running longer than 10 s is a finding (a hang), as is an RSS above
    # 2 GiB; -seed fixed, so a run is reproducible up to the time bound.
    add_test(NAME fuzz_${t}
             COMMAND fuzz_${t} -max_total_time=${DOZER_FUZZ_SECONDS} -seed=1 -max_len=${max_len}
                     -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
                     -artifact_prefix=${artifacts}/${t}- ${work} ${corpus})
    math(EXPR budget "${DOZER_FUZZ_SECONDS} + 120")
  else()
    add_test(NAME fuzz_${t} COMMAND fuzz_${t} ${corpus})
    set(budget 300)
  endif()
  set_tests_properties(fuzz_${t} PROPERTIES LABELS "fuzz" TIMEOUT ${budget}
                                            WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(DOZER_FUZZ_TARGETS ${DOZER_FUZZ_TARGETS} fuzz_${t} CACHE INTERNAL "")
endforeach()

# The seed generator (make_corpus.cpp: which seeds and how to regenerate them).
if(TARGET dozer::mapping_store AND TARGET dozer::maptile_msg AND TARGET dozer::spline_msg AND NOT DOZER_FUZZ)
  add_executable(fuzz_make_corpus make_corpus.cpp)
  target_link_libraries(fuzz_make_corpus PRIVATE dozer::mapping_store dozer::maptile_msg
                                                 dozer::spline_msg dozer::idl dozer::dds)
  dozer_warnings(fuzz_make_corpus)
  set_target_properties(fuzz_make_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
endif()

# `make test-fuzz` builds this target only: the fuzz targets and the unit tests of the cores and
# decoders (the libraries whose input comes from outside, and the cores they feed).
set(sanitizer_ci_tests nmea_test can_test config_test maptile_test maptile_msg_test spline_test
    mapping_core_test mapping_cloud_msg_test mapping_store_test control_core_test
    control_intake_test control_rt_test)
set(sanitizer_ci ${DOZER_FUZZ_TARGETS})
foreach(t IN LISTS sanitizer_ci_tests)
  if(TARGET ${t})
    list(APPEND sanitizer_ci ${t})
  endif()
endforeach()
add_custom_target(dozer_sanitizer_ci DEPENDS ${sanitizer_ci})
