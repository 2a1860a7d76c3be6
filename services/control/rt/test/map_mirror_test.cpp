// Map mirror: tiles checked and decoded into the mirror, elevation lookup, the nominal path's
// bounds and its check against the mirrored terrain (issue 12 item 2: each rule).
#include "dozer/control_rt/map_mirror.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::control_rt {
namespace {

constexpr std::int64_t kNow = 1'800'000'000LL * 1'000'000'000;  // [ns] Unix, "now" of the tests
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 64×64 tile of 0.2 m at key (kx, ky): the plane z = 1 + 0.1·x, all cells observed.
dozer_msgs::msg::MapTile plane_tile(std::uint64_t revision = 1,
                                    std::uint32_t epoch = 1,
                                    std::int32_t kx = 0,
                                    std::int32_t ky = 0) {
  maptile::TileLayers l;
  l.resize(64, 64);
  for (int iy = 0; iy < 64; ++iy) {
    for (int ix = 0; ix < 64; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy * 64 + ix);
      l.z[i] = static_cast<float>(1.0 + 0.1 * (kx * 12.8 + 0.2 * ix + 0.1));  // cell centre x
      l.variance[i] = 1e-4F;
      l.age[i] = 0.0F;
    }
  }
  dozer_msgs::msg::MapTile m;
  maptile::TilePlacement where;
  where.tile_ix = kx;
  where.tile_iy = ky;
  where.origin_x = kx * 12.8;
  where.origin_y = ky * 12.8;
  EXPECT_TRUE(maptile::to_msg(l, where, m));
  m.revision(revision);
  m.map_epoch(epoch);
  m.stamp().sec(static_cast<std::int32_t>(kNow / 1'000'000'000 - 10));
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

// The same as a message stamped `age` [s] before kNow.
dozer_msgs::msg::NominalPath path_msg(double z0, double age = 0.2) {
  const PathBuffer b = line_path(z0);
  dozer_msgs::msg::NominalPath m;
  spline::to_msg(b.curve, m);
  m.start().x(b.start_x);
  m.start().y(b.start_y);
  m.heading(b.heading);
  m.valid(true);
  const auto stamp = kNow - static_cast<std::int64_t>(age * 1e9);
  m.header().stamp().sec(static_cast<std::int32_t>(stamp / 1'000'000'000));
  m.header().stamp().nanosec(static_cast<std::uint32_t>(stamp % 1'000'000'000));
  return m;
}

// path_msg(1.1) with other segments.
dozer_msgs::msg::NominalPath with(const std::vector<spline::Segment>& segs, double s_end) {
  auto p = path_msg(1.1);
  p.segments().clear();
  for (const auto& g : segs) {
    dozer_msgs::msg::PathSegment s;
    s.s0(g.s0);
    s.g0(g.g0);
    s.g1(g.g1);
    s.g2(g.g2);
    s.g3(g.g3);
    p.segments().push_back(s);
  }
  p.s_end(s_end);
  return p;
}

TEST(MapMirror, LooksUpCellsOfDecodedTiles) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile(), kNow));
  ASSERT_TRUE(m.add(plane_tile(1, 1, -1, 0), kNow));
  EXPECT_EQ(m.tiles(), 2u);
  // Cell (5, 25) holds x in [1.0, 1.2): centre 1.1 → 1.11 m (0.5 mm quantization).
  EXPECT_NEAR(m.elevation(1.05, 5.05), 1.11, 1e-3);
  // Key (−1, 0): x in [−12.8, 0); the cell of x = −0.1 has its centre at −0.1.
  EXPECT_NEAR(m.elevation(-0.1, 5.0), 0.99, 1e-3);
  EXPECT_TRUE(std::isnan(m.elevation(-13.0, 5.0)));  // outside every tile
  EXPECT_TRUE(std::isnan(m.elevation(kNaN, 5.0)));
  EXPECT_TRUE(std::isnan(m.elevation(1e300, -1e300)));
}

TEST(MapMirror, TileGeometryMustBeTheConfiguredOne) {
  MapMirror m;
  auto refused = [&](const dozer_msgs::msg::MapTile& t) {
    const TileVerdict v = m.add(t, kNow);
    EXPECT_EQ(v.reason, TileReject::kGeometry) << v.detail;
    return !v;
  };
  // 1024×1024 cells declared (and encoded: a valid tile of another geometry) — never decoded.
  {
    maptile::TileLayers l;
    l.resize(1024, 1024);
    l.z[0] = 0.0F;
    l.variance[0] = 1e-4F;
    l.age[0] = 0.0F;
    dozer_msgs::msg::MapTile t;
    ASSERT_TRUE(maptile::to_msg(l, maptile::TilePlacement{}, t));
    t.revision(1);
    t.map_epoch(1);
    EXPECT_LT(t.data().size(), 2000u);  // a few hundred bytes
    EXPECT_TRUE(refused(t));
  }
  auto t = plane_tile();
  t.resolution(std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(refused(t));
  t = plane_tile();
  t.resolution(0.25F);
  EXPECT_TRUE(refused(t));
  t = plane_tile();
  t.origin_x(kNaN);
  EXPECT_TRUE(refused(t));
  t = plane_tile();
  t.origin_y(12.8);  // key (0, 0) but the origin of (0, 1)
  EXPECT_TRUE(refused(t));
  t = plane_tile();
  t.encoding(0);
  EXPECT_TRUE(refused(t));
  t = plane_tile();
  t.revision(0);
  EXPECT_TRUE(refused(t));
  EXPECT_EQ(m.tiles(), 0u);
  EXPECT_TRUE(m.add(plane_tile(), kNow));
}

TEST(MapMirror, FutureStampFarKeyFullMirrorAndBadDataAreRefused) {
  MapCheckParams p;
  p.max_tiles = 2;
  MapMirror m(p);
  auto t = plane_tile();
  t.stamp().sec(static_cast<std::int32_t>(kNow / 1'000'000'000 + 2));  // 2 s ahead (tolerance 1 s)
  EXPECT_EQ(m.add(t, kNow).reason, TileReject::kStamp);
  m.set_machine(6.4, 6.4);
  EXPECT_EQ(m.add(plane_tile(1, 1, 20, 0), kNow).reason, TileReject::kFar);  // centre 256 m away
  EXPECT_TRUE(m.add(plane_tile(1, 1, 0, 0), kNow));
  EXPECT_TRUE(m.add(plane_tile(1, 1, 1, 0), kNow));
  EXPECT_EQ(m.add(plane_tile(1, 1, 0, 1), kNow).reason, TileReject::kFull);
  EXPECT_TRUE(m.add(plane_tile(2, 1, 1, 0), kNow));  // a mirrored key is still updated
  t = plane_tile(3);
  t.checksum(t.checksum() ^ 1U);
  EXPECT_EQ(m.add(t, kNow).reason, TileReject::kDecode);
  EXPECT_EQ(m.tiles(), 2u);
}

TEST(MapMirror, PathOnTheMapIsAcceptedAndOneHalfMetreOffIsRejected) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile(), kNow));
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
  EXPECT_FALSE(m.check(line_path(0.6)).accepted);  // 0.5 m below ground
}

TEST(MapMirror, PathCheckIsBoundedByCount) {
  MapCheckParams p;
  p.max_check_points = 100;
  MapMirror m(p);
  ASSERT_TRUE(m.add(plane_tile(), kNow));
  // s so large that s + step == s: the old loop never ended. Bounded here by max_check_points.
  PathBuffer b;
  const spline::Segment seg{1e17, 1.1, 0.0, 0.0, 0.0};
  ASSERT_TRUE(b.curve.assign(&seg, 1, 1e17 + 1e3));
  b.valid = true;
  const auto t0 = std::chrono::steady_clock::now();
  const PathCheck c = m.check(b);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_EQ(c.checked, 0);  // nowhere near the tile
  // s over ±1e12: at most 100 points as well.
  const spline::Segment wide[2] = {{-1e12, 1.1, 0.0, 0.0, 0.0}, {0.0, 1.1, 0.0, 0.0, 0.0}};
  ASSERT_TRUE(b.curve.assign(wide, 2, 1e12));
  EXPECT_LE(m.check(b).checked, 100);
}

TEST(MapMirror, PathOverUnmappedGroundIsAcceptedUnchecked) {
  MapMirror m;
  const PathCheck c = m.check(line_path(7.0));
  EXPECT_TRUE(c.accepted);
  EXPECT_EQ(c.checked, 0);
}

TEST(MapMirror, PathStampBounds) {
  MapMirror m;
  auto reason = [&](const dozer_msgs::msg::NominalPath& p) { return m.bounds(p, kNow).reason; };
  EXPECT_EQ(reason(path_msg(1.1)), PathReject::kNone);
  // A year ahead, 2 s ahead, older than its age limit (1.5 s); 0.5 s ahead is tolerated.
  EXPECT_EQ(reason(path_msg(1.1, -365.0 * 86400.0)), PathReject::kStamp);
  EXPECT_EQ(reason(path_msg(1.1, -2.0)), PathReject::kStamp);
  EXPECT_EQ(reason(path_msg(1.1, 2.0)), PathReject::kStamp);
  EXPECT_EQ(reason(path_msg(1.1, -0.5)), PathReject::kNone);
}

TEST(MapMirror, PathShapeBoundsKnotsAndSRange) {
  MapMirror m;
  auto reason = [&](const dozer_msgs::msg::NominalPath& p) { return m.bounds(p, kNow).reason; };
  EXPECT_EQ(reason(with({{-1e12, 1.1}, {0.0, 1.1}}, 1e12)), PathReject::kShape);
  std::vector<spline::Segment> dense;
  for (int k = 0; k < 256; ++k) dense.push_back({k * 1e-3, 1.1});
  EXPECT_EQ(reason(with(dense, 0.256)), PathReject::kShape);  // knots 1 mm apart
  std::vector<spline::Segment> sparse;
  for (int k = 0; k < 8; ++k) sparse.push_back({k * 625.0, 1.1});
  EXPECT_EQ(reason(with(sparse, 5000.0)), PathReject::kShape);  // 5 km
  EXPECT_EQ(reason(with({{60.0, 1.1}}, 70.0)), PathReject::kNone);
  EXPECT_EQ(reason(with({{150.0, 1.1}}, 160.0)), PathReject::kShape);  // beyond max_abs_s
  EXPECT_EQ(reason(with({}, 10.0)), PathReject::kShape);
  MapCheckParams few;
  few.path.max_segments = 4;
  std::vector<spline::Segment> five;
  for (int k = 0; k < 5; ++k) five.push_back({k * 1.0, 1.1});
  EXPECT_EQ(MapMirror(few).bounds(with(five, 5.0), kNow).reason, PathReject::kShape);
  five.pop_back();
  EXPECT_EQ(MapMirror(few).bounds(with(five, 5.0), kNow).reason, PathReject::kNone);
}

TEST(MapMirror, PathValueBoundsOverTheWholeRange) {
  MapMirror m;
  auto reason = [&](const dozer_msgs::msg::NominalPath& p) { return m.bounds(p, kNow).reason; };
  EXPECT_EQ(reason(with({{0.0, 1.1, 50.0, 1e4, 1e6}}, 10.0)), PathReject::kValues);  // huge
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 1e300, 0.0}}, 10.0)), PathReject::kValues);
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 0.0, 1e300}}, 10.0)), PathReject::kValues);
  EXPECT_EQ(reason(with({{0.0, kNaN, 0.0, 0.0, 0.0}}, 10.0)), PathReject::kValues);
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.5, 0.0, 0.0}}, 10.0)), PathReject::kNone);
  EXPECT_EQ(reason(with({{0.0, 1.1, 2.6, 0.0, 0.0}}, 10.0)), PathReject::kNone);  // a ledge's face
  EXPECT_EQ(reason(with({{0.0, 1.1, 4.5, 0.0, 0.0}}, 10.0)), PathReject::kValues);  // slope 4.5
  // 0.003 s³ over [0, 10]: slope 0.009 s², 0.9 at the end — within; 0.03 s³: 9 — beyond.
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 0.0, 0.003}}, 10.0)), PathReject::kNone);
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 0.0, 0.03}}, 10.0)), PathReject::kValues);
  // The slope's extreme inside a segment: g1 = 0.5, g2 = 1.2, g3 = −0.08 on [0, 10] has
  // dz/ds = 0.5 + 2.4 s − 0.24 s², 6.5 at s = 5 (ends: 0.5 and 0.5).
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.5, 1.2, -0.08}}, 10.0)), PathReject::kValues);
  // z's extreme inside: g1 = 0.9, g2 = −0.09 peaks at s = 5 (+2.25 m), ends at 1.1 m: a 3 m
  // bound catches the peak only (3.35 m).
  MapCheckParams low;
  low.path.max_abs_z = 3.0;
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.9, -0.09, 0.0}}, 10.0)), PathReject::kNone);
  EXPECT_EQ(MapMirror(low).bounds(with({{0.0, 1.1, 0.9, -0.09, 0.0}}, 10.0), kNow).reason,
            PathReject::kValues);
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 40.0, 0.0}}, 0.02)), PathReject::kNone);  // curvature 80
  EXPECT_EQ(reason(with({{0.0, 1.1, 0.0, 60.0, 0.0}}, 0.02)), PathReject::kValues);  // curvature 120
  auto bad_start = path_msg(1.1);
  bad_start.heading(kNaN);
  EXPECT_EQ(reason(bad_start), PathReject::kValues);
  bad_start = path_msg(1.1);
  bad_start.start().x(kNaN);
  EXPECT_EQ(reason(bad_start), PathReject::kValues);
}

