// Map mirror: tiles decoded into the mirror, elevation lookup, and the nominal-path check.
#include "dozer/control_rt/map_mirror.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dozer/maptile/msg.hpp"

namespace dozer::control_rt {
namespace {

// A 64×64 tile of 0.2 m at key (0, 0): the plane z = 1 + 0.1·x, all cells observed.
dozer_msgs::msg::MapTile plane_tile(std::uint64_t revision = 1, std::uint32_t epoch = 1) {
  maptile::TileLayers l;
  l.resize(64, 64);
  for (int iy = 0; iy < 64; ++iy) {
    for (int ix = 0; ix < 64; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy * 64 + ix);
      l.z[i] = static_cast<float>(1.0 + 0.1 * (0.2 * ix + 0.1));  // cell centre x
      l.variance[i] = 1e-4F;
      l.age[i] = 0.0F;
    }
  }
  dozer_msgs::msg::MapTile m;
  maptile::TilePlacement where;
  EXPECT_TRUE(maptile::to_msg(l, where, m));
  m.revision(revision);
  m.map_epoch(epoch);
  return m;
}

// Path along +x from (1, 5): z_G(s) = z0 + 0.1 s over s in [0, 10].
PathBuffer line_path(double z0) {
  PathBuffer p;
  const spline::Segment seg{0.0, z0, 0.1, 0.0, 0.0};
  EXPECT_TRUE(p.curve.assign(&seg, 1, 10.0));
  p.start_x = 1.0;
  p.start_y = 5.0;
  p.heading = 0.0;
  p.valid = true;
  return p;
}

TEST(MapMirror, LooksUpCellsOfDecodedTiles) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile()));
  EXPECT_EQ(m.tiles(), 1u);
  // Cell (5, 25) holds x in [1.0, 1.2): centre 1.1 → 1.11 m (0.5 mm quantization).
  EXPECT_NEAR(m.elevation(1.05, 5.05), 1.11, 1e-3);
  EXPECT_TRUE(std::isnan(m.elevation(-0.1, 5.0)));  // outside every tile
}

TEST(MapMirror, PathOnTheMapIsAcceptedAndOneHalfMetreOffIsRejected) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile()));
  // On the plane: z at x = 1 + s is 1 + 0.1 (1 + s) = 1.1 + 0.1 s; cell centres differ ≤ 0.01 m.
  const PathCheck ok = m.check(line_path(1.1));
  EXPECT_TRUE(ok.accepted);
  EXPECT_GE(ok.checked, 50);  // 10 m / 0.2 m, all inside the 12.8 m tile
  EXPECT_EQ(ok.bad, 0);
  EXPECT_LT(ok.max_abs_dev, 0.02);
  const PathCheck off = m.check(line_path(1.6));
  EXPECT_FALSE(off.accepted);
  EXPECT_EQ(off.bad, off.checked);
  EXPECT_NEAR(off.max_abs_dev, 0.5, 0.02);
}

TEST(MapMirror, PathOverUnmappedGroundIsAcceptedUnchecked) {
  MapMirror m;
  const PathCheck c = m.check(line_path(7.0));
  EXPECT_TRUE(c.accepted);
  EXPECT_EQ(c.checked, 0);
}

TEST(MapMirror, NewerEpochReplacesOlderTilesAndFarTilesAreEvicted) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile(3, 1)));
  EXPECT_FALSE(m.add(plane_tile(1, 0)));  // an older epoch is refused
  ASSERT_TRUE(m.add(plane_tile(1, 2)));
  EXPECT_EQ(m.epoch(), 2u);
  EXPECT_EQ(m.tiles(), 1u);
  EXPECT_EQ(m.evict_far(1000.0, 0.0), 1u);  // centre (6.4, 6.4) is far beyond 150 m
  EXPECT_EQ(m.tiles(), 0u);
}

TEST(MapMirror, OlderRevisionIsRefusedUnlessItsGroundIsNewer) {
  MapMirror m;
  auto stamped = [](std::uint64_t revision, std::int32_t sec, float dz) {
    dozer_msgs::msg::MapTile t = plane_tile(revision);
    maptile::TileLayers l;
    EXPECT_TRUE(maptile::from_msg(t, l));
    for (float& z : l.z) z += dz;
    EXPECT_TRUE(maptile::to_msg(l, maptile::TilePlacement{}, t));
    t.revision(revision);
    t.map_epoch(1);
    t.stamp().sec(sec);
    return t;
  };
  ASSERT_TRUE(m.add(stamped(5, 100, 0.0F)));
  ASSERT_TRUE(m.add(stamped(4, 90, 1.0F)));  // a late, older copy: ours stays
  EXPECT_NEAR(m.elevation(1.05, 5.05), 1.11, 1e-3);
  // dozer-mapping evicted the tile without a store and rebuilt it: revision 1, newer ground.
  ASSERT_TRUE(m.add(stamped(1, 200, -0.5F)));
  EXPECT_NEAR(m.elevation(1.05, 5.05), 0.61, 1e-3);
  EXPECT_EQ(m.tiles(), 1u);
}

}  // namespace
}  // namespace dozer::control_rt
