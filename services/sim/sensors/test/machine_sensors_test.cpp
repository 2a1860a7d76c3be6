#include "dozer/sim/sensors/machine_sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_state.hpp"

namespace dozer::sim::sensors {
namespace {

template <class Sensor, class Sample>
std::vector<Sample> run(Sensor& sensor, PlantState s, double seconds) {
  std::vector<Sample> out;
  for (int k = 0; k <= static_cast<int>(std::lround(seconds * 1000.0)); ++k) {
    s.t = k * 1e-3;
    sensor.step(s, out);
  }
  return out;
}

double mean(const std::vector<double>& xs) {
  double s = 0;
  for (double x : xs) s += x;
  return s / static_cast<double>(xs.size());
}
double stdev(const std::vector<double>& xs) {
  const double m = mean(xs);
  double v = 0;
  for (double x : xs) v += (x - m) * (x - m);
  return std::sqrt(v / static_cast<double>(xs.size() - 1));
}

TEST(LiftJoint, NoiseBiasAndQuantization) {
  LiftJointParams p;
  p.angle = {0.002, 0.0, 0.0015};
  p.angle_step = 0.001;
  LiftJointSensor sensor(p, make_rng(1, 2));
  PlantState s = test::parked();
  s.beta = 0.1234;
  s.beta_rate = -0.05;
  const auto out = run<LiftJointSensor, LiftJointSample>(sensor, s, 100.0);
  ASSERT_EQ(out.size(), 10001U);
  std::vector<double> a, r;
  for (const auto& x : out) {
    a.push_back(x.beta);
    r.push_back(x.beta_rate);
    // Every reading is a multiple of the quantization step.
    EXPECT_NEAR(x.beta / 0.001, std::round(x.beta / 0.001), 1e-6);
  }
  // Quantization adds step²/12 of variance: √(0.0015² + 0.001²/12) = 0.00159.
  EXPECT_NEAR(mean(a), 0.1254, 1e-4);
  EXPECT_NEAR(stdev(a), std::sqrt(0.0015 * 0.0015 + 1e-6 / 12.0), 5e-5);
  EXPECT_NEAR(mean(r), -0.05, 2e-4);
  EXPECT_NEAR(stdev(r), 0.004, 1.5e-4);
}

TEST(TrackRpm, ReadsSprocketSpeedPerSide) {
  TrackRpmParams p;
  TrackRpmSensor sensor(p, make_rng(2, 3));
  PlantState s = test::parked();
  // 0.45 m/s on a 0.33 m sprocket: 0.45 / 0.33 · 60 / 2π = 13.02 rpm.
  s.wheel_rpm = {13.02, 11.0};
  const auto out = run<TrackRpmSensor, TrackRpmSample>(sensor, s, 50.0);
  ASSERT_EQ(out.size(), 5001U);
  std::vector<double> l, r;
  for (const auto& x : out) {
    l.push_back(x.rpm[0]);
    r.push_back(x.rpm[1]);
  }
  EXPECT_NEAR(mean(l), 13.02, 0.01);
  EXPECT_NEAR(mean(r), 11.0, 0.01);
  // √(0.15² + 0.125²/12) = 0.1543
  EXPECT_NEAR(stdev(l), 0.1543, 0.006);
}

TEST(HstPressure, LagsAStepByTheSensorTimeConstant) {
  HstPressureParams p;
  p.noise = {};
  p.step = 0.0;
  p.lag = 0.05;
  HstPressureSensor sensor(p, make_rng(3, 4));
  PlantState s = test::parked();
  std::vector<HstPressureSample> out;
  s.hst_pressure = {0.0, 0.0};
  s.t = 0.0;
  sensor.step(s, out);  // settles at 0
  s.hst_pressure = {20e6, -10e6};
  for (int k = 1; k <= 50; ++k) {  // 0.05 s = one time constant, 5 samples at 100 Hz
    s.t = k * 1e-3;
    sensor.step(s, out);
  }
  ASSERT_EQ(out.size(), 6U);
  EXPECT_NEAR(out.back().dp[0], 20e6 * (1.0 - std::exp(-1.0)), 1.0);
  EXPECT_NEAR(out.back().dp[1], -10e6 * (1.0 - std::exp(-1.0)), 1.0);
}

TEST(HstPressure, NoiseStatistics) {
  HstPressureParams p;
  p.noise = {1e5, 0.0, 3e4};
  p.step = 0.0;
  HstPressureSensor sensor(p, make_rng(4, 4));
  PlantState s = test::parked();
  s.hst_pressure = {15e6, 15e6};
  const auto out = run<HstPressureSensor, HstPressureSample>(sensor, s, 50.0);
  std::vector<double> l;
  for (const auto& x : out) l.push_back(x.dp[0]);
  EXPECT_NEAR(mean(l), 15.1e6, 3 * 3e4 / std::sqrt(5001.0));
  EXPECT_NEAR(stdev(l), 3e4, 3e4 * 0.03);
}

TEST(Joystick, FollowsTheScriptedOperator) {
  Scenario sc;
  sc.driver.engage_distance = 2.0;
  PlantState s = test::parked();
  s.distance = s.pass_distance = 1.9;  // one pass: its distance is the odometer's
  EXPECT_FALSE(scripted_operator(s, sc).engage);
  s.distance = s.pass_distance = 2.0;
  EXPECT_TRUE(scripted_operator(s, sc).engage);
  // A later pass engages at the engage distance of that pass; never between passes.
  s.pass = 1;
  s.distance = 60.0;
  s.pass_distance = 1.9;
  EXPECT_FALSE(scripted_operator(s, sc).engage);
  s.pass_distance = 2.0;
  EXPECT_TRUE(scripted_operator(s, sc).engage);
  s.phase = OperatorPhase::kReversing;
  EXPECT_FALSE(scripted_operator(s, sc).engage);

  JoystickParams p;
  Joystick joy(p, make_rng(5, 5));
  std::vector<JoystickSample> out;
  for (int k = 0; k <= 1000; ++k) joy.step(k * 1e-3, {0.5, true}, out);
  ASSERT_EQ(out.size(), 51U);  // 50 Hz
  for (const auto& x : out) {
    EXPECT_NEAR(x.lever, 0.5, 5 * p.sigma + p.step);
    EXPECT_TRUE(x.engage);
  }
  // Full deflection plus noise never leaves [-1, 1].
  out.clear();
  for (int k = 0; k <= 1000; ++k) joy.step(1.0 + k * 1e-3, {1.0, false}, out);
  for (const auto& x : out) EXPECT_LE(x.lever, 1.0);
}

}  // namespace
}  // namespace dozer::sim::sensors
