#include "dozer/sim/sensors/imu.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_state.hpp"

namespace dozer::sim::sensors {
namespace {

struct AxisStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d std = Eigen::Vector3d::Zero();
};

// Runs the IMU for `seconds` at a 1 ms step on a fixed state; returns mean/std of f and w.
std::pair<AxisStats, AxisStats> run(Imu& imu, PlantState s, double seconds, std::size_t* count = nullptr) {
  std::vector<ImuSample> out;
  for (int k = 0; k <= static_cast<int>(std::lround(seconds * 1000.0)); ++k) {
    s.t = k * 1e-3;
    imu.step(s, out);
  }
  if (count) *count = out.size();
  AxisStats f, w;
  for (const ImuSample& x : out) {
    f.mean += x.f_V;
    w.mean += x.w_IV_V;
  }
  const double n = static_cast<double>(out.size());
  f.mean /= n;
  w.mean /= n;
  for (const ImuSample& x : out) {
    f.std += (x.f_V - f.mean).cwiseAbs2();
    w.std += (x.w_IV_V - w.mean).cwiseAbs2();
  }
  f.std = (f.std / (n - 1)).cwiseSqrt();
  w.std = (w.std / (n - 1)).cwiseSqrt();
  return {f, w};
}

TEST(Imu, AtRestOnLevelGroundMeasuresPlusGOnZ) {
  ImuParams p;  // defaults: noise, bias walk and engine vibration on
  Imu imu(p, make_rng(1, 1));
  std::size_t n = 0;
  const auto [f, w] = run(imu, test::parked(), 60.0, &n);
  EXPECT_EQ(n, 12001U);  // 200 Hz for 60 s, both ends
  // The engine harmonic averages out; the bias walk of 2e-4 m/s²/√s drifts ~1.5e-3 in 60 s.
  EXPECT_NEAR(f.mean.z(), 9.81, 0.01);
  EXPECT_NEAR(f.mean.x(), 0.0, 0.01);
  EXPECT_NEAR(f.mean.y(), 0.0, 0.01);
  EXPECT_NEAR(w.mean.norm(), 0.0, 5e-4);
}

TEST(Imu, NoiseAndBiasMatchConfiguration) {
  ImuParams p;
  p.gyro = {Eigen::Vector3d(0.01, -0.02, 0.005), 0.0, 0.002};
  p.accel = {Eigen::Vector3d(0.1, 0.0, -0.05), 0.0, 0.03};
  p.engine_amplitude = 0.0;
  Imu imu(p, make_rng(2, 1));
  const auto [f, w] = run(imu, test::parked(), 100.0);
  // 20001 samples: the mean is within 3·σ/√n = 6e-4 (accel) and 4e-5 (gyro) of the bias.
  EXPECT_NEAR(f.mean.x(), 0.1, 7e-4);
  EXPECT_NEAR(f.mean.z(), 9.81 - 0.05, 7e-4);
  EXPECT_NEAR(w.mean.x(), 0.01, 5e-5);
  EXPECT_NEAR(w.mean.y(), -0.02, 5e-5);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(f.std[i], 0.03, 0.03 * 0.02);
    EXPECT_NEAR(w.std[i], 0.002, 0.002 * 0.02);
  }
}

TEST(Imu, EngineHarmonicHasConfiguredAmplitude) {
  ImuParams p;
  p.accel = {};
  p.gyro = {};
  p.engine_amplitude = 0.5;
  Imu imu(p, make_rng(3, 1));
  const auto [f, w] = run(imu, test::parked(), 20.0);
  // A sinusoid of amplitude A sampled off its period has std A/√2 on z and A/(3√2) on x.
  EXPECT_NEAR(f.std.z(), 0.5 / std::sqrt(2.0), 0.01);
  EXPECT_NEAR(f.std.x(), 0.5 / 3.0 / std::sqrt(2.0), 0.005);
  EXPECT_EQ(w.std.norm(), 0.0);
}

TEST(Imu, TrackVibrationGrowsWithGroundSpeed) {
  ImuParams p;
  p.accel = {};
  p.gyro = {};
  p.engine_amplitude = 0.0;
  p.track_accel_per_speed = 0.4;
  Imu imu(p, make_rng(4, 1));
  PlantState s = test::parked();
  s.ground_speed = {0.5, 0.5};
  const auto [f, w] = run(imu, s, 50.0);
  EXPECT_NEAR(f.std.y(), 0.4 * 0.5, 0.2 * 0.03);
  EXPECT_NEAR(w.std.y(), p.track_gyro_per_speed * 0.5, 0.005 * 0.03);
}

TEST(Imu, OutageDropsSamples) {
  ImuParams p;
  p.outages = {{0.5, 1.0}};
  Imu imu(p, make_rng(5, 1));
  std::size_t n = 0;
  run(imu, test::parked(), 2.0, &n);
  EXPECT_EQ(n, 401U - 100U);
}

}  // namespace
}  // namespace dozer::sim::sensors
