// DdsIntake: the mapping writer pinned (epochs only from it, a restarted mapping takes over),
// each refusal counted by reason, and what reaches the loop (issue 12 item 2).
#include "dozer/control_rt/dds_intake.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <set>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::control_rt {
namespace {

constexpr std::int64_t kNow = 1'800'000'000LL * 1'000'000'000;  // [ns] Unix

WriterId writer(std::uint8_t participant, std::uint8_t entity) {
  WriterId w;
  w.guid.fill(participant);
  w.guid[15] = entity;
  return w;
}
const WriterId kMappingTiles = writer(1, 1), kMappingPaths = writer(1, 2), kForger = writer(9, 1),
               kRestarted = writer(5, 1);

// A flat tile z = 0 at key (kx, 0), all cells observed.
dozer_msgs::msg::MapTile flat_tile(std::int32_t kx,
                                   std::uint32_t epoch = 1,
                                   std::uint64_t revision = 1) {
  maptile::TileLayers l;
  l.resize(64, 64);
  for (std::size_t i = 0; i < l.cells(); ++i) {
    l.z[i] = 0.0F;
    l.variance[i] = 1e-4F;
    l.age[i] = 0.0F;
  }
  maptile::TilePlacement where;
  where.tile_ix = kx;
  where.origin_x = kx * 12.8;
  dozer_msgs::msg::MapTile m;
  EXPECT_TRUE(maptile::to_msg(l, where, m));
  m.map_epoch(epoch);
  m.revision(revision);
  m.stamp().sec(static_cast<std::int32_t>(kNow / 1'000'000'000 - 1));
  return m;
}

// A path along +x from (1, 5), z_G = z0, 10 m, stamped 0.1 s ago.
dozer_msgs::msg::NominalPath flat_path(double z0) {
  spline::PiecewiseCubic c;
  const spline::Segment seg{0.0, z0, 0.0, 0.0, 0.0};
  EXPECT_TRUE(c.assign(&seg, 1, 10.0));
  dozer_msgs::msg::NominalPath m;
  spline::to_msg(c, m);
  m.start().x(1.0);
  m.start().y(5.0);
  m.heading(0.0);
  m.valid(true);
  m.seq(7);
  const std::int64_t stamp = kNow - 100'000'000;
  m.header().stamp().sec(static_cast<std::int32_t>(stamp / 1'000'000'000));
  m.header().stamp().nanosec(static_cast<std::uint32_t>(stamp % 1'000'000'000));
  return m;
}

struct DdsIntakeTest : ::testing::Test {
  DdsIntakeTest() : intake(MapCheckParams{}) {
    intake.set_writer_alive([this](const WriterId& w) { return alive.count(w.guid) > 0; });
    alive.insert(kMappingTiles.guid);
    alive.insert(kForger.guid);
  }
  DdsIntake intake;
  std::set<std::array<std::uint8_t, 16>> alive;
};

TEST_F(DdsIntakeTest, TheFirstGoodWriterIsPinnedAndAnotherCannotChangeTheEpoch) {
  // A forged tile before any genuine one is refused on its geometry: it pins nothing.
  auto forged = flat_tile(0, std::numeric_limits<std::uint32_t>::max());
  forged.resolution(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(intake.on_tile(forged, kNow, kForger).reason, TileReject::kGeometry);
  EXPECT_FALSE(intake.writer_pinned());
  ASSERT_TRUE(intake.on_tile(flat_tile(0), kNow, kMappingTiles));
  ASSERT_TRUE(intake.on_tile(flat_tile(1), kNow, kMappingTiles));
  EXPECT_TRUE(intake.writer_pinned());
  // map_epoch UINT32_MAX from another writer: refused, the mirror untouched.
  EXPECT_EQ(
      intake.on_tile(flat_tile(2, std::numeric_limits<std::uint32_t>::max()), kNow, kForger).reason,
      TileReject::kWriter);
  EXPECT_EQ(intake.mirror().epoch(), 1u);
  EXPECT_EQ(intake.mirror().tiles(), 2u);
  // Genuine tiles still go in, and a path 0.5 m below the ground is rejected by the map check.
  ASSERT_TRUE(intake.on_tile(flat_tile(0, 1, 2), kNow, kMappingTiles));
  const PathResult below = intake.on_path(flat_path(-0.5), 1.0, kNow, kMappingPaths);
  EXPECT_EQ(below.verdict.reason, PathReject::kMap);
  ASSERT_NE(below.path, nullptr);  // the mapping's own: handed over marked rejected
  EXPECT_TRUE(below.path->rejected);
  // From another participant: refused and not handed over.
  const PathResult forged_below = intake.on_path(flat_path(-0.5), 1.0, kNow, kForger);
  EXPECT_EQ(forged_below.verdict.reason, PathReject::kMap);
  EXPECT_EQ(forged_below.path, nullptr);
  const PathResult forged_good = intake.on_path(flat_path(0.0), 1.0, kNow, kForger);
  EXPECT_EQ(forged_good.verdict.reason, PathReject::kWriter);
  EXPECT_EQ(forged_good.path, nullptr);
  const PathResult good = intake.on_path(flat_path(0.0), 1.0, kNow, kMappingPaths);
  ASSERT_NE(good.path, nullptr);
  EXPECT_FALSE(good.path->rejected);
  EXPECT_TRUE(good.path->valid);

  const DdsIntakeCounters& c = intake.counters();
  EXPECT_EQ(c.tiles_received, 5u);
  EXPECT_EQ(c.tiles_rejected, 2u);
  EXPECT_EQ(c.tiles_rejected_geometry, 1u);
  EXPECT_EQ(c.tiles_rejected_writer, 1u);
  EXPECT_EQ(c.map_writer_changes, 1u);
  EXPECT_EQ(c.paths, 4u);
  EXPECT_EQ(c.paths_rejected, 3u);
  EXPECT_EQ(c.paths_rejected_by_map, 2u);
  EXPECT_EQ(c.paths_rejected_writer, 1u);
}

TEST_F(DdsIntakeTest, ANewEpochFromThePinnedWriterResetsTheMirror) {
  ASSERT_TRUE(intake.on_tile(flat_tile(0), kNow, kMappingTiles));
  ASSERT_TRUE(intake.on_tile(flat_tile(1), kNow, kMappingTiles));
  ASSERT_TRUE(intake.on_tile(flat_tile(3, 2), kNow, kMappingTiles));
  EXPECT_EQ(intake.mirror().epoch(), 2u);
  EXPECT_EQ(intake.mirror().tiles(), 1u);
  EXPECT_EQ(intake.counters().map_epoch_resets, 1u);
}

TEST_F(DdsIntakeTest, ARestartedMappingTakesOverOnceTheOldWriterIsGone) {
  ASSERT_TRUE(intake.on_tile(flat_tile(0, 1, 5), kNow, kMappingTiles));
  alive.insert(kRestarted.guid);
  // The old writer still matched (its lease not yet expired): the new one waits.
  EXPECT_EQ(intake.on_tile(flat_tile(1), kNow, kRestarted).reason, TileReject::kWriter);
  EXPECT_EQ(intake.on_path(flat_path(0.0), 1.0, kNow, writer(5, 2)).verdict.reason,
            PathReject::kWriter);
  alive.erase(kMappingTiles.guid);
  // Its paths are taken once the old writer is gone, before its first tile pins it.
  const WriterId restarted_paths = writer(5, 2);
  EXPECT_NE(intake.on_path(flat_path(0.0), 1.0, kNow, restarted_paths).path, nullptr);
  ASSERT_TRUE(intake.on_tile(flat_tile(1), kNow, kRestarted));
  EXPECT_EQ(intake.mirror().tiles(), 2u);  // same epoch: the old tiles stay
  EXPECT_NE(intake.on_path(flat_path(0.0), 1.0, kNow, restarted_paths).path, nullptr);
  EXPECT_EQ(intake.on_path(flat_path(0.0), 1.0, kNow, kForger).verdict.reason, PathReject::kWriter);
  EXPECT_EQ(intake.counters().map_writer_changes, 2u);
  // The old writer's GUID (were it to come back) is now "another writer".
  alive.insert(kMappingTiles.guid);
  EXPECT_EQ(intake.on_tile(flat_tile(2), kNow, kMappingTiles).reason, TileReject::kWriter);
}

TEST_F(DdsIntakeTest, BoundsRejectionsAreCountedByReasonAndNeverReachTheLoop) {
  ASSERT_TRUE(intake.on_tile(flat_tile(0), kNow, kMappingTiles));
  auto future = flat_path(0.0);
  future.header().stamp().sec(future.header().stamp().sec() + 365 * 86400);
  auto huge = flat_path(0.0);
  huge.segments()[0].g1(50.0);
  huge.segments()[0].g2(1e4);
  huge.segments()[0].g3(1e6);
  auto e300 = flat_path(0.0);
  e300.segments()[0].g2(1e300);
  auto range = flat_path(0.0);
  range.segments()[0].s0(-1e12);
  range.s_end(1e12);
  for (const auto* p : {&future, &huge, &e300, &range}) {
    const PathResult r = intake.on_path(*p, 1.0, kNow, kMappingPaths);
    EXPECT_FALSE(r.verdict);
    EXPECT_EQ(r.path, nullptr) << to_string(r.verdict.reason) << ": " << r.verdict.detail;
  }
  const DdsIntakeCounters& c = intake.counters();
  EXPECT_EQ(c.paths_rejected, 4u);
  EXPECT_EQ(c.paths_rejected_stamp, 1u);
  EXPECT_EQ(c.paths_rejected_values, 2u);
  EXPECT_EQ(c.paths_rejected_shape, 1u);
  // An oversize tile (declared 1024×1024) costs no decoding and no memory.
  maptile::TileLayers l;
  l.resize(1024, 1024);
  dozer_msgs::msg::MapTile big;
  ASSERT_TRUE(maptile::to_msg(l, maptile::TilePlacement{}, big));
  big.revision(1);
  big.map_epoch(1);
  EXPECT_EQ(intake.on_tile(big, kNow, kMappingTiles).reason, TileReject::kGeometry);
  EXPECT_EQ(intake.counters().tiles_rejected_geometry, 1u);
}

// The mapping's confirmation of the path in use (docs/mapping.md "Confirmed paths"): the same
// path again, with a newer lidar stamp and seq. Live, t_fit comes from the header stamp and the
// monotonic clock at arrival, so it differs by the transport's jitter; the repeat keeps the first
// arrival's t_fit, and the blade law sees no handover. A path that differs in any coefficient
// (or in its stamp) takes its own t_fit.
TEST_F(DdsIntakeTest, ARepeatOfThePathInUseKeepsItsFitTime) {
  ASSERT_TRUE(intake.on_tile(flat_tile(0), kNow, kMappingTiles));
  const auto first = flat_path(0.0);
  const PathResult a = intake.on_path(first, 10.0, kNow, kMappingPaths);
  ASSERT_NE(a.path, nullptr) << a.verdict.detail;
  EXPECT_EQ(a.path->t_fit, 10.0);
  auto repeat = first;
  repeat.seq(8);
  repeat.newest_lidar_stamp().sec(first.header().stamp().sec() + 1);
  const PathResult b = intake.on_path(repeat, 10.0007, kNow + 50'000'000, kMappingPaths);
  ASSERT_NE(b.path, nullptr) << b.verdict.detail;
  EXPECT_EQ(b.path->t_fit, 10.0) << "the same path: the first arrival's fit time";
  EXPECT_EQ(b.path->seq, 8u);
  EXPECT_EQ(b.path->lidar_stamp_ns, static_cast<std::int64_t>(repeat.newest_lidar_stamp().sec()) * 1'000'000'000);
  EXPECT_EQ(intake.counters().paths_repeated, 1u);
  auto changed = repeat;
  changed.seq(9);
  changed.segments()[0].g0(0.001);
  const PathResult c = intake.on_path(changed, 10.0011, kNow + 100'000'000, kMappingPaths);
  ASSERT_NE(c.path, nullptr) << c.verdict.detail;
  EXPECT_EQ(c.path->t_fit, 10.0011) << "a new shape with the same stamp is a new path";
  auto restamped = changed;
  restamped.seq(10);
  restamped.header().stamp().nanosec(restamped.header().stamp().nanosec() + 1);
  EXPECT_EQ(intake.on_path(restamped, 10.0012, kNow + 150'000'000, kMappingPaths).path->t_fit, 10.0012);
  EXPECT_EQ(intake.counters().paths_repeated, 1u);
}

// The design surface's source rule (design_intake.hpp rule 1) is the paths': anyone until a tile
// writer is pinned, then its participant only, and anyone again once it is gone.
TEST(DdsIntake, DesignsComeFromTheMappingParticipant) {
  DdsIntake intake{MapCheckParams{}};
  bool alive = true;
  intake.set_writer_alive([&alive](const WriterId&) { return alive; });
  EXPECT_TRUE(intake.from_mapping(kForger));
  ASSERT_TRUE(intake.on_tile(flat_tile(0), kNow, kMappingTiles));
  EXPECT_TRUE(intake.from_mapping(kMappingPaths));
  EXPECT_FALSE(intake.from_mapping(kForger));
  alive = false;
  EXPECT_TRUE(intake.from_mapping(kRestarted));
}

}  // namespace
}  // namespace dozer::control_rt
