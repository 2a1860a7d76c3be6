# dozer's CMake helpers: one way to add a library, an executable, a test or a benchmark.
include_guard(GLOBAL)
include(GoogleTest)

# Warnings as errors on project code only (generated and third-party code is left alone).
function(dozer_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align
                                           -Wdouble-promotion -Wformat=2 -Werror)
endfunction()

# dozer_add_library(NAME foo SOURCES src/a.cpp ... [DEPS ...] [PRIVATE_DEPS ...]
#                   [TESTS test/a_test.cpp ...] [TEST_DEPS ...] [TEST_LABELS ...])
# Creates target dozer_foo (alias dozer::foo) with public headers in include/, and one gtest
# executable per library from TESTS, registered with ctest (label "unit" plus TEST_LABELS).
function(dozer_add_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS;TESTS;TEST_DEPS;TEST_LABELS" ${ARGN})
  set(target dozer_${A_NAME})
  if(A_SOURCES)
    add_library(${target} STATIC ${A_SOURCES})
    target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} PUBLIC ${A_DEPS} PRIVATE ${A_PRIVATE_DEPS})
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    dozer_warnings(${target})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} INTERFACE ${A_DEPS})
  endif()
  add_library(dozer::${A_NAME} ALIAS ${target})
  if(A_TESTS)
    dozer_add_test(NAME ${A_NAME}_test SOURCES ${A_TESTS} DEPS ${target} ${A_TEST_DEPS}
                   LABELS ${A_TEST_LABELS})
  endif()
endfunction()

# dozer_add_test(NAME foo_test SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s] [RUN_SERIAL])
# A GoogleTest executable in build/test-bin, each TEST registered with ctest. RUN_SERIAL: ctest
# runs its tests alone (real-time runs whose figures a parallel build or test would distort).
# TIMEOUT (default 120 s) is the RelWithDebInfo budget; it is multiplied by
# DOZER_TEST_TIMEOUT_SCALE (4 in a DOZER_SANITIZE build, see the end of this file).
function(dozer_add_test)
  cmake_parse_arguments(A "RUN_SERIAL" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  if(DOZER_TEST_TIMEOUT_SCALE AND NOT DOZER_TEST_TIMEOUT_SCALE EQUAL 1)
    math(EXPR A_TIMEOUT "${A_TIMEOUT} * ${DOZER_TEST_TIMEOUT_SCALE}")
  endif()
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  set_target_properties(${A_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test-bin)
  target_compile_definitions(${A_NAME} PRIVATE DOZER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               DOZER_BINARY_DIR="${CMAKE_BINARY_DIR}")
  dozer_warnings(${A_NAME})
  set(labels unit)
  if(A_LABELS)
    set(labels ${A_LABELS})
  endif()
  set(serial FALSE)
  if(A_RUN_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${A_NAME} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 30
                       PROPERTIES LABELS "${labels}" TIMEOUT ${A_TIMEOUT} RUN_SERIAL ${serial}
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

# dozer_add_executable(NAME dozer-foo SOURCES ... DEPS ...): lands in build/bin/.
function(dozer_add_executable)
  cmake_parse_arguments(A "" "NAME;COMPONENT" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS})
  dozer_warnings(${A_NAME})
  if(A_COMPONENT)
    install(TARGETS ${A_NAME} RUNTIME DESTINATION bin COMPONENT ${A_COMPONENT})
  endif()
endfunction()

# dozer_add_benchmark(NAME bench_foo SOURCES ... DEPS ...): Google Benchmark binary in build/bin/.
function(dozer_add_benchmark)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} benchmark::benchmark)
  target_compile_definitions(${A_NAME} PRIVATE DOZER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  dozer_warnings(${A_NAME})
endfunction()

# Adds every direct subdirectory of the current source dir that has a CMakeLists.txt, in
# name order, so a new library is picked up without editing a shared list.
# DOZER_ONLY (cache list of source-relative paths, e.g. "common/dds;services/mapping") limits the
# build to those folders and what lies on the way to them: handy to build one part while another
# part of the tree is mid-edit. Empty (the default) builds everything.
# FIRST a b ...: these subdirectories before the others (targets the others use).
set(DOZER_ONLY "" CACHE STRING "Build only these source-relative folders (empty: all)")
function(dozer_add_subdirectories)
  cmake_parse_arguments(A "" "" "FIRST" ${ARGN})
  file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
       ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT children)
  if(A_FIRST)
    list(REMOVE_ITEM children ${A_FIRST})
    list(PREPEND children ${A_FIRST})
  endif()
  file(RELATIVE_PATH here ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(child IN LISTS children)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child}
       AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
      set(wanted TRUE)
      if(DOZER_ONLY)
        set(wanted FALSE)
        set(rel "${here}/${child}")
        foreach(only IN LISTS DOZER_ONLY)
          string(FIND "${only}/" "${rel}/" a)
          string(FIND "${rel}/" "${only}/" b)
          if(a EQUAL 0 OR b EQUAL 0)
            set(wanted TRUE)
          endif()
        endforeach()
      endif()
      if(wanted)
        add_subdirectory(${child})
      endif()
    endif()
  endforeach()