TEST(MapMirror, PathStartFarFromTheMachineIsRefused) {
  MapMirror m;
  EXPECT_EQ(m.bounds(path_msg(1.1), kNow).reason, PathReject::kNone);  // position unknown yet
  m.set_machine(501.0, 5.0);
  EXPECT_EQ(m.bounds(path_msg(1.1), kNow).reason, PathReject::kFar);
  m.set_machine(3.0, 5.0);
  EXPECT_EQ(m.bounds(path_msg(1.1), kNow).reason, PathReject::kNone);
}

TEST(MapMirror, AnotherEpochResetsTheMirrorAndFarTilesAreEvicted) {
  MapMirror m;
  ASSERT_TRUE(m.add(plane_tile(3, 1), kNow));
  ASSERT_TRUE(m.add(plane_tile(1, 1, 1, 0), kNow));
  EXPECT_EQ(m.tiles(), 2u);
  // A new epoch (from the pinned writer: DdsIntake lets no other through) drops the old tiles,
  // whichever way the epoch went (a restarted mapping may count from 1 again).
  ASSERT_TRUE(m.add(plane_tile(1, 0), kNow));
  EXPECT_EQ(m.epoch(), 0u);
  EXPECT_EQ(m.tiles(), 1u);
  ASSERT_TRUE(m.add(plane_tile(1, 2), kNow));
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
  ASSERT_TRUE(m.add(stamped(5, 100, 0.0F), kNow));
  ASSERT_TRUE(m.add(stamped(4, 90, 1.0F), kNow));  // a late, older copy: ours stays
  EXPECT_NEAR(m.elevation(1.05, 5.05), 1.11, 1e-3);
  // dozer-mapping evicted the tile without a store and rebuilt it: revision 1, newer ground.
  ASSERT_TRUE(m.add(stamped(1, 200, -0.5F), kNow));
  EXPECT_NEAR(m.elevation(1.05, 5.05), 0.61, 1e-3);
  EXPECT_EQ(m.tiles(), 1u);
}

TEST(MapMirror, ConfigLimitsAreReadAndBadValuesNameTheKey) {
  const auto p = config::load_string<MapCheckParams>(
      "tile_cells: 32\nmax_tiles: 100\npath:\n  max_slope: 0.5\n  max_segments: 64\n", "control");
  EXPECT_EQ(p.tile_cells, 32);
  EXPECT_EQ(p.max_tiles, 100);
  EXPECT_EQ(p.path.max_slope, 0.5);
  EXPECT_EQ(p.path.max_segments, 64);
  for (const char* bad :
       {"path:\n  max_slope: .inf\n", "path:\n  max_future_stamp: .nan\n", "tile_resolution: 0\n",
        "max_tiles_per_wake: 0\n", "path:\n  max_segments: 257\n", "max_check_points: -1\n",
        "keep_radius: .inf\n"}) {
    try {
      config::load_string<MapCheckParams>(bad, "control");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const config::Error& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dozer::control_rt
