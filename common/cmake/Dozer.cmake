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
function(dozer_add_test)
  cmake_parse_arguments(A "RUN_SERIAL" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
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
