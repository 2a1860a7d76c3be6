#include "dozer/sim/sensors/scan_pattern.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dozer::sim::sensors {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(ScanPattern, Yvt35lxFrameHas2590PointsIn210By40Degrees) {
  const std::vector<Beam> beams = make_scan_pattern(ScanPatternParams{});
  ASSERT_EQ(beams.size(), 2590U);
  double az_min = 10.0, az_max = -10.0, el_min = 10.0, el_max = -10.0;
  for (const Beam& b : beams) {
    az_min = std::min(az_min, b.azimuth);
    az_max = std::max(az_max, b.azimuth);
    el_min = std::min(el_min, b.elevation);
    el_max = std::max(el_max, b.elevation);
    EXPECT_NEAR(b.d_s.norm(), 1.0, 1e-12);
  }
  // The azimuth of a point sits half a point step inside the field edges: 210° · (1 - 1/2590).
  EXPECT_NEAR(az_max - az_min, 210.0 * kDeg, 0.1 * kDeg);
  EXPECT_NEAR(az_min, -105.0 * kDeg, 0.1 * kDeg);
  EXPECT_NEAR(el_max - el_min, 40.0 * kDeg, 1e-5);
}

TEST(ScanPattern, TimesAreIncreasingWithin50Ms) {
  const std::vector<Beam> beams = make_scan_pattern(ScanPatternParams{});
  EXPECT_EQ(beams.front().t, 0.0);
  EXPECT_LT(beams.back().t, 0.05);
  EXPECT_NEAR(beams.back().t, 0.05 * 2589.0 / 2590.0, 1e-12);
  for (std::size_t i = 1; i < beams.size(); ++i) ASSERT_GT(beams[i].t, beams[i - 1].t);
}

TEST(ScanPattern, LinesSweepUpThenDown) {
  const ScanPatternParams p;
  const std::vector<Beam> beams = make_scan_pattern(p);
  // Line 0 goes from the lowest to the highest elevation, line 1 back down.
  EXPECT_NEAR(beams[0].elevation, p.v_min, 1e-6);
  EXPECT_NEAR(beams[69].elevation, p.v_max, 1e-6);
  EXPECT_NEAR(beams[70].elevation, p.v_max, 1e-6);
  EXPECT_NEAR(beams[139].elevation, p.v_min, 1e-6);
  // Line centres are 210°/37 = 5.68° apart.
  EXPECT_NEAR(beams[105].azimuth - beams[35].azimuth, 210.0 / 37.0 * kDeg, 1e-5);
}

TEST(ScanPattern, InterlaceShiftsLinesByAFraction) {
  ScanPatternParams p;
  p.interlace = 4;
  const std::vector<Beam> f0 = make_scan_pattern(p, 0);
  const std::vector<Beam> f1 = make_scan_pattern(p, 1);
  const std::vector<Beam> f4 = make_scan_pattern(p, 4);
  EXPECT_NEAR(f1[35].azimuth - f0[35].azimuth, 210.0 / 37.0 / 4.0 * kDeg, 1e-5);
  EXPECT_EQ(f4[35].azimuth, f0[35].azimuth);
}

TEST(ScanPattern, RejectsEmptyPattern) {
  ScanPatternParams p;
  p.lines = 0;
  EXPECT_THROW(make_scan_pattern(p), std::invalid_argument);
}

TEST(ScanPattern, SpinningFrameIs1024ColumnsOf128ChannelsOver360By45DegreesAt10Hz) {
  const ScanPatternParams p = spinning_pattern();
  const std::vector<Beam> beams = make_scan_pattern(p);
  ASSERT_EQ(beams.size(), 131072U);
  EXPECT_EQ(p.frame_period, 0.1);
  // Column 0 sits half a column (360°/1024/2 = 0.176°) in from -180°, the last one as far from +180°.
  EXPECT_NEAR(beams.front().azimuth, (-180.0 + 180.0 / 1024.0) * kDeg, 1e-9);
  EXPECT_NEAR(beams.back().azimuth, (180.0 - 180.0 / 1024.0) * kDeg, 1e-9);
  // Channels top down, 45°/127 apart; every column fires all of them at once.
  EXPECT_NEAR(beams[0].elevation, 22.5 * kDeg, 1e-12);
  EXPECT_NEAR(beams[127].elevation, -22.5 * kDeg, 1e-12);
  EXPECT_NEAR(beams[0].elevation - beams[1].elevation, 45.0 / 127.0 * kDeg, 1e-12);
  EXPECT_EQ(beams[127].t, beams[0].t);
  EXPECT_NEAR(beams[128].t - beams[0].t, 0.1 / 1024.0, 1e-15);
  EXPECT_NEAR(beams[128].azimuth - beams[0].azimuth, 360.0 / 1024.0 * kDeg, 1e-12);
  EXPECT_LT(beams.back().t, 0.1);
  // Forward (+x_s) at the middle of the frame: columns 511 and 512 straddle azimuth 0.
  EXPECT_NEAR(beams[512 * 128].azimuth, 180.0 / 1024.0 * kDeg, 1e-12);
  EXPECT_NEAR(beams[512 * 128].t, 0.05, 1e-15);
  for (std::size_t i = 1; i < beams.size(); ++i) ASSERT_GE(beams[i].t, beams[i - 1].t);
  for (const Beam& b : beams) ASSERT_NEAR(b.d_s.norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace dozer::sim::sensors
