# dozer::geometry — rotations (roll-pitch-yaw, yaw of a rotation, ENU yaw ↔ true heading), poses
# from position + roll-pitch-yaw, and the worksite frame I (WGS84 ↔ local ENU through a geodetic
# origin). Eigen in the headers; GeographicLib only inside worksite_frame.cpp (DESIGN §4).
dozer_add_library(
  NAME geometry
  SOURCES src/rotation.cpp src/worksite_frame.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS GeographicLib
  TESTS test/rotation_test.cpp test/worksite_frame_test.cpp
)
