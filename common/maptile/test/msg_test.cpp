#include "dozer/maptile/msg.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::maptile {
namespace {

TEST(MapTileMsg, FillsEveryFieldAndRoundTrips) {
  TileLayers in;
  in.resize(64, 64);
  for (std::size_t i = 0; i < in.cells(); i += 3) {
    in.z[i] = static_cast<float>(1.0 + 0.001 * static_cast<double>(i));
    in.variance[i] = 1e-4F;
    in.age[i] = 2.5F;
  }
  dozer_msgs::msg::MapTile msg;
  const TilePlacement where{-2, 3, -25.6, 38.4, 0.2F};
  ASSERT_TRUE(to_msg(in, where, msg));
  EXPECT_EQ(msg.tile_ix(), -2);
  EXPECT_EQ(msg.tile_iy(), 3);
  EXPECT_DOUBLE_EQ(msg.origin_x(), -25.6);
  EXPECT_EQ(msg.cells_x(), 64);
  EXPECT_EQ(msg.encoding(), dozer_msgs::msg::MapTile_Constants::ENCODING_Q_DELTA_ZSTD);
  TileLayers out;
  const Result r = from_msg(msg, out);
  ASSERT_TRUE(r) << r.detail;
  EXPECT_NEAR(out.z[300], in.z[300], 6e-4);
  EXPECT_TRUE(std::isnan(out.z[1]));
}

TEST(MapTileMsg, OptionsReachTheEncoder) {
  TileLayers in;
  in.resize(16, 16);
  for (std::size_t i = 0; i < in.cells(); ++i) {
    in.z[i] = 2.0F;
    in.variance[i] = 3e-5F;
    in.age[i] = 1.0F;
  }
  dozer_msgs::msg::MapTile msg;
  ASSERT_TRUE(to_msg(in, TilePlacement{}, msg, EncodeOptions{.version = 3, .var_codes_per_octave = 8}));
  ASSERT_GE(msg.data().size(), kHeaderBytes);
  EXPECT_EQ(msg.data()[4], 3);
  EXPECT_EQ(msg.data()[5], 8);
  TileLayers out;
  ASSERT_TRUE(from_msg(msg, out));
  EXPECT_NEAR(static_cast<double>(out.variance[7]) / 3e-5, 1.0, 0.045);
  ASSERT_TRUE(to_msg(in, TilePlacement{}, msg, EncodeOptions{.version = 2}));
  EXPECT_EQ(msg.data()[4], 2);
  ASSERT_TRUE(from_msg(msg, out));
}

TEST(MapTileMsg, RejectsOtherEncodingAndDisagreeingDims) {
  TileLayers in;
  in.resize(8, 8);
  dozer_msgs::msg::MapTile msg;
  ASSERT_TRUE(to_msg(in, TilePlacement{}, msg));
  TileLayers out;
  msg.cells_x(16);
  EXPECT_EQ(from_msg(msg, out).error, Error::kWrongSize);
  msg.cells_x(8);
  msg.encoding(dozer_msgs::msg::MapTile_Constants::ENCODING_RAW_F32);
  EXPECT_EQ(from_msg(msg, out).error, Error::kBadHeader);
}

}  // namespace
}  // namespace dozer::maptile
