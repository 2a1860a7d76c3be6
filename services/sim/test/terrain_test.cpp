#include "dozer/sim/terrain.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace dozer::sim {
namespace {

// 0.1 m cells, 21 × 11 nodes from (0, 0): x in [0, 2], y in [0, 1]; frozen 0.5 m down.
Terrain small() { return Terrain({0.0, 0.0}, 0.1, 21, 11, 0.5); }

TEST(Terrain, BilinearBetweenNodes) {
  Terrain t = small();
  t.set_node({3, 2}, 0.4, -0.5);
  // Halfway between node (3, 2) at 0.4 and its neighbours at 0: 0.2 along x, 0.1 on the diagonal.
  EXPECT_NEAR(t.surface_height(0.35, 0.2), 0.2, 1e-12);
  EXPECT_NEAR(t.surface_height(0.35, 0.25), 0.1, 1e-12);
  Eigen::Vector2d g;
  t.surface_height(0.32, 0.2, &g);
  EXPECT_NEAR(g.x(), -4.0, 1e-9);  // 0.4 m over 0.1 m, falling
  EXPECT_NEAR(t.frozen_height(1.0, 0.5), -0.5, 1e-12);
  const auto b = t.bounds();
  EXPECT_NEAR(b.max().x(), 2.0, 1e-12);
  EXPECT_NEAR(b.max().y(), 1.0, 1e-12);
}

TEST(Terrain, CutStopsAtFrozenAndCountsLooseSoilAsBank) {
  Terrain t = small();
  const double swell = 1.25;
  // Cut 0.2 m of native soil from one node: 0.2 · 0.01 m² = 0.002 bank m³.
  EXPECT_NEAR(t.cut_to({5, 5}, -0.2, swell), 0.002, 1e-12);
  // Cutting below the frozen top stops at it: 0.3 m more, not 0.8.
  EXPECT_NEAR(t.cut_to({5, 5}, -1.3, swell), 0.003, 1e-12);
  EXPECT_NEAR(t.surface_at({5, 5}), -0.5, 1e-12);
  // 0.125 m of loose soil = 0.1 m bank; cutting it returns 0.00125/1.25 = 0.001 bank m³.
  t.deposit_loose({7, 5}, 0.125);
  EXPECT_NEAR(t.cut_to({7, 5}, 0.0, swell), 0.001, 1e-12);
  EXPECT_NEAR(t.loose_at({7, 5}), 0.0, 1e-12);
}

TEST(Terrain, BankVolumeBookkeeping) {
  Terrain t = small();
  const double swell = 1.25;
  const double v0 = t.soil_bank_volume(swell);
  EXPECT_NEAR(v0, 21 * 11 * 0.01 * 0.5, 1e-9);
  const double cut = t.cut_to({4, 4}, -0.1, swell);
  t.deposit_loose({10, 4}, cut * swell / t.cell_area());
  EXPECT_NEAR(t.soil_bank_volume(swell), v0, 1e-12);
}

TEST(Terrain, RayHitsTheSurface) {
  Terrain t({-5.0, -5.0}, 0.05, 401, 201, 0.5);  // x in [-5, 15], y in [-5, 5], level z = 0
  // From 2 m up, 45° down along +x: hits z = 0 at x = 2.
  const auto hit = t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, -1.0}, 30.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->x(), 2.0, 2e-3);
  EXPECT_NEAR(hit->z(), 0.0, 1e-9);
  // A step of 0.3 m at x >= 1.5 is hit on its face or top before x = 2.
  for (int ix = 130; ix < 401; ++ix) {
    for (int iy = 0; iy < 201; ++iy) t.set_node({ix, iy}, 0.3, -0.5);
  }
  const auto hit2 = t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, -1.0}, 30.0);
  ASSERT_TRUE(hit2.has_value());
  EXPECT_NEAR(hit2->x(), 1.7, 2e-3);
  // Upward rays and rays out of range miss.
  EXPECT_FALSE(t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, 0.1}, 30.0).has_value());
  EXPECT_FALSE(t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, -1.0}, 1.0).has_value());
  // Lowering the step keeps the block bounds conservative (the ray still finds the ground).
  for (int ix = 130; ix < 401; ++ix) {
    for (int iy = 0; iy < 201; ++iy) t.cut_to({ix, iy}, 0.0, 1.25);
  }
  const auto hit3 = t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, -1.0}, 30.0);
  ASSERT_TRUE(hit3.has_value());
  EXPECT_NEAR(hit3->x(), 2.0, 2e-3);
  t.refresh_block_bounds();
  const auto hit4 = t.intersect_ray({0.0, 0.0, 2.0}, {1.0, 0.0, -1.0}, 30.0);
  ASSERT_TRUE(hit4.has_value());
  EXPECT_NEAR(hit4->x(), 2.0, 2e-3);
}

TEST(Terrain, RejectsBadGeometry) {
  EXPECT_THROW(Terrain({0, 0}, 0.0, 10, 10, 0.5), std::invalid_argument);
  EXPECT_THROW(Terrain({0, 0}, 0.1, 1, 10, 0.5), std::invalid_argument);
  EXPECT_THROW(Terrain({0, 0}, 0.1, 10, 10, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace dozer::sim
