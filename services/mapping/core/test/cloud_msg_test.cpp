#include "dozer/mapping/cloud_msg.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace dozer::mapping {
namespace {

sensor_msgs::msg::PointCloud2 cloud(std::uint8_t time_type, const char* time_name) {
  sensor_msgs::msg::PointCloud2 m;
  m.header().stamp().sec(100);
  m.header().stamp().nanosec(500'000'000);
  const char* names[4] = {"x", "y", "z", time_name};
  m.fields().resize(4);
  for (std::uint32_t i = 0; i < 4; ++i) {
    m.fields()[i].name(names[i]);
    m.fields()[i].offset(4 * i);
    m.fields()[i].datatype(i < 3 ? sensor_msgs::msg::PointField_Constants::FLOAT32 : time_type);
    m.fields()[i].count(1);
  }
  m.height(1);
  m.width(2);
  m.point_step(20);  // 4 padding bytes
  m.row_step(40);
  m.data().resize(40);
  const float p0[3] = {1.0F, 2.0F, 3.0F};
  const float p1[3] = {-1.0F, 0.5F, 0.25F};
  std::memcpy(m.data().data(), p0, 12);
  std::memcpy(m.data().data() + 20, p1, 12);
  if (time_type == sensor_msgs::msg::PointField_Constants::UINT32) {
    const std::uint32_t t1 = 25'000'000;  // 25 ms
    std::memcpy(m.data().data() + 20 + 12, &t1, 4);
  } else {
    const float t1 = 0.025F;
    std::memcpy(m.data().data() + 20 + 12, &t1, 4);
  }
  return m;
}

TEST(CloudMsg, ReadsPointsAndTimesInOrder) {
  CloudBuffer b;
  ASSERT_EQ(from_msg(cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t"), b), "");
  EXPECT_DOUBLE_EQ(b.stamp, 100.5);
  ASSERT_EQ(b.x.size(), 2U);
  EXPECT_FLOAT_EQ(b.x[1], -1.0F);
  EXPECT_FLOAT_EQ(b.z[0], 3.0F);
  ASSERT_EQ(b.t.size(), 2U);
  EXPECT_FLOAT_EQ(b.t[1], 0.025F);
  ASSERT_EQ(from_msg(cloud(sensor_msgs::msg::PointField_Constants::UINT32, "t"), b), "");
  EXPECT_NEAR(b.t[1], 0.025F, 1e-9F);
}

TEST(CloudMsg, RefusesInconsistentClouds) {
  CloudBuffer b;
  auto m = cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t");
  m.data().resize(30);
  EXPECT_NE(from_msg(m, b), "");
  m = cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t");
  m.fields()[0].datatype(sensor_msgs::msg::PointField_Constants::FLOAT64);
  EXPECT_NE(from_msg(m, b), "");
  m = cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t");
  m.is_bigendian(true);
  EXPECT_NE(from_msg(m, b), "");
  m = cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t");
  m.point_step(8);
  m.row_step(16);
  EXPECT_NE(from_msg(m, b), "");
}

// Issue 13: width 0 and height 0xFFFFFFFF with no data passed every size check (0 · step ≤
// row_step, row_step · height = 0 ≤ 0 bytes) and kept the mapping worker in the row loop for
// 38 s. Such a cloud has no points to give: it is refused, before any row is visited.
TEST(CloudMsg, RefusesRowsWithoutColumns) {
  CloudBuffer b;
  auto m = cloud(sensor_msgs::msg::PointField_Constants::FLOAT32, "t");
  m.width(0);
  m.height(0xFFFFFFFFu);
  m.row_step(0);
  m.data().clear();
  EXPECT_EQ(from_msg(m, b), "width 0 with height 4294967295");
  EXPECT_TRUE(b.x.empty());
  // The same rows with a row_step and data for them are refused as well (no columns).
  m.height(3);
  m.row_step(40);
  m.data().resize(120);
  EXPECT_EQ(from_msg(m, b), "width 0 with height 3");
  // A cloud without rows or columns is an empty frame, as before.
  m.height(0);
  m.row_step(0);
  m.data().clear();
  EXPECT_EQ(from_msg(m, b), "");
  EXPECT_TRUE(b.x.empty());
}

}  // namespace
}  // namespace dozer::mapping
