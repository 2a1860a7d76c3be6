#include "dozer/sim/terrain.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

namespace dozer::sim {
namespace {

// 0.1 m cells, 21 × 11 nodes from (0, 0): x in [0, 2], y in [0, 1]; frozen 0.5 m down.
Terrain small() {
  return Terrain({0.0, 0.0}, 0.1, 21, 11, 0.5);
}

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

// A released pile: a vertical 1.2 m step of loose soil (the blade's face is gone). It runs down
// to the angle of repose, no step steeper than tan(0.65) · 0.05 m, and no loose m³ is lost.
TEST(Terrain, LooseSoilSteeperThanReposeSlumpsAndKeepsItsVolume) {
  Terrain t({0.0, 0.0}, 0.05, 121, 41, 0.5);  // x in [0, 6], y in [0, 2], level z = 0
  for (int iy = 10; iy <= 30; ++iy) {
    for (int ix = 60; ix <= 80; ++ix) t.deposit_loose({ix, iy}, 1.2);
  }
  const double v0 = t.soil_bank_volume(1.0);
  const double tan_repose = std::tan(0.65);
  const int sweeps = t.slump_loose({0, 0}, {120, 40}, tan_repose);
  EXPECT_GT(sweeps, 1);
  EXPECT_LT(sweeps, 2000);
  EXPECT_NEAR(t.soil_bank_volume(1.0), v0, 1e-9);
  double steepest = 0.0, top = 0.0;
  for (int iy = 0; iy < 41; ++iy) {
    for (int ix = 0; ix < 121; ++ix) {
      top = std::max(top, t.surface_at({ix, iy}));
      if (ix > 0) steepest = std::max(steepest, std::fabs(t.surface_at({ix, iy}) - t.surface_at({ix - 1, iy})));
      if (iy > 0) steepest = std::max(steepest, std::fabs(t.surface_at({ix, iy}) - t.surface_at({ix, iy - 1})));
      EXPECT_GE(t.loose_at({ix, iy}), -1e-12);
    }
  }
  EXPECT_LE(steepest, tan_repose * 0.05 + 1.1e-3);
  EXPECT_LT(top, 1.2);  // the block's top came down
  EXPECT_GT(top, 0.5);  // but a heap stands
  // Bank soil does not flow: a cut's wall stays.
  Terrain b({0.0, 0.0}, 0.05, 41, 11, 0.5);
  for (int iy = 0; iy < 11; ++iy) {
    for (int ix = 0; ix < 20; ++ix) b.cut_to({ix, iy}, -0.3, 1.25);
  }
  b.slump_loose({0, 0}, {40, 10}, tan_repose);
  EXPECT_NEAR(b.surface_at({19, 5}), -0.3, 1e-12);
  EXPECT_NEAR(b.surface_at({20, 5}), 0.0, 1e-12);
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

// A bump of one node in a 0.1 m grid makes the patch h = u·v in the cell below-left of it (u, v
// the cell coordinates). A level ray at z = 0.25 along the cell's diagonal (u = v = s) meets
// h = s² at s = 0.5, i.e. 0.5 · 0.1 · √2 = 0.0707107 m from the cell's corner: exact, not marched.
TEST(Terrain, RaySolvesTheBilinearPatchExactly) {
  Terrain t = small();
  t.set_node({6, 4}, 1.0, -0.5);
  t.refresh_block_bounds();
  const Eigen::Vector3d o(0.5, 0.3, 0.25);  // node (5, 3), surface 0
  const auto hit = t.cast_ray(o, Eigen::Vector3d(1.0, 1.0, 0.0).normalized(), 5.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 0.05 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(hit->p_I.x(), 0.55, 1e-9);
  EXPECT_NEAR(hit->p_I.y(), 0.35, 1e-9);
  EXPECT_NEAR(hit->p_I.z(), 0.25, 1e-9);
  // Slope of h = u·v with u = (x − 0.5)/0.1, v = (y − 0.3)/0.1 at u = v = 0.5: 0.5/0.1 = 5 each
  // way.
  EXPECT_NEAR(hit->grad_I.x(), 5.0, 1e-9);
  EXPECT_NEAR(hit->grad_I.y(), 5.0, 1e-9);
}

// Degenerate directions: straight down onto a tilted plane z = 0.5·x (bilinear reproduces it),
// along a grid line, and from the grid's edge outwards.
TEST(Terrain, RayDegenerateDirections) {
  Terrain t = small();
  for (int iy = 0; iy < t.ny(); ++iy) {
    for (int ix = 0; ix < t.nx(); ++ix) t.set_node({ix, iy}, 0.5 * t.position({ix, iy}).x(), -0.5);
  }
  t.refresh_block_bounds();
  const auto down = t.cast_ray({1.234, 0.5, 3.0}, {0.0, 0.0, -1.0}, 5.0);
  ASSERT_TRUE(down.has_value());
  EXPECT_NEAR(down->p_I.z(), 0.617, 1e-9);
  EXPECT_NEAR(down->t, 3.0 - 0.617, 1e-9);
  // Level along the grid line y = 0.5 at z = 0.6: the plane reaches it at x = 1.2.
  const auto level = t.cast_ray({0.1, 0.5, 0.6}, {1.0, 0.0, 0.0}, 5.0);
  ASSERT_TRUE(level.has_value());
  EXPECT_NEAR(level->p_I.x(), 1.2, 1e-9);
  // Leaving the grid (x = 2 is its last node column) before reaching the ground: no hit.
  EXPECT_FALSE(t.cast_ray({1.9, 0.5, 1.5}, Eigen::Vector3d(1.0, 0.0, -0.1).normalized(), 5.0));
  // Starting outside the grid or under the surface: no hit.
  EXPECT_FALSE(t.cast_ray({2.1, 0.5, 1.5}, {0.0, 0.0, -1.0}, 5.0));
  EXPECT_FALSE(t.cast_ray({1.0, 0.5, 0.4}, {0.0, 0.0, -1.0}, 5.0));
  // intersect_ray takes any length of direction and agrees.
  const auto p = t.intersect_ray({1.234, 0.5, 3.0}, {0.0, 0.0, -7.0}, 5.0);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->z(), 0.617, 1e-9);
}

// Brute-force reference on surface_height alone: march the gap g(s) = z_ray − z_ground in 0.5 mm
// steps up to the range or the grid's edge (whichever comes first) and bisect the first step that
// ends at or below the ground. A ray can graze a crest between two samples, so at every sampled
// local minimum of g below 1 mm the minimum is also searched (ternary) over the two steps around
// it.
std::optional<double> reference_cast(const Terrain& t,
                                     const Eigen::Vector3d& o,
                                     const Eigen::Vector3d& u,
                                     double max_range) {
  auto gap = [&](double s) {
    const Eigen::Vector3d p = o + s * u;
    return p.z() - t.surface_height(p.x(), p.y());
  };
  auto bisect = [&](double a, double b) {  // g(a) > 0 >= g(b)
    while (b - a > 1e-7) {
      const double m = 0.5 * (a + b);
      (gap(m) > 0.0 ? a : b) = m;
    }
    return b;
  };
  const Eigen::AlignedBox2d box = t.bounds();
  double s_end = max_range;
  for (int k = 0; k < 2; ++k) {
    if (u(k) > 0.0) s_end = std::min(s_end, (box.max()(k) - o(k)) / u(k));
    if (u(k) < 0.0) s_end = std::min(s_end, (box.min()(k) - o(k)) / u(k));
  }
  constexpr double kStep = 5e-4;
  double s_prev2 = 0.0, s_prev = 0.0;
  double g_prev2 = gap(0.0), g_prev = g_prev2;
  for (int k = 1; s_prev < s_end; ++k) {
    const double s = std::min(k * kStep, s_end);
    const double g = gap(s);
    if (g <= 0.0) return bisect(s_prev, s);
    if (k >= 2 && g_prev < g_prev2 && g_prev <= g && g_prev < 1e-3) {
      double a = s_prev2, b = s;
      while (b - a > 1e-9) {
        const double m1 = a + (b - a) / 3.0, m2 = b - (b - a) / 3.0;
        if (gap(m1) < gap(m2)) {
          b = m2;
        } else {
          a = m1;
        }
      }
      if (gap(a) <= 0.0) return bisect(s_prev2, a);
    }
    s_prev2 = s_prev, g_prev2 = g_prev;
    s_prev = s, g_prev = g;
  }
  return std::nullopt;
}

// Rough ground: long waves, a 0.2 m step, and ±2 cm node noise (slopes of ~1 between nodes).
Terrain rough_terrain() {
  Terrain t({-1.0, -2.0}, 0.05, 181, 81, 0.5);  // x in [-1, 8], y in [-2, 2]
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> noise(-0.02, 0.02);
  for (int iy = 0; iy < t.ny(); ++iy) {
    for (int ix = 0; ix < t.nx(); ++ix) {
      const Eigen::Vector2d q = t.position({ix, iy});
      const double z = 0.25 * std::sin(0.9 * q.x()) + 0.1 * std::sin(2.3 * q.y() + 1.1 * q.x()) +
                       (q.x() > 5.0 ? 0.2 : 0.0) + noise(rng);
      t.set_node({ix, iy}, z, z - 0.5);
    }
  }
  t.refresh_block_bounds();
  return t;
}

struct Agreement {
  int rays = 0;
  int hits = 0;
  int hit_mismatch = 0;  // one says hit, the other not
  double max_dt = 0.0;   // [m] over rays both hit
  double max_off = 0.0;  // [m] distance of the returned point from the ray, its z from the ground
};

// Random rays (fixed seed) from 0.3–2 m above the ground, heading anywhere, from 60° down to 10°
// up, 6 m range: cast_ray against the reference.
Agreement compare_with_reference(const Terrain& t, std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-0.5, 7.5), uy(-1.8, 1.8), uh(0.3, 2.0);
  std::uniform_real_distribution<double> uaz(-std::numbers::pi, std::numbers::pi),
      uel(-std::numbers::pi / 3.0, std::numbers::pi / 18.0);
  Agreement out;
  for (int k = 0; k < n; ++k) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d o(x, y, t.surface_height(x, y) + uh(rng));
    const double az = uaz(rng), el = uel(rng);
    const Eigen::Vector3d u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const auto got = t.cast_ray(o, u, 6.0);
    const auto want = reference_cast(t, o, u, 6.0);
    ++out.rays;
    if (got.has_value() != want.has_value()) {
      ++out.hit_mismatch;
      continue;
    }
    if (!got) continue;
    ++out.hits;
    out.max_dt = std::max(out.max_dt, std::abs(got->t - *want));
    out.max_off = std::max(out.max_off, (got->p_I - (o + got->t * u)).norm());
    out.max_off = std::max(out.max_off,
                           std::abs(got->p_I.z() - t.surface_height(got->p_I.x(), got->p_I.y())));
  }
  return out;
}

// The brief's bar is the same hit within 1 mm; the exact solution agrees to the reference's own
// bisection tolerance (1e-7 m), so that is what is asserted.
TEST(Terrain, RayCastAgreesWithBruteForceOnRoughGround) {
  const Terrain t = rough_terrain();
  const Agreement a = compare_with_reference(t, 7, 4000);
  EXPECT_EQ(a.hit_mismatch, 0);
  EXPECT_GT(a.hits, a.rays / 3);  // both outcomes are well represented
  EXPECT_LT(a.hits, a.rays * 2 / 3);
  EXPECT_LT(a.max_dt, 2e-7);
  EXPECT_LT(a.max_off, 1e-9);
}

// After a blade-like cut (a 2 m strip lowered 8 cm to a 1° ramp, its soil dumped as loose
// windrows beside it) the bounds are stale until refreshed; both states must cast the same.
TEST(Terrain, RayCastAgreesWithBruteForceAfterCutting) {
  Terrain t = rough_terrain();
  for (int iy = 0; iy < t.ny(); ++iy) {
    for (int ix = 20; ix < 140; ++ix) {
      const Eigen::Vector2d q = t.position({ix, iy});
      if (std::abs(q.y()) < 1.0) {
        t.cut_to({ix, iy}, t.surface_at({ix, iy}) - 0.08 - 0.0175 * q.x(), 1.25);
      } else if (std::abs(q.y()) < 1.3) {
        t.deposit_loose({ix, iy}, 0.15);
      }
    }
  }
  const Agreement stale = compare_with_reference(t, 11, 3000);
  EXPECT_EQ(stale.hit_mismatch, 0);
  EXPECT_GT(stale.hits, stale.rays / 3);
  EXPECT_LT(stale.max_dt, 2e-7);
  t.refresh_block_bounds();
  const Agreement fresh = compare_with_reference(t, 11, 3000);
  EXPECT_EQ(fresh.hit_mismatch, 0);
  EXPECT_EQ(fresh.hits, stale.hits);
  EXPECT_LT(fresh.max_dt, 2e-7);
  EXPECT_LT(fresh.max_off, 1e-9);
}

// The hit is a function of the ray and the heights alone, not of the state of the max-pyramid
// bounds (a bound only skips squares the ray passes above; each cell clips the ray with its own
// heights, which are never above a bound): a terrain with stale bounds, the same refreshed, and a
// copy that reached the same heights through set_node (the threaded lidar's snapshot, sim::Runner)
// cast bit for bit the same distances.
TEST(Terrain, RayCastDoesNotDependOnTheBoundsState) {
  Terrain stale = rough_terrain();
  Terrain copy = stale;  // takes the cut through set_node, then refreshes
  for (int iy = 0; iy < stale.ny(); ++iy) {
    for (int ix = 30; ix < 150; ++ix) {
      const Eigen::Vector2d q = stale.position({ix, iy});
      if (std::abs(q.y()) < 1.2) stale.cut_to({ix, iy}, stale.surface_at({ix, iy}) - 0.1, 1.25);
      const NodeIndex n{ix, iy};
      if (stale.surface_at(n) != copy.surface_at(n)) {
        copy.set_node(n, stale.surface_at(n), copy.frozen_at(n));
      }
    }
  }
  Terrain fresh = stale;
  fresh.refresh_block_bounds();
  copy.refresh_block_bounds();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-0.5, 7.5), uy(-1.8, 1.8), uh(0.3, 2.0);
  std::uniform_real_distribution<double> uaz(-std::numbers::pi, std::numbers::pi), uel(-1.0, 0.1);
  int hits = 0;
  for (int k = 0; k < 3000; ++k) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d o(x, y, stale.surface_height(x, y) + uh(rng));
    const double az = uaz(rng), el = uel(rng);
    const Eigen::Vector3d u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const auto a = stale.cast_ray(o, u, 6.0);
    const auto b = fresh.cast_ray(o, u, 6.0);
    const auto c = copy.cast_ray(o, u, 6.0);
    ASSERT_EQ(a.has_value(), b.has_value()) << k;
    ASSERT_EQ(a.has_value(), c.has_value()) << k;
    if (!a) continue;
    ++hits;
    EXPECT_EQ(a->t, b->t) << k;  // exactly: no tolerance
    EXPECT_EQ(a->t, c->t) << k;
  }
  EXPECT_GT(hits, 1000);
}

TEST(Terrain, RejectsBadGeometry) {
  EXPECT_THROW(Terrain({0, 0}, 0.0, 10, 10, 0.5), std::invalid_argument);
  EXPECT_THROW(Terrain({0, 0}, 0.1, 1, 10, 0.5), std::invalid_argument);
  EXPECT_THROW(Terrain({0, 0}, 0.1, 10, 10, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace dozer::sim
