find_package(GDAL REQUIRED)  # libgdal-dev: the as-built surface as GeoTIFF

# dozer-report RUN_DIR (docs/report.md): summary.json, gnuplot figures against distance (paper
# Fig. 5 and 6) and report.html from a run folder of either kind (in-process or live demo).
dozer_add_library(NAME report
  SOURCES src/map_store.cpp src/report.cpp src/surface.cpp
  DEPS dozer::closedloop
  PRIVATE_DEPS dozer::maptile yaml-cpp GDAL::GDAL
  TESTS test/recording_test.cpp test/map_store_test.cpp test/surface_test.cpp
  TEST_DEPS dozer::maptile dozer::mapping_store GDAL::GDAL)

dozer_add_executable(NAME dozer-report SOURCES src/main.cpp DEPS dozer::report CLI11::CLI11 COMPONENT tools)

# dozer-report on a short in-process run (dozer-sim --in-process --duration 20, ~2 s).
dozer_add_test(NAME report_run_test SOURCES test/report_run_test.cpp DEPS dozer::report
               LABELS unit TIMEOUT 180)
target_compile_definitions(report_run_test PRIVATE
  DOZER_REPORT_EXE="$<TARGET_FILE:dozer-report>" DOZER_SIM_EXE="$<TARGET_FILE:dozer-sim>")
add_dependencies(report_run_test dozer-report dozer-sim)
