#include "dozer/sim/sensors/sensors_config.hpp"

#include <gtest/gtest.h>

#include "dozer/config/config.hpp"

namespace dozer::sim::sensors {
namespace {

TEST(SensorsConfig, EmptyGivesDefaults) {
  const SensorsConfig c = load_sensors(YAML::Node());
  EXPECT_EQ(c.imu.rate_hz, 200.0);
  EXPECT_EQ(c.gnss.rate_hz, 10.0);
  EXPECT_EQ(c.lidar.pattern.lines * c.lidar.pattern.points_per_line, 2590);
  EXPECT_TRUE(c.lidar_enabled);
}

TEST(SensorsConfig, ReadsEverySection) {
  const SensorsConfig c = load_sensors_string(R"(
imu:
  gyro: {bias: [0.001, 0.0, -0.002], sigma: 0.003}
  accel: {bias_walk: 0.0005}
  outages: [{t_begin: 10, t_end: 12}]
lift_joint: {angle: {sigma: 0.002}, angle_step: 0.0005}
track_rpm: {noise: {sigma: 0.3}, step: 0.25}
hst_pressure: {lag: 0.02}
joystick: {rate_hz: 20}
gnss:
  latency: 0.1
  episodes:
    - {t_begin: 0, quality: fixed}
    - {t_begin: 30, quality: float}
    - {t_begin: 40, quality: lost}
lidar_enabled: false
lidar:
  pattern: {interlace: 4}
  sigma_range: 0.02
  dust: {rate_hz: 50}
)");
  EXPECT_EQ(c.imu.gyro.bias.z(), -0.002);
  EXPECT_EQ(c.imu.gyro.sigma, 0.003);
  EXPECT_EQ(c.imu.accel.bias_walk, 0.0005);
  ASSERT_EQ(c.imu.outages.size(), 1U);
  EXPECT_EQ(c.imu.outages[0].t_end, 12.0);
  EXPECT_EQ(c.lift_joint.angle_step, 0.0005);
  EXPECT_EQ(c.track_rpm.noise.sigma, 0.3);
  EXPECT_EQ(c.hst_pressure.lag, 0.02);
  EXPECT_EQ(c.joystick.rate_hz, 20.0);
  ASSERT_EQ(c.gnss.episodes.size(), 3U);
  EXPECT_EQ(c.gnss.episodes[1].quality, FixQuality::kFloat);
  EXPECT_EQ(c.gnss.episodes[2].quality, FixQuality::kLost);
  EXPECT_FALSE(c.lidar_enabled);
  EXPECT_EQ(c.lidar.pattern.interlace, 4);
  EXPECT_EQ(c.lidar.sigma_range, 0.02);
  EXPECT_EQ(c.lidar.dust.rate_hz, 50.0);
  EXPECT_EQ(c.lidar.range_max, 35.0);  // untouched default
}

TEST(SensorsConfig, ModelSpinningStartsFromTheSpinningDefaults) {
  const SensorsConfig c = load_sensors_string("lidar: {pattern: {model: spinning}}");
  EXPECT_EQ(c.lidar.pattern.model, ScanModel::kSpinning);
  EXPECT_EQ(c.lidar.pattern.lines, 1024);
  EXPECT_EQ(c.lidar.pattern.points_per_line, 128);
  EXPECT_EQ(c.lidar.pattern.frame_period, 0.1);
  // Keys after the model change the preset.
  const SensorsConfig d = load_sensors_string("lidar: {pattern: {model: spinning, lines: 512, frame_period: 0.05}}");
  EXPECT_EQ(d.lidar.pattern.lines, 512);
  EXPECT_EQ(d.lidar.pattern.points_per_line, 128);
  EXPECT_EQ(d.lidar.pattern.frame_period, 0.05);
  EXPECT_THROW(load_sensors_string("lidar: {pattern: {model: spinning, interlace: 2}}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("lidar: {pattern: {model: velodyne}}"), dozer::config::Error);
  const SensorsConfig z = load_sensors_string("lidar: {pattern: {model: zigzag}}");
  EXPECT_EQ(z.lidar.pattern.lines * z.lidar.pattern.points_per_line, 2590);
}

TEST(SensorsConfig, RejectsUnknownKeysAndBadValues) {
  EXPECT_THROW(load_sensors_string("imu: {rate: 100}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("lidar: {sigma_range: -0.01}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("gnss: {episodes: [{t_begin: 0, quality: rtk}]}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("gnss: {episodes: [{t_begin: 5, quality: fixed}, {t_begin: 1, quality: lost}]}"),
               dozer::config::Error);
  EXPECT_THROW(load_sensors_string("lidar: {outages: [{t_begin: 3, t_end: 1}]}"), dozer::config::Error);
  // Mounts and the origin of I are the machine description's, not a scenario's sensor keys.
  EXPECT_THROW(load_sensors_string("gnss: {p_VA_V: [0, 0, 1]}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("gnss: {origin: {lat_deg: 60}}"), dozer::config::Error);
  EXPECT_THROW(load_sensors_string("lidar: {rpy_VS: [0, 0.4, 0]}"), dozer::config::Error);
  try {
    load_sensors_string("track_rpm:\n  step: -1\n", "scenario.yaml");
    FAIL() << "no error";
  } catch (const dozer::config::Error& e) {
    EXPECT_EQ(e.path(), "track_rpm.step");
  }
}

TEST(SensorsConfig, RoundTripsThroughToYaml) {
  SensorsConfig c;
  c.gnss.episodes = {{0.0, FixQuality::kFixed}, {5.0, FixQuality::kLost}};
  c.lidar.dust.rate_hz = 12.5;
  const SensorsConfig back = load_sensors_string(dozer::config::to_yaml(c));
  ASSERT_EQ(back.gnss.episodes.size(), 2U);
  EXPECT_EQ(back.gnss.episodes[1].quality, FixQuality::kLost);
  EXPECT_EQ(back.lidar.dust.rate_hz, 12.5);
  EXPECT_EQ(back.imu.gyro.sigma, c.imu.gyro.sigma);
}

}  // namespace
}  // namespace dozer::sim::sensors

#ifdef DOZER_HAVE_SIM_CONFIG
#include <filesystem>

#include "dozer/sim/sim_config.hpp"

namespace dozer::sim::sensors {
namespace {

TEST(SensorsConfig, EveryShippedScenarioHasAValidSensorsSection) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(DOZER_SOURCE_DIR) / "config/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    const ScenarioFile f = load_scenario(e.path());
    EXPECT_NO_THROW(load_sensors(f.sensors.node, e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

}  // namespace
}  // namespace dozer::sim::sensors
#endif
