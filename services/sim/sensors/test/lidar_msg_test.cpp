#include "dozer/sim/sensors/lidar_msg.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace dozer::sim::sensors {
namespace {

LidarFrame two_point_frame() {
  LidarFrame f;
  f.points.resize(3);
  f.points[0] = {Eigen::Vector3f(1.0F, -2.0F, 0.5F), 0.25F, 0.0F, LidarLabel::kGround};
  f.points[1].p_s = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  f.points[1].t = 0.01F;
  f.points[2] = {Eigen::Vector3f(3.0F, 0.0F, -1.0F), 0.5F, 0.04F, LidarLabel::kBlade};
  f.returns = 2;
  return f;
}

float float_at(const std::vector<std::uint8_t>& d, std::size_t offset) {
  float v = 0;
  std::memcpy(&v, d.data() + offset, 4);
  return v;
}

TEST(LidarMsg, LayoutIsFiveFloat32FieldsOf20Bytes) {
  sensor_msgs::msg::PointCloud2 msg;
  pack_point_cloud(two_point_frame(), 1'700'000'000'123'456'789, {}, msg);
  EXPECT_EQ(msg.header().stamp().sec(), 1'700'000'000);
  EXPECT_EQ(msg.header().stamp().nanosec(), 123'456'789U);
  EXPECT_EQ(msg.header().frame_id(), "lidar");
  ASSERT_EQ(msg.fields().size(), 5U);
  const char* names[] = {"x", "y", "z", "intensity", "t"};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(msg.fields()[i].name(), names[i]);
    EXPECT_EQ(msg.fields()[i].offset(), 4U * i);
    EXPECT_EQ(msg.fields()[i].datatype(), sensor_msgs::msg::PointField_Constants::FLOAT32);
    EXPECT_EQ(msg.fields()[i].count(), 1U);
  }
  EXPECT_EQ(msg.point_step(), 20U);
  EXPECT_EQ(msg.height(), 1U);
  EXPECT_EQ(msg.width(), 2U);
  EXPECT_EQ(msg.row_step(), 40U);
  EXPECT_FALSE(msg.is_bigendian());
  EXPECT_TRUE(msg.is_dense());
  ASSERT_EQ(msg.data().size(), 40U);
  // Little-endian 1.0f = 00 00 80 3f.
  EXPECT_EQ(msg.data()[0], 0x00);
  EXPECT_EQ(msg.data()[3], 0x3f);
  EXPECT_EQ(float_at(msg.data(), 4), -2.0F);
  EXPECT_EQ(float_at(msg.data(), 12), 0.25F);
  EXPECT_EQ(float_at(msg.data(), 20), 3.0F);
  EXPECT_EQ(float_at(msg.data(), 36), 0.04F);
}

TEST(LidarMsg, KeepNoReturnGivesNaNPointsAndNotDense) {
  sensor_msgs::msg::PointCloud2 msg;
  pack_point_cloud(two_point_frame(), -1, {"s", true}, msg);
  EXPECT_EQ(msg.header().stamp().sec(), -1);
  EXPECT_EQ(msg.header().stamp().nanosec(), 999'999'999U);
  EXPECT_EQ(msg.width(), 3U);
  EXPECT_FALSE(msg.is_dense());
  EXPECT_TRUE(std::isnan(float_at(msg.data(), 20)));
  EXPECT_EQ(float_at(msg.data(), 36), 0.01F);
}

}  // namespace
}  // namespace dozer::sim::sensors
