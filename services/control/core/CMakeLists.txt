# dozer::control_core — the control service's algorithms (paper §III.A and §IV): localization EKF,
# traction estimation, blade law, blade position control, modes, and the composed control step.
# Eigen only on the step path; no I/O. The machine's part of the params comes from the machine
# description (dozer::machine, machine_model.hpp); WGS84 → I is the caller's (dozer::geometry).
dozer_add_library(
  NAME control_core
  SOURCES src/localization.cpp src/traction.cpp src/blade_law.cpp
          src/blade_position.cpp src/modes.cpp src/control_step.cpp src/params.cpp src/machine_model.cpp
          src/design_law.cpp
  DEPS Eigen3::Eigen dozer::config dozer::spline dozer::machine dozer::geometry dozer::time dozer::design
  TESTS test/localization_test.cpp test/traction_test.cpp test/blade_law_test.cpp
        test/blade_position_test.cpp test/modes_test.cpp test/obstacle_rule_test.cpp test/params_test.cpp test/machine_model_test.cpp
        test/design_law_test.cpp
  TEST_DEPS dozer::machine_config
)
dozer_add_test(NAME control_step_test SOURCES test/control_step_test.cpp
               DEPS dozer::control_core dozer::rt_alloc_hook)
