# dozer::control_intake — dozer-control's cycle without transports or threads: CAN frames and
# NMEA sentences → ControlInputs (ControlIntake), and the node that runs ControlStep on them and
# builds the valve frame (ControlNode). Used by the RT loop (services/control/rt) and by the
# in-process closed loop (services/closedloop), so both run the same intake.
dozer_add_library(
  NAME control_intake
  SOURCES src/intake.cpp src/node.cpp src/operator_gate.cpp
  DEPS dozer::control_core dozer::geometry dozer::can dozer::nmea dozer::spline_msg dozer::idl dozer::dds
  TESTS test/intake_test.cpp test/operator_gate_test.cpp
  TEST_DEPS dozer::rt_alloc_hook
)
