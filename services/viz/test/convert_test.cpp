// dozer-viz's conversions, checked by hand-derived values.
#include "dozer/viz/convert.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "dozer/dds/time.hpp"
#include "dozer/maptile/msg.hpp"

namespace dozer::viz {
namespace {

void set_pose(geometry_msgs::msg::Pose& p, double x, double y, double z, double yaw) {
  p.position().x(x);
  p.position().y(y);
  p.position().z(z);
  p.orientation().w(std::cos(yaw / 2));
  p.orientation().x(0.0);
  p.orientation().y(0.0);
  p.orientation().z(std::sin(yaw / 2));
}

dozer_msgs::msg::VehicleState state() {
  dozer_msgs::msg::VehicleState s;
  s.header().stamp(dds::to_msg(1'700'000'000'500'000'000));
  set_pose(s.pose_IV(), 10.0, 20.0, 1.8, M_PI / 2);  // facing north
  set_pose(s.pose_IE(), 10.0, 23.0, 0.1, M_PI / 2);  // edge 3 m ahead, 1.7 m below V
  return s;
}

TEST(VizTf, FourTransformsOfTheRep105Tree) {
  tf2_msgs::msg::TFMessage tf;
  Eigen::Isometry3d X_VS = Eigen::Isometry3d::Identity();
  X_VS.translation() = Eigen::Vector3d(1.0, 0.0, 2.5);
  ASSERT_TRUE(to_tf(state(), X_VS, Frames{}, tf));
  ASSERT_EQ(tf.transforms().size(), 4U);
  const auto& odom = tf.transforms()[0];
  EXPECT_EQ(odom.header().frame_id(), "map");
  EXPECT_EQ(odom.child_frame_id(), "odom");
  EXPECT_DOUBLE_EQ(odom.transform().rotation().w(), 1.0);
  const auto& base = tf.transforms()[1];
  EXPECT_EQ(base.header().frame_id(), "odom");
  EXPECT_EQ(base.child_frame_id(), "base_link");
  EXPECT_DOUBLE_EQ(base.transform().translation().y(), 20.0);
  EXPECT_NEAR(base.transform().rotation().z(), std::sin(M_PI / 4), 1e-12);
  EXPECT_EQ(base.header().stamp().sec(), 1'700'000'000);
  const auto& lidar = tf.transforms()[2];
  EXPECT_EQ(lidar.child_frame_id(), "lidar");
  EXPECT_DOUBLE_EQ(lidar.transform().translation().z(), 2.5);
  // The edge in V: 3 m ahead (x), 1.7 m down.
  const auto& blade = tf.transforms()[3];
  EXPECT_EQ(blade.header().frame_id(), "base_link");
  EXPECT_NEAR(blade.transform().translation().x(), 3.0, 1e-9);
  EXPECT_NEAR(blade.transform().translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(blade.transform().translation().z(), -1.7, 1e-9);
  EXPECT_NEAR(std::fabs(blade.transform().rotation().w()), 1.0, 1e-9);

  auto bad = state();
  bad.pose_IV().position().x(std::nan(""));
  EXPECT_FALSE(to_tf(bad, X_VS, Frames{}, tf));
}

TEST(VizPath, PosesAlongTheHeadingAtTheSplineHeight) {
  dozer_msgs::msg::NominalPath p;
  p.valid(true);
  p.start().x(1.0);
  p.start().y(2.0);
  p.heading(0.0);
  dozer_msgs::msg::PathSegment seg;
  seg.s0(0.0);
  seg.g0(0.5);
  seg.g1(0.1);  // z = 0.5 + 0.1 s
  p.segments().push_back(seg);
  p.s_end(2.0);
  nav_msgs::msg::Path out;
  ASSERT_TRUE(to_path(p, 0.5, Frames{}, out));
  ASSERT_EQ(out.poses().size(), 5U);  // s = 0, 0.5, ..., 2
  EXPECT_EQ(out.header().frame_id(), "map");
  EXPECT_DOUBLE_EQ(out.poses()[4].pose().position().x(), 3.0);
  EXPECT_DOUBLE_EQ(out.poses()[4].pose().position().y(), 2.0);
  EXPECT_NEAR(out.poses()[4].pose().position().z(), 0.7, 1e-12);
  // Pitched nose-up by atan(0.1): rotation about −y.
  EXPECT_NEAR(out.poses()[0].pose().orientation().y(), -std::sin(std::atan(0.1) / 2), 1e-12);
  p.valid(false);
  EXPECT_FALSE(to_path(p, 0.5, Frames{}, out));
  EXPECT_TRUE(out.poses().empty());
}

TEST(VizBlade, TheEdgeAcrossTheBladesWidth) {
  geometry_msgs::msg::PolygonStamped poly;
  ASSERT_TRUE(to_blade(state(), 3.2, 1.1, Frames{}, poly));
  ASSERT_EQ(poly.polygon().points().size(), 4U);
  // Facing north, the blade's y (left) is −x of I: the ends at x = 10 ∓ 1.6.
  EXPECT_NEAR(poly.polygon().points()[0].x(), 11.6F, 1e-4F);
  EXPECT_NEAR(poly.polygon().points()[1].x(), 8.4F, 1e-4F);
  EXPECT_NEAR(poly.polygon().points()[1].y(), 23.0F, 1e-4F);
  EXPECT_NEAR(poly.polygon().points()[2].z(), 1.2F, 1e-4F);
}

TEST(VizDiagnostics, LevelsFromHealthStateAndAge) {
  std::vector<dozer_msgs::msg::Health> hs(3);
  hs[0].service("dozer-control");
  hs[0].state(1);
  dozer_msgs::msg::Counter c;
  c.name("cycles");
  c.value(42);
  hs[0].counters().push_back(c);
  hs[1].service("dozer-mapping");
  hs[1].state(3);
  hs[1].faults().push_back("worker stalled");
  hs[2].service("dozer-sim");
  hs[2].state(1);
  const std::int64_t now = 10'000'000'000;
  diagnostic_msgs::msg::DiagnosticArray out;
  to_diagnostics(hs, {now, now, now - 5'000'000'000}, now, 2'000'000'000, Frames{}, out);
  ASSERT_EQ(out.status().size(), 3U);
  EXPECT_EQ(out.status()[0].level(), 0);
  EXPECT_EQ(out.status()[0].message(), "ok");
  ASSERT_EQ(out.status()[0].values().size(), 1U);
  EXPECT_EQ(out.status()[0].values()[0].value(), "42");
  EXPECT_EQ(out.status()[1].level(), 2);
  EXPECT_EQ(out.status()[1].message(), "worker stalled");
  EXPECT_EQ(out.status()[2].level(), 3);
  EXPECT_EQ(out.status()[2].message(), "no Health for 5000 ms");
}

dozer_msgs::msg::MapTile tile(std::int32_t ix, std::int32_t iy, float z, std::uint64_t revision) {
  maptile::TileLayers l;
  l.resize(8, 8);
  for (std::size_t i = 0; i < l.cells(); ++i) {
    l.z[i] = z;
    l.variance[i] = 0.01F;
    l.age[i] = 0.0F;
  }
  l.z[0] = std::nanf("");  // one cell never observed
  l.variance[0] = std::nanf("");
  l.age[0] = std::nanf("");
  maptile::TilePlacement where{ix, iy, ix * 1.6, iy * 1.6, 0.2F};
  dozer_msgs::msg::MapTile m;
  EXPECT_TRUE(maptile::to_msg(l, where, m));
  m.revision(revision);
  m.map_epoch(1);
  return m;
}

float cell(const foxglove_msgs::msg::Grid& g, std::uint32_t col, std::uint32_t row) {
  float v;
  std::memcpy(&v, g.data().data() + row * g.row_stride() + col * g.cell_stride(), 4);
  return v;
}

TEST(VizGrid, TilesLandOnTheirCellsAndOlderRevisionsAreRefused) {
  ElevationMirror mirror;
  ASSERT_TRUE(mirror.on_tile(tile(0, 0, 1.25F, 2)));
  ASSERT_TRUE(mirror.on_tile(tile(1, 0, -0.5F, 1)));
  EXPECT_FALSE(mirror.on_tile(tile(0, 0, 9.0F, 1)));  // older revision of a kept tile
  EXPECT_EQ(mirror.rejected(), 1U);
  foxglove_msgs::msg::Grid g;
  // ±1.6 m around (1.6, 0.8): corner (0, -0.8), 16 × 16 cells of 0.2 m.
  ASSERT_TRUE(mirror.to_grid(1.6, 0.8, 1.6, 0, Frames{}, g));
  EXPECT_EQ(g.column_count(), 16U);
  EXPECT_NEAR(g.pose().position().x(), 0.0, 1e-6);
  EXPECT_NEAR(g.pose().position().y(), -0.8, 1e-6);  // the tiles' float resolution
  EXPECT_EQ(g.data().size(), 16U * 16U * 4U);
  EXPECT_EQ(g.fields()[0].name(), "elevation");
  // Tile (0,0) cell (0,0) is unobserved → NaN at grid col 0, row 4 (y = 0 is 4 cells up).
  EXPECT_TRUE(std::isnan(cell(g, 0, 4)));
  EXPECT_NEAR(cell(g, 1, 4), 1.25F, 1e-3F);
  EXPECT_NEAR(cell(g, 8 + 1, 4), -0.5F, 1e-3F);  // tile (1,0) starts at x = 1.6: col 8
  EXPECT_TRUE(std::isnan(cell(g, 3, 0)));          // below y = 0: no tile
}

}  // namespace
}  // namespace dozer::viz
