# dozer::control_rt — the real-time shell of dozer-control: the 5 ms loop over CAN and NMEA
# around control::ControlStep, the SpscQueue hand-over to and from the DDS threads, and the map
# mirror that checks nominal paths (docs/control.md "Service").
dozer_add_library(
  NAME control_rt
  SOURCES src/rt_loop.cpp src/map_mirror.cpp src/nmea_source.cpp src/dds_intake.cpp src/status_msg.cpp src/config.cpp src/publisher.cpp
          src/writers.cpp src/operator_thread.cpp src/reference_readers.cpp
          src/design_intake.cpp src/design_reader.cpp
  DEPS dozer::control_intake dozer::control_core dozer::rt dozer::can dozer::nmea dozer::maptile_msg dozer::spline_msg
       dozer::config dozer::idl dozer::service dozer::dds dozer::machine_config dozer::geometry
       dozer::design dozer::design_msg
  TESTS test/map_mirror_test.cpp test/dds_intake_test.cpp test/design_intake_test.cpp
)
dozer_add_test(NAME rt_loop_test SOURCES test/rt_loop_test.cpp
               DEPS dozer::control_rt dozer::rt_alloc_hook)
dozer_add_test(NAME nmea_source_test SOURCES test/nmea_source_test.cpp
               DEPS dozer::control_rt dozer::rt_alloc_hook)
