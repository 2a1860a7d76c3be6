# dozer::spline — piecewise cubic z(s): allocation-free evaluation and C1/C2 fitting (no IDL).
# dozer::spline_msg — conversion to/from dozer_msgs::msg::NominalPath segments.
dozer_add_library(NAME spline
  SOURCES src/fit.cpp
  TESTS test/spline_test.cpp)

if(TARGET dozer::idl)
  dozer_add_library(NAME spline_msg
    SOURCES src/msg.cpp
    DEPS dozer::spline dozer::idl
    TESTS test/msg_test.cpp)
endif()
