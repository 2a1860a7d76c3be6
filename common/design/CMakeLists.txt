# dozer::design — design surfaces in the worksite frame I: the TIN type, its rasterised grid
# (elevation + gradient, NaN outside) with an allocation-free bilinear lookup for the 5 ms loop,
# and the lock-free hand-over of a new grid to that loop. Eigen only: the control core takes it.
# dozer::design_io — the files: LandXML 1.2 <Surface> TINs (tinyxml2) and plane designs (YAML),
# converted into I through the geodetic origin (GeographicLib); the shells' boundary.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)

dozer_add_library(
  NAME design
  SOURCES src/tin.cpp src/grid.cpp src/exchange.cpp
  DEPS Eigen3::Eigen dozer::time
  TESTS test/grid_test.cpp test/exchange_test.cpp
  TEST_DEPS dozer_rt_alloc_hook
)
dozer_add_library(
  NAME design_io
  SOURCES src/landxml.cpp src/plane.cpp src/load.cpp
  DEPS dozer::design dozer::geometry dozer::config
  PRIVATE_DEPS PkgConfig::TINYXML2 yaml-cpp GeographicLib
  TESTS test/landxml_test.cpp test/plane_test.cpp
  TEST_DEPS dozer::config GeographicLib
)
# dozer::design_msg — the TIN ↔ dozer_msgs::msg::DesignSurface (rt/dozer/design/surface).
dozer_add_library(
  NAME design_msg
  SOURCES src/msg.cpp
  DEPS dozer::design dozer::idl
)
# bench_design: the loop's grid lookup against an exact TIN search, and the rasterisation.
dozer_add_benchmark(NAME bench_design SOURCES bench/bench_design.cpp DEPS dozer::design)
