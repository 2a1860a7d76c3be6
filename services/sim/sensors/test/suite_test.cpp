// The whole sensor suite on the real plant (flat ground, the operator's scripted drive).
#include "dozer/sim/sensors/suite.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::sim::sensors {
namespace {

Scenario flat_scenario() {
  Scenario s;
  s.name = "sensors-flat";
  s.terrain.x_min = -8.0;
  s.terrain.x_max = 40.0;
  s.terrain.y_min = -8.0;
  s.terrain.y_max = 8.0;
  s.terrain.frozen_depth = {{0.0, 0.5}};
  s.driver.speed = 0.45;
  s.driver.start_delay = 4.0;   // parked for the first 4 s
  s.driver.initial_beta = 0.2;  // blade clear of the ground
  s.duration = 60.0;
  return s;
}

struct Counts {
  std::size_t imu = 0, joint = 0, rpm = 0, hst = 0, joy = 0, gnss = 0, frames = 0;
  Eigen::Vector3d f_sum_parked = Eigen::Vector3d::Zero();
  std::size_t imu_parked = 0;
  int ground_points = 0, blade_points = 0;
  double worst_ground_error = 0.0;
};

// Steps plant and sensors at 1 ms for `seconds`, checking lidar ground points on the way.
Counts run(std::uint64_t seed, double seconds, std::vector<ImuSample>* first_imu = nullptr) {
  const MachineParams m;
  const Scenario sc = flat_scenario();
  Plant plant(m, sc, seed);
  SensorSuite suite(SensorsConfig{}, m, seed);
  SensorOutputs out;
  Counts c;
  const long steps = std::lround(seconds / 1e-3);
  for (long k = 0; k < steps; ++k) {
    plant.step(1e-3);
    const PlantState& s = plant.state();
    suite.step(s, plant.terrain(), scripted_operator(s, sc), out);
    c.imu += out.imu.size();
    c.joint += out.lift_joint.size();
    c.rpm += out.track_rpm.size();
    c.hst += out.hst_pressure.size();
    c.joy += out.joystick.size();
    c.gnss += out.gnss.size();
    if (first_imu && first_imu->size() < 10) first_imu->insert(first_imu->end(), out.imu.begin(), out.imu.end());
    for (const ImuSample& x : out.imu) {
      if (x.t > 1.0 && x.t < 3.5) {
        c.f_sum_parked += x.f_V;
        ++c.imu_parked;
      }
    }
    if (!out.lidar_ready) continue;
    ++c.frames;
    // At 0.45 m/s the machine moves < 2.3 cm in a frame; the frame-end pose is good to that.
    Eigen::Isometry3d X_IV = Eigen::Isometry3d::Identity();
    X_IV.linear() = s.q_IV.toRotationMatrix();
    X_IV.translation() = s.p_IV_I;
    const Eigen::Isometry3d X_IS = X_IV * suite.lidar().X_VS();
    for (const LidarPoint& p : out.lidar.points) {
      if (p.label == LidarLabel::kBlade) ++c.blade_points;
      if (p.label != LidarLabel::kGround) continue;
      ++c.ground_points;
      const Eigen::Vector3d p_I = X_IS * p.p_s.cast<double>();
      c.worst_ground_error =
          std::max(c.worst_ground_error, std::abs(p_I.z() - plant.terrain().surface_height(p_I.x(), p_I.y())));
    }
  }
  return c;
}

TEST(SensorSuite, EverySensorAtItsRateOnTheRealPlant) {
  const Counts c = run(1, 10.0);
  // 10 s at 1 ms steps from t = 1 ms: instants 0 … 10 s exclusive of those after the last step.
  EXPECT_NEAR(static_cast<double>(c.imu), 2000.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.joint), 1000.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.rpm), 1000.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.hst), 1000.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.joy), 500.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.gnss), 100.0, 1.0);
  EXPECT_NEAR(static_cast<double>(c.frames), 200.0, 1.0);
  // Parked on level ground the accelerometer reads +g on z (mean over 500 samples).
  const Eigen::Vector3d f = c.f_sum_parked / static_cast<double>(c.imu_parked);
  EXPECT_NEAR(f.z(), 9.81, 0.01);
  EXPECT_NEAR(f.head<2>().norm(), 0.0, 0.01);
  // Lidar ground points on the plant's terrain: range noise 15 mm (5 σ), pointing jitter
  // 0.5 mrad at up to ~20 m, and < 2.3 cm of motion within a frame.
  EXPECT_GT(c.ground_points, 200 * 800);
  EXPECT_LT(c.worst_ground_error, 0.075 + 0.05 + 0.023);
  EXPECT_GT(c.blade_points, 200 * 20);
}

TEST(SensorSuite, SameSeedSameSamples) {
  std::vector<ImuSample> a, b, other;
  run(5, 0.05, &a);
  run(5, 0.05, &b);
  run(6, 0.05, &other);
  ASSERT_GE(a.size(), 10U);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(a[i].f_V, b[i].f_V);
    EXPECT_EQ(a[i].w_IV_V, b[i].w_IV_V);
  }
  EXPECT_NE(a[3].f_V, other[3].f_V);
}

}  // namespace
}  // namespace dozer::sim::sensors
