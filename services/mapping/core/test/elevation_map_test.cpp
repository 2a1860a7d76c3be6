#include "dozer/mapping/elevation_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace dozer::mapping {
namespace {

TEST(Grid, IndexAndPositionBridges) {
  EXPECT_EQ(index_of(Position(0.05, 0.25), 0.2), (CellIndex{0, 1}));
  EXPECT_EQ(index_of(Position(-0.05, -0.2), 0.2), (CellIndex{-1, -1}));
  EXPECT_TRUE(center_of(CellIndex{-1, 2}, 0.2).isApprox(Position(-0.1, 0.5)));
  EXPECT_EQ(tile_of(CellIndex{-1, 64}), (TileKey{-1, 1}));
  EXPECT_EQ(offset_in_tile(CellIndex{-1, 65}), 1 * 64 + 63);
  EXPECT_TRUE(tile_origin(TileKey{-1, 1}, 0.2).isApprox(Position(-12.8, 12.8)));
  for (int ix : {-130, -64, -1, 0, 63, 64, 200}) {
    const CellIndex c{ix, -ix};
    EXPECT_EQ(index_of(center_of(c, 0.2), 0.2), c);
  }
}

TEST(Fuse, FirstObservationThenKalmanMean) {
  const ForgetParams f{0.0, 0.01};
  Cell c;
  ElevationMap::fuse(c, 1.0F, 4e-4F, 0.0F, f);
  EXPECT_FLOAT_EQ(c.z, 1.0F);
  EXPECT_FLOAT_EQ(c.variance, 4e-4F);
  // Equal variances: mean of the two, variance halved.
  ElevationMap::fuse(c, 1.1F, 4e-4F, 0.0F, f);
  EXPECT_NEAR(c.z, 1.05F, 1e-6F);
  EXPECT_NEAR(c.variance, 2e-4F, 1e-9F);
  EXPECT_EQ(c.count, 2U);
}

TEST(Fuse, ForgettingGrowsVarianceButIsBounded) {
  const ForgetParams f{1e-4, 0.01};
  Cell c;
  ElevationMap::fuse(c, 2.0F, 1e-6F, 0.0F, f);
  // 10 s later: prior 1e-6 + 1e-3 = 1.001e-3.
  EXPECT_NEAR(ElevationMap::variance_at(c, 10.0F, f), 1.001e-3F, 1e-9F);
  // 10 minutes later: capped at 0.01 m², and the elevation is untouched.
  EXPECT_FLOAT_EQ(ElevationMap::variance_at(c, 600.0F, f), 0.01F);
  EXPECT_FLOAT_EQ(c.z, 2.0F);
  // A measurement 10 min later wins almost completely: K = 0.01 / (0.01 + 1e-4) = 0.990.
  ElevationMap::fuse(c, 1.9F, 1e-4F, 600.0F, f);
  EXPECT_NEAR(c.z, 2.0F - 0.990099F * 0.1F, 1e-5F);
}

TEST(Fuse, CapDoesNotLowerALargeVariance) {
  const ForgetParams f{1e-4, 0.01};
  Cell c;
  ElevationMap::fuse(c, 0.0F, 0.04F, 0.0F, f);  // first point already worse than the cap
  EXPECT_FLOAT_EQ(ElevationMap::variance_at(c, 100.0F, f), 0.04F);
}

TEST(Fuse, LoweredTerrainIsFollowedWithin2cmIn2s) {
  // A cell observed 10×/s with σ = 1.5 cm for 60 s at z = 0, then the blade lowers it by
  // 10 cm: after < 2 s of renewed observation it is within 2 cm of −0.10 m.
  const ForgetParams f{1e-4, 0.01};
  std::mt19937 rng(42);
  std::normal_distribution<float> noise(0.0F, 0.015F);
  Cell c;
  float t = 0.0F;
  for (; t < 60.0F; t += 0.1F) ElevationMap::fuse(c, noise(rng), 2.25e-4F, t, f);
  EXPECT_NEAR(c.z, 0.0F, 0.01F);
  const float t_cut = t;
  float t_follow = -1.0F;
  for (; t < t_cut + 5.0F; t += 0.1F) {
    ElevationMap::fuse(c, -0.10F + noise(rng), 2.25e-4F, t, f);
    if (t_follow < 0.0F && std::fabs(c.z + 0.10F) < 0.02F) t_follow = t - t_cut;
  }
  EXPECT_GE(t_follow, 0.0F);
  EXPECT_LT(t_follow, 2.0F);
  EXPECT_NEAR(c.z, -0.10F, 0.02F);
}

TEST(Fuse, GateDropsADustReturnButFollowsARealRiseAndEveryCut) {
  const ForgetParams f{};  // gate 3σ after 3 observations, inflation 0.1
  Cell c;
  float t = 0.0F;
  for (int i = 0; i < 20; ++i, t += 0.1F) EXPECT_TRUE(ElevationMap::fuse_gated(c, 0.0F, 2.25e-4F, t, f));
  const float p_before = c.variance;
  // A dust return 25 cm up: not fused, the variance grows by 0.1 · 0.25².
  EXPECT_FALSE(ElevationMap::fuse_gated(c, 0.25F, 2.25e-4F, t, f));
  EXPECT_FLOAT_EQ(c.z, 0.0F);
  EXPECT_NEAR(c.variance, p_before + 0.1F * 0.0625F, 1e-6F);
  // The next ground return resets the cell nearly to the ground (K ≈ 0.96).
  EXPECT_TRUE(ElevationMap::fuse_gated(c, 0.0F, 2.25e-4F, t + 0.1F, f));
  EXPECT_NEAR(c.z, 0.0F, 1e-6F);
  // Soil pushed onto the cell: 10 cm higher from now on. Gated once, then followed.
  Cell r;
  t = 0.0F;
  for (int i = 0; i < 20; ++i, t += 0.1F) ElevationMap::fuse_gated(r, 0.0F, 2.25e-4F, t, f);
  int gated = 0;
  for (int i = 0; i < 10; ++i, t += 0.1F) gated += ElevationMap::fuse_gated(r, 0.10F, 2.25e-4F, t, f) ? 0 : 1;
  EXPECT_LE(gated, 2);
  EXPECT_NEAR(r.z, 0.10F, 0.02F);
  // A cut 10 cm down is never gated.
  Cell d;
  t = 0.0F;
  for (int i = 0; i < 20; ++i, t += 0.1F) ElevationMap::fuse_gated(d, 0.0F, 2.25e-4F, t, f);
  EXPECT_TRUE(ElevationMap::fuse_gated(d, -0.10F, 2.25e-4F, t, f));
  // gate_sigma 0 turns it off.
  ForgetParams off;
  off.gate_sigma = 0.0;
  EXPECT_TRUE(ElevationMap::fuse_gated(c, 0.5F, 2.25e-4F, t + 1.0F, off));
}

TEST(ElevationMap, UnobservedCellKeepsItsElevationFor10Minutes) {
  ElevationMap map(GridParams{}, ForgetParams{});
  Tile* t = map.tile_for_update(TileKey{0, 0});
  ASSERT_NE(t, nullptr);
  ElevationMap::fuse(t->cells[5], 0.42F, 1e-4F, 0.0F, map.forget());
  const Cell* c = map.find_cell(CellIndex{5, 0});
  ASSERT_NE(c, nullptr);
  EXPECT_FLOAT_EQ(c->z, 0.42F);
  EXPECT_FLOAT_EQ(ElevationMap::variance_at(*c, 600.0F, map.forget()), 0.01F);  // usable, bounded
}

TEST(ElevationMap, EvictsFarTilesToTheStoreAndReloadsThem) {
  InMemoryTileStore store;
  GridParams g;
  g.evict_distance = 30.0;
  ElevationMap map(g, ForgetParams{}, &store);
  Tile* t = map.tile_for_update(TileKey{2, -1});
  ASSERT_NE(t, nullptr);
  ElevationMap::fuse(t->cells[7], 1.5F, 1e-4F, 0.0F, map.forget());
  ElevationMap::mark_dirty(*t, 0.0F);
  ASSERT_NE(map.tile_for_update(TileKey{0, 0}), nullptr);
  EXPECT_EQ(map.resident_tiles(), 2U);
  // Tile (2, -1) centre is at (32, -6.4): 32.6 m from the origin, tile (0, 0) 9 m.
  EXPECT_EQ(map.evict_far(Position(0.0, 0.0)), 1U);
  EXPECT_EQ(map.resident_tiles(), 1U);
  EXPECT_EQ(store.size(), 1U);
  EXPECT_EQ(map.find_tile(TileKey{2, -1}), nullptr);
  Tile* back = map.tile_for_update(TileKey{2, -1});
  ASSERT_NE(back, nullptr);
  EXPECT_FLOAT_EQ(back->cells[7].z, 1.5F);
  EXPECT_EQ(back->revision, 1U);
  EXPECT_EQ(map.counters().tiles_loaded, 1U);
  EXPECT_EQ(map.counters().tiles_evicted, 1U);
}

TEST(ElevationMap, PoolIsBoundedAndDirtyTilesAreReportedOnce) {
  GridParams g;
  g.max_tiles = 2;
  ElevationMap map(g, ForgetParams{});
  Tile* a = map.tile_for_update(TileKey{0, 0});
  Tile* b = map.tile_for_update(TileKey{5, 5});
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(map.tile_for_update(TileKey{9, 9}), nullptr);
  EXPECT_EQ(map.counters().tile_pool_full, 1U);
  ElevationMap::mark_dirty(*b, 1.0F);
  ElevationMap::mark_dirty(*b, 2.0F);
  ElevationMap::mark_dirty(*a, 1.0F);
  const auto dirty = map.take_dirty();
  ASSERT_EQ(dirty.size(), 2U);
  EXPECT_EQ(dirty[0], (TileKey{0, 0}));
  EXPECT_EQ(b->revision, 1U);
  EXPECT_FLOAT_EQ(b->newest_t, 2.0F);
  EXPECT_TRUE(map.take_dirty().empty());
}

}  // namespace
}  // namespace dozer::mapping