endfunction()

# --- Sanitizer builds (DOZER_SANITIZE, the `asan` preset, `make test-asan`; docs/testing.md) ---

# Test timeouts scale with the build: Debug + ASan + UBSan runs the same work several times
# slower than RelWithDebInfo. Only the ctest budget grows; what a test asserts is the same in
# every build.
if(DOZER_SANITIZE)
  set(_dozer_timeout_scale_default 4)
else()
  set(_dozer_timeout_scale_default 1)
endif()
set(DOZER_TEST_TIMEOUT_SCALE ${_dozer_timeout_scale_default} CACHE STRING
    "Factor applied to every dozer_add_test TIMEOUT (default 4 with DOZER_SANITIZE, else 1)")

# Whether `target` (or anything it links, transitively) links `wanted`. Follows LINK_LIBRARIES
# and INTERFACE_LINK_LIBRARIES (including $<LINK_ONLY:...>, a static library's private deps).
function(_dozer_links_transitively target wanted out)
  set(todo ${target})
  set(seen "")
  set(found FALSE)
  while(todo AND NOT found)
    list(POP_FRONT todo t)
    if(t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})
    if(t STREQUAL wanted)
      set(found TRUE)
      break()
    endif()
    if(NOT TARGET ${t})
      continue()
    endif()
    get_target_property(aliased ${t} ALIASED_TARGET)
    if(aliased)
      list(APPEND todo ${aliased})
      continue()
    endif()
    set(deps "")
    get_target_property(type ${t} TYPE)
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(direct ${t} LINK_LIBRARIES)
      if(direct)
        list(APPEND deps ${direct})
      endif()
    endif()
    get_target_property(iface ${t} INTERFACE_LINK_LIBRARIES)
    if(iface)
      list(APPEND deps ${iface})
    endif()
    foreach(d IN LISTS deps)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" d "${d}")
      if(NOT d MATCHES "^\\$<" AND NOT d MATCHES "^-")
        list(APPEND todo ${d})
      endif()
    endforeach()
  endwhile()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

function(_dozer_targets_in dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    _dozer_targets_in(${sub} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

# Called once at the end of the top-level CMakeLists.txt. With DOZER_SANITIZE, every executable
# that links Fast DDS (fastrtps) gets sanitizer_fastdds_options.cpp: ASan's
# new_delete_type_mismatch check off in that process only, for the Fast DDS 2.9.1 defect that
# file describes. Baked into the binary (not ASAN_OPTIONS), so it also holds for the services
# the integration harness starts with a clean environment. Executables without Fast DDS keep
# the check.
function(dozer_sanitizer_fastdds_options)
  if(NOT DOZER_SANITIZE)
    return()
  endif()
  _dozer_targets_in(${PROJECT_SOURCE_DIR} targets)
  set(n 0)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(NOT type STREQUAL "EXECUTABLE")
      continue()
    endif()
    _dozer_links_transitively(${t} fastrtps uses)
    if(uses)
      target_sources(${t} PRIVATE ${PROJECT_SOURCE_DIR}/common/cmake/sanitizer_fastdds_options.cpp)
      math(EXPR n "${n} + 1")
      list(APPEND with ${t})
    else()
      list(APPEND without ${t})
    endif()
  endforeach()
  # GCC 12 at -O1 with -fsanitize=address warns -Wmaybe-uninitialized inside libstdc++'s <regex>
  # (std::function moved in _State, regex_automaton.h:149) for some instantiations: a false
  # positive in the library's code, an error with -Werror. Kept a warning, in the targets that
  # use std::regex only: spy_echo_test and everything built on the integration harness
  # (harness/process.hpp).
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(NOT type STREQUAL "EXECUTABLE")
      continue()
    endif()
    _dozer_links_transitively(${t} dozer_itest_harness uses_harness)
    if(uses_harness OR t STREQUAL "spy_echo_test")
      target_compile_options(${t} PRIVATE -Wno-error=maybe-uninitialized)
    endif()
  endforeach()
  message(STATUS "DOZER_SANITIZE: new_delete_type_mismatch=0 in ${n} executables that link Fast DDS")
  string(REPLACE ";" " " without_s "${without}")
  message(STATUS "DOZER_SANITIZE: full ASan checks (no Fast DDS): ${without_s}")
endfunction()
