// The multi-pass operator (OperatorScript passes, lateral_offset, reverse_speed, lift_clearance,
// return_after_last; docs/simulator.md "Multi-pass operator") on a hand-built scenario: the
// plant with a stand-in for the controller: while engaged, a P law holds the edge 3 cm below the
// level ground; otherwise the valve gets nothing from it (neutral after the timeout) and only the
// operator's own hand moves it.
#include "dozer/sim/plant.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace dozer::sim {
namespace {

// One 10 ms step with the stand-in controller.
void step(Plant& p) {
  if (p.engaged()) p.set_valve_command(std::clamp(8.0 * (-0.03 - p.state().p_IE_I.z()), -1.0, 1.0), p.state().t);
  p.step(0.01);
}

Scenario two_passes() {
  Scenario s;
  s.name = "test-multipass";
  s.terrain.x_min = -10.0;
  s.terrain.x_max = 30.0;
  s.terrain.y_min = -6.0;
  s.terrain.y_max = 8.0;
  s.terrain.frozen_depth = {{0.0, 0.5}};
  s.driver.speed = 0.45;
  s.driver.start_delay = 0.5;
  s.driver.initial_beta = 0.01;  // edge 3 cm above the ground
  s.driver.passes = 2;
  s.driver.lateral_offset = 3.0;  // beside the first pass's heap
  s.driver.return_after_last = true;
  s.duration = 400.0;
  s.pass_length = 20.0;
  return s;
}

TEST(MultiPass, BacksUpShiftsLaterallyAndDrivesTheSecondPass) {
  MachineParams m;
  Plant p(m, two_passes(), 1);
  const double v0 = p.total_bank_volume();
  std::vector<OperatorPhase> seen{p.state().phase};
  double min_speed = 0.0;
  while (!p.finished()) {
    step(p);
    if (p.state().phase != seen.back()) seen.push_back(p.state().phase);
    min_speed = std::min(min_speed, 0.5 * (p.state().ground_speed[0] + p.state().ground_speed[1]));
    // Engaged only while driving a pass, beyond its engage distance.
    if (p.engaged()) {
      ASSERT_EQ(p.state().phase, OperatorPhase::kForward);
      ASSERT_GE(p.state().pass_distance, p.scenario().driver.engage_distance);
    }
  }
  const std::vector<OperatorPhase> expected{
      OperatorPhase::kForward,  OperatorPhase::kStopping, OperatorPhase::kLifting,
      OperatorPhase::kReversing, OperatorPhase::kLowering, OperatorPhase::kForward,
      OperatorPhase::kStopping, OperatorPhase::kLifting,  OperatorPhase::kReversing,
      OperatorPhase::kLowering, OperatorPhase::kDone};
  EXPECT_EQ(seen, expected);
  const PlantState& s = p.state();
  EXPECT_EQ(s.pass, 1);
  EXPECT_LT(min_speed, -0.7);  // backed up at reverse_speed 0.8 m/s
  // Back at the second pass's start: 3 m to the left, heading along the pass again.
  EXPECT_LT(s.p_IV_I.x(), 0.2);
  EXPECT_GT(s.p_IV_I.x(), -0.8);
  EXPECT_NEAR(s.p_IV_I.y(), 3.0, 0.2);
  EXPECT_NEAR(std::remainder(s.yaw, 2.0 * M_PI), 0.0, 0.08);
  // Both piles were left at their pass ends, and soil was neither made nor lost.
  EXPECT_GT(s.released_loose_volume, 0.5);
  EXPECT_DOUBLE_EQ(s.pile_volume, 0.0);
  EXPECT_NEAR(p.total_bank_volume(), v0, 1e-9 * v0);
  // The odometer counts the back-up legs: two passes and two returns of ≈ 20 m each.
  EXPECT_GT(s.distance, 78.0);
}

TEST(MultiPass, OnePassIsTheSinglePassOfBefore) {
  MachineParams m;
  Scenario sc = two_passes();
  sc.driver.passes = 1;
  sc.driver.return_after_last = false;
  Plant p(m, sc, 1);
  while (!p.finished()) step(p);
  EXPECT_EQ(p.state().phase, OperatorPhase::kForward);
  EXPECT_GE(p.state().distance, sc.pass_length);
  EXPECT_LT(p.state().distance, sc.pass_length + 0.01);
  EXPECT_DOUBLE_EQ(p.state().pass_distance, p.state().distance);
}

}  // namespace
}  // namespace dozer::sim
