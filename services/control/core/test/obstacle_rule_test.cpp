// The obstacle rule of the mode logic (docs/control.md §Obstacle rule): an obstacle within
// obstacle_stop_distance ahead of the edge, or the obstacle signal lost after it was seen,
// leaves AUTO at once for STANDBY with FAULT_OBSTACLE latched; no engage until a fresh one.
#include <gtest/gtest.h>

#include "dozer/control/modes.hpp"

namespace dozer::control {
namespace {

constexpr double kDt = 0.005;

ModeInputs healthy() {
  ModeInputs in;
  in.age_imu = 0.005;
  in.age_can = 0.01;
  in.age_path = 0.3;
  in.age_obstacle = 0.3;
  in.path_valid = true;
  in.localization = LocStatus::kOk;
  in.sensors.f_V = Eigen::Vector3d(0, 0, 9.81);
  in.sensors.beta = 0.1;
  in.age_operator = 0.05;  // the HMI's heartbeat is live
  return in;
}

// The operator presses engage: the level, and one more edge counted by the operator intake.
void press(ModeInputs& in) {
  in.engage = true;
  ++in.engage_edges;
}

class ObstacleRule : public ::testing::Test {
 protected:
  const ModeOutputs& step(const ModeInputs& in) { return logic.step(in, kDt); }
  ModeInputs engaged() {
    ModeInputs in = healthy();
    EXPECT_EQ(step(in).mode, Mode::kStandby);
    press(in);
    EXPECT_EQ(step(in).mode, Mode::kAutoLoading);
    return in;
  }
  ModeLogic logic;  // obstacle_stop_distance 3 m, obstacle_max_blind 5 s
};

TEST_F(ObstacleRule, FarObstacleKeepsAutoNearOneLeavesItInTheSameCycle) {
  ModeInputs in = engaged();
  in.obstacle_distance = 3.2;
  const ModeOutputs& far = step(in);
  EXPECT_EQ(far.mode, Mode::kAutoLoading) << "3.2 m > 3 m: keep going";
  EXPECT_EQ(far.fault_flags & fault::kObstacle, 0u);
  in.obstacle_distance = 2.99;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_TRUE(o.disengaged_now);
  EXPECT_FALSE(o.auto_active) << "valve neutral: the blade holds";
  EXPECT_TRUE(o.send_valve);
  EXPECT_NE(o.fault_flags & fault::kObstacle, 0u) << "the operator sees why";
  EXPECT_FALSE(o.armed);
}

TEST_F(ObstacleRule, NoReengageWhenTheObstacleLeavesUntilAFreshEngage) {
  ModeInputs in = engaged();
  in.obstacle_distance = 1.0;
  ASSERT_EQ(step(in).mode, Mode::kStandby);
  in.obstacle_distance = ModeInputs::kNoSample;  // gone; the operator still holds engage
  for (int i = 0; i < 400; ++i) {
    const ModeOutputs& o = step(in);
    ASSERT_EQ(o.mode, Mode::kStandby) << "cycle " << i << ": no self re-engage";
    ASSERT_NE(o.fault_flags & fault::kObstacle, 0u) << "latched until the next engage";
  }
  in.engage = false;
  EXPECT_EQ(step(in).mode, Mode::kStandby);
  press(in);
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kAutoLoading) << "a fresh engage with the path clear";
  EXPECT_EQ(o.fault_flags & fault::kObstacle, 0u);
}

TEST_F(ObstacleRule, NoEngageWhileAnObstacleIsNear) {
  ModeInputs in = healthy();
  in.obstacle_distance = 2.0;
  ASSERT_EQ(step(in).mode, Mode::kStandby);
  press(in);
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_NE(o.fault_flags & fault::kObstacle, 0u);
  in.obstacle_distance = ModeInputs::kNoSample;
  EXPECT_EQ(step(in).mode, Mode::kStandby) << "disarmed while it stood there: engage again";
}

TEST_F(ObstacleRule, ALostObstacleSignalIsNotClear) {
  ModeInputs in = engaged();
  in.age_obstacle = 4.9;
  EXPECT_EQ(step(in).mode, Mode::kAutoLoading) << "within the blind time";
  in.age_obstacle = 5.1;
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kStandby);
  EXPECT_NE(o.fault_flags & fault::kObstacle, 0u);
  in.age_obstacle = ModeInputs::kNoSample;  // e.g. the path was dropped altogether
  in.engage = false;
  step(in);
  press(in);
  EXPECT_EQ(step(in).mode, Mode::kStandby) << "once seen, a missing signal stays blind";
}

TEST_F(ObstacleRule, WithoutAnySignalYetTheRuleIsNotArmed) {
  // A control without dozer-mapping (e.g. tests of the loop alone): no path ever, no blindness.
  ModeInputs in = healthy();
  in.age_obstacle = ModeInputs::kNoSample;
  step(in);
  press(in);
  const ModeOutputs& o = step(in);
  EXPECT_EQ(o.mode, Mode::kAutoLoading);
  EXPECT_EQ(o.fault_flags & fault::kObstacle, 0u);
}

}  // namespace
}  // namespace dozer::control
