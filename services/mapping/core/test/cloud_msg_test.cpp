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

// view_msg reads the message's own bytes: the view's points are the buffer's (no copy), and
// equal what from_msg copies out, for every time encoding and for padded rows.
TEST(CloudMsg, ViewReadsTheBufferInPlaceAndAgreesWithTheCopy) {
  using sensor_msgs::msg::PointField_Constants::FLOAT32;
  using sensor_msgs::msg::PointField_Constants::UINT32;
  const auto m = cloud(FLOAT32, "t");
  CloudBuffer scratch;
  CloudView v;
  ASSERT_EQ(view_msg(m, scratch, v), "");
  EXPECT_DOUBLE_EQ(v.stamp, 100.5);
  ASSERT_EQ(v.size(), 2U);
  EXPECT_EQ(v.x.stride(), 20U);
  EXPECT_TRUE(scratch.x.empty());  // nothing copied
  EXPECT_TRUE(scratch.t.empty());
  EXPECT_FLOAT_EQ(v.x[1], -1.0F);
  EXPECT_FLOAT_EQ(v.z[0], 3.0F);
  EXPECT_FLOAT_EQ(v.t[1], 0.025F);
  // In place: a byte changed in the message shows in the view.
  auto m2 = m;
  ASSERT_EQ(view_msg(m2, scratch, v), "");
  const float moved = 7.0F;
  std::memcpy(m2.data().data() + 20, &moved, 4);
  EXPECT_FLOAT_EQ(v.x[1], 7.0F);
  // UINT32 nanoseconds: only the times are converted, into scratch.t.
  ASSERT_EQ(view_msg(cloud(UINT32, "t"), scratch, v), "");
  EXPECT_TRUE(scratch.x.empty());
  ASSERT_EQ(scratch.t.size(), 2U);
  EXPECT_NEAR(v.t[1], 0.025F, 1e-9F);
  // Two rows padded by 8 bytes each: no single stride, so the copy.
  auto padded = cloud(FLOAT32, "t");
  padded.width(1);
  padded.height(2);
  padded.row_step(28);
  padded.data().assign(56, 0);
  const float q0[4] = {1.0F, 2.0F, 3.0F, 0.0F};
  const float q1[4] = {4.0F, 5.0F, 6.0F, 0.01F};
  std::memcpy(padded.data().data(), q0, 16);
  std::memcpy(padded.data().data() + 28, q1, 16);
  ASSERT_EQ(view_msg(padded, scratch, v), "");
  ASSERT_EQ(v.size(), 2U);
  EXPECT_FLOAT_EQ(v.x[1], 4.0F);
  EXPECT_FLOAT_EQ(v.t[1], 0.01F);
  CloudBuffer copy;
  ASSERT_EQ(from_msg(padded, copy), "");
  EXPECT_EQ(copy.z, (std::vector<float>{3.0F, 6.0F}));
  // Refused with from_msg's reason.
  auto bad = cloud(FLOAT32, "t");
  bad.data().resize(30);
  EXPECT_EQ(view_msg(bad, scratch, v), from_msg(bad, copy));
  EXPECT_NE(view_msg(bad, scratch, v), "");
  EXPECT_EQ(v.size(), 0U);
}

}  // namespace
}  // namespace dozer::mapping
