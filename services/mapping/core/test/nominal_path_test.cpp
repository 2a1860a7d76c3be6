#include "dozer/mapping/nominal_path.hpp"
#include "dozer/mapping/path_schedule.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

namespace dozer::mapping {
namespace {

double terrain(double x) { return 0.3 + 0.02 * x - 0.004 * x * x + 0.0003 * x * x * x; }

// Every cell within |y| < 3 m and x in [x0, x1) holds terrain(x of its centre), variance v.
void paint(ElevationMap& map, double x0, double x1, float v = 1e-4F) {
  const double res = map.resolution();
  for (double x = x0 + 0.5 * res; x < x1; x += res) {
    for (double y = -3.0 + 0.5 * res; y < 3.0; y += res) {
      const CellIndex c = index_of(Position(x, y), res);
      Tile* t = map.tile_for_update(tile_of(c));
      ASSERT_NE(t, nullptr);
      Cell& cell = t->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell = Cell{};
      ElevationMap::fuse(cell, static_cast<float>(terrain(center_of(c, res).x())), v, 0.0F, map.forget());
    }
  }
}

void paint_flat(ElevationMap& map, double x0, double x1, float z);

TEST(NominalPath, FollowsTheMappedTerrainAhead) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 12.0);
  PathParams pp;
  pp.neighbours = 1;
  NominalPathFitter fitter(pp);
  // e at a cell centre so the sampled points fall on centres.
  const Eigen::Vector3d e(1.1, 0.1, terrain(1.1));
  const NominalPath& path = fitter.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(path.valid) << path.invalid_reason;
  EXPECT_FALSE(path.clamped);
  EXPECT_DOUBLE_EQ(path.coverage, 1.0);
  EXPECT_EQ(path.curve.size(), 40U);
  // Interior: the spline through exact samples of a smooth terrain is within float rounding
  // (1e-6) plus the interpolation error (natural ends, away from them O(h^4)).
  for (double s = 1.0; s <= 7.0; s += 0.05) {
    EXPECT_NEAR(path.curve.evaluate(s).z, terrain(1.1 + s), 2e-4) << s;
  }
  // Confidence = 1 · v_ref / (v_ref + 1e-4) = 0.0025 / 0.0026.
  EXPECT_NEAR(path.confidence, 0.0025 / 0.0026, 1e-4);
}

TEST(NominalPath, NeighbourAveragingSmoothsAlongTheMotion) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 12.0);
  // A single high cell 3 m ahead: with N = 5 it moves the fitted point by a fifth.
  const CellIndex bump = index_of(Position(4.1, 0.1), 0.2);
  Cell& c = map.tile_for_update(tile_of(bump))->cells[static_cast<std::size_t>(offset_in_tile(bump))];
  c.z += 0.10F;
  const double mean5 = (terrain(3.7) + terrain(3.9) + terrain(4.1) + terrain(4.3) + terrain(4.5)) / 5.0;
  PathParams line;  // the paper's single line of cells, plain mean
  line.neighbours = 5;
  line.lateral_half_width = 0.0;
  line.outlier_tolerance = 0.0;
  NominalPathFitter fitter_line(line);
  const NominalPath& path = fitter_line.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(path.valid);
  EXPECT_NEAR(path.curve.evaluate(3.0).z, mean5 + 0.10 / 5.0, 1e-5);
  // A strip of ±0.6 m across (7 cells): the same bump weighs 1 in 35 (the terrain varies only
  // along x, so the strip's mean is the line's).
  PathParams strip_params;
  strip_params.neighbours = 5;
  strip_params.outlier_tolerance = 0.0;
  NominalPathFitter fitter_strip(strip_params);
  const NominalPath& strip = fitter_strip.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(strip.valid);
  EXPECT_NEAR(strip.curve.evaluate(3.0).z, mean5 + 0.10 / 35.0, 1e-5);
}

TEST(NominalPath, ACellFarFromItsWindowsMedianIsLeftOutOfTheMean) {
  // One cell initialised by a dust return 1.9 m up (its first and only hit: the map's gate had
  // nothing to compare it with), as the gentle closed loop once saw 3 m ahead of the blade.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 12.0);
  const CellIndex dust = index_of(Position(4.1, 0.5), 0.2);
  Cell& c = map.tile_for_update(tile_of(dust))->cells[static_cast<std::size_t>(offset_in_tile(dust))];
  c.z += 1.9F;
  const Eigen::Vector3d e(1.1, 0.1, 0.0);
  PathParams plain;
  plain.outlier_tolerance = 0.0;
  NominalPathFitter fitter_plain(plain);
  const NominalPath& lifted = fitter_plain.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(lifted.valid);
  EXPECT_GT(lifted.curve.evaluate(3.0).z - terrain(4.1), 0.02);  // the mean is lifted
  EXPECT_EQ(lifted.outlier_cells, 0);
  NominalPathFitter fitter(PathParams{});  // default tolerance 0.1 m
  const NominalPath& path = fitter.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(path.valid);
  EXPECT_GT(path.outlier_cells, 0);
  for (double s = 1.0; s <= 7.0; s += 0.1) {
    EXPECT_NEAR(path.curve.evaluate(s).z, terrain(1.1 + s), 3e-3) << s;
  }
  // A real rise that fills the window is kept (it is the median).
  ElevationMap step(GridParams{}, ForgetParams{});
  step.set_time_origin(0.0);
  paint_flat(step, -2.0, 4.0, 0.0F);
  paint_flat(step, 4.0, 12.0, 0.3F);
  NominalPathFitter fitter_step(PathParams{});
  const NominalPath& rise = fitter_step.fit(step, 0.0, e, 0.0);
  ASSERT_TRUE(rise.valid);
  EXPECT_NEAR(rise.curve.evaluate(5.5).z, 0.3, 0.01);
  EXPECT_NEAR(rise.curve.evaluate(1.0).z, 0.0, 0.01);
}

TEST(NominalPath, TheLateralStripFillsTheLinesBetweenScannerColumns) {
  // Observed lines of cells every third row across (a sparse scanner's columns), none on the
  // centre line: one line of cells finds nothing, the strip finds every point.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  const double res = map.resolution();
  for (double x = -2.0 + 0.5 * res; x < 12.0; x += res) {
    for (int row : {-4, -1, 2, 5}) {
      const CellIndex c = index_of(Position(x, (row + 0.5) * res), res);
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      ElevationMap::fuse(cell, static_cast<float>(terrain(center_of(c, res).x())), 1e-4F, 0.0F, map.forget());
    }
  }
  PathParams line;
  line.lateral_half_width = 0.0;
  NominalPathFitter fitter_line(line);
  const Eigen::Vector3d e(1.1, 0.1, 0.0);
  EXPECT_FALSE(fitter_line.fit(map, 0.0, e, 0.0).valid);
  NominalPathFitter fitter_strip(PathParams{});
  const NominalPath& strip = fitter_strip.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(strip.valid) << strip.invalid_reason;
  EXPECT_DOUBLE_EQ(strip.coverage, 1.0);
  EXPECT_NEAR(strip.curve.evaluate(3.0).z, terrain(4.1), 5e-3);
}

TEST(NominalPath, SuccessivePathsAreClampedC1AtTheNewStart) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 14.0);
  NominalPathFitter fitter(PathParams{});
  const NominalPath first = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(first.valid);
  // The map changes ahead (soil moved) and the machine advanced 0.4 m in 1 s.
  paint(map, 5.0, 14.0, 1e-4F);
  const NominalPath& second = fitter.fit(map, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
  ASSERT_TRUE(second.valid);
  EXPECT_TRUE(second.clamped);
  const spline::Sample prev = first.curve.evaluate(0.4);
  const spline::Sample now = second.curve.evaluate(0.0);
  EXPECT_NEAR(now.z, prev.z, 1e-12);
  EXPECT_NEAR(now.dzds, prev.dzds, 1e-12);
  EXPECT_DOUBLE_EQ(second.start_z, prev.z);
  EXPECT_EQ(second.seq, first.seq + 1);
}

// Cells of [x0, x1) × [-3, 3) set to elevation z (replacing what was there).
void paint_flat(ElevationMap& map, double x0, double x1, float z) {
  const double res = map.resolution();
  for (double x = x0 + 0.5 * res; x < x1; x += res) {
    for (double y = -3.0 + 0.5 * res; y < 3.0; y += res) {
      const CellIndex c = index_of(Position(x, y), res);
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell = Cell{};
      ElevationMap::fuse(cell, z, 1e-4F, 0.0F, map.forget());
    }
  }
}

// min and max of z_G over [0, 8] m.
std::pair<double, double> range_of(const NominalPath& p) {
  double lo = 1e9, hi = -1e9;
  for (double s = 0.0; s <= 8.0; s += 0.02) {
    lo = std::min(lo, p.curve.evaluate(s).z);
    hi = std::max(hi, p.curve.evaluate(s).z);
  }
  return {lo, hi};
}

TEST(NominalPath, AClampedStartBlendsIntoTheDataWithoutOvershoot) {
  // A 10 % ramp, then the soil ahead of the new start is moved: the map reads flat at 0 from
  // 0.4 m ahead of the new start on. The second path is clamped to the first (on the ramp:
  // z ≈ 0.04, slope 0.1) at its start, which disagrees with the data right after it.
  auto second_path = [](double blend) {
    ElevationMap map(GridParams{}, ForgetParams{});
    map.set_time_origin(0.0);
    const double res = map.resolution();
    for (double x = -2.0 + 0.5 * res; x < 14.0; x += res) paint_flat(map, x - 0.5 * res, x + 0.5 * res, static_cast<float>(0.1 * (x - 1.1)));
    PathParams pp;
    pp.clamp_blend = blend;
    pp.neighbours = 5;            // the window arithmetic below
    pp.outlier_tolerance = 0.0;   // plain mean
    NominalPathFitter fitter(pp);
    EXPECT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
    paint_flat(map, 1.9, 14.0, 0.0F);
    NominalPath p = fitter.fit(map, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
    EXPECT_TRUE(p.valid && p.clamped);
    return p;
  };
  const NominalPath blended = second_path(1.0);
  const spline::Sample start = blended.curve.evaluate(0.0);
  EXPECT_NEAR(start.z, 0.04, 5e-3) << "clamped to the first path on the ramp";
  EXPECT_NEAR(start.dzds, 0.1, 0.02);
  const auto [lo, hi] = range_of(blended);
  EXPECT_GE(lo, -0.005) << "at most 5 mm below the data";
  EXPECT_LE(hi, start.z + 0.02) << "a gentle crest, not a hump";
  EXPECT_NEAR(blended.curve.evaluate(3.0).z, 0.0, 2e-3) << "follows the data after the blend";
  // clamp_blend 0: through every point, e.g. s = 0.4 (x = 1.9): the window of cell centres
  // x 1.5..2.3 holds three ramp cells (0.04, 0.06, 0.08; the flat part starts at the cell
  // [2.0, 2.2)) and two flat ones: mean 0.036.
  const NominalPath every = second_path(0.0);
  EXPECT_NEAR(every.curve.evaluate(0.4).z, 0.036, 1e-6);
  EXPECT_GT(std::fabs(blended.curve.evaluate(0.4).z - 0.036), 1e-3) << "the blend leaves that point out";
}

TEST(NominalPath, AClampThatDisagreesWithTheMapGivesANaturalStart) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_flat(map, -2.0, 14.0, 0.0F);
  NominalPathFitter fitter(PathParams{});
  ASSERT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  paint_flat(map, -2.0, 14.0, 0.10F);  // 10 cm of soil everywhere: the old path is off by 10 cm
  const NominalPath& p = fitter.fit(map, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
  ASSERT_TRUE(p.valid);
  EXPECT_FALSE(p.clamped);
  EXPECT_NEAR(p.curve.evaluate(0.0).z, 0.10, 1e-6);
  EXPECT_NEAR(p.start_z, 0.10, 1e-6);
  // Within the tolerance the clamp holds.
  paint_flat(map, -2.0, 14.0, 0.12F);
  const NominalPath& q = fitter.fit(map, 2.0, Eigen::Vector3d(1.9, 0.1, 0.0), 0.0);
  ASSERT_TRUE(q.valid);
  EXPECT_TRUE(q.clamped);
  EXPECT_NEAR(q.curve.evaluate(0.0).z, 0.10, 1e-6);
}

TEST(NominalPath, MissingCellsGiveInvalidWithAReason) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, 0.0, 3.0);  // only the first 2 m ahead of e are mapped
  NominalPathFitter fitter(PathParams{});
  const NominalPath& path = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  EXPECT_FALSE(path.valid);
  EXPECT_EQ(path.confidence, 0.0F);
  EXPECT_NE(path.invalid_reason.find("known only to 1.8 m ahead (< 3.0 m)"), std::string::npos) << path.invalid_reason;
  ElevationMap empty(GridParams{}, ForgetParams{});
  empty.set_time_origin(0.0);
  const NominalPath& none = fitter.fit(empty, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.invalid_reason, "0 of 41 points ahead observed");
  // Nothing under the blade for 1.4 m (> max_gap) and no previous path: invalid.
  ElevationMap far(GridParams{}, ForgetParams{});
  far.set_time_origin(0.0);
  paint(far, 2.4, 12.0);
  const NominalPath& lead = fitter.fit(far, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  EXPECT_FALSE(lead.valid);
  EXPECT_NE(lead.invalid_reason.find("nothing observed within 1.4 m of the blade"), std::string::npos) << lead.invalid_reason;
}

TEST(NominalPath, ALongGapEndsThePathAndAnObstacleZeroesConfidence) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, 0.0, 4.0);
  paint(map, 5.6, 12.0);  // 1.6 m hole 2.9 m ahead of e: not interpolated (> max_gap 1 m)
  NominalPathFitter fitter(PathParams{});
  const NominalPath& gap = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  EXPECT_FALSE(gap.valid) << "the path would end 2.8 m ahead, before min_length";
  EXPECT_NE(gap.invalid_reason.find("a gap of"), std::string::npos) << gap.invalid_reason;
  EXPECT_EQ(gap.interpolated, 0);
  // With min_length 2 m the same map gives a valid path that ends before the hole.
  PathParams shorter;
  shorter.min_length = 2.0;
  NominalPathFitter fitter2(shorter);
  const NominalPath& cut = fitter2.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(cut.valid) << cut.invalid_reason;
  EXPECT_EQ(cut.interpolated, 0);
  EXPECT_EQ(cut.held, 0);
  EXPECT_LT(cut.s_data_end, 3.0);
  EXPECT_GT(cut.s_data_end, 2.0);
  EXPECT_NEAR(cut.curve.s_end(), cut.s_data_end, 1e-9) << "the curve ends at the last known point";
  // Confidence: the points beyond the end count nothing.
  EXPECT_LT(cut.confidence, 0.5F);
  paint(map, 3.0, 7.0);
  const NominalPath& blocked = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0, true);
  EXPECT_TRUE(blocked.valid);
  EXPECT_TRUE(blocked.obstacle);
  EXPECT_EQ(blocked.confidence, 0.0F);
}

// A crest at x = 5 m with its shadow: cells of [5.2, 5.8) behind it unobserved (0.6 m, ≤ max_gap).
// On the single line (N = 1), the gap's points are filled by the monotone cubic between the crest
// and the next observed point: within the two known elevations, never above the crest.
double crest(double x) { return 0.1 * std::cos(2.0 * std::numbers::pi * (x - 5.0) / 4.0); }

void paint_fn(ElevationMap& map, double x0, double x1, double (*f)(double)) {
  const double res = map.resolution();
  for (double x = x0 + 0.5 * res; x < x1; x += res) {
    for (double y = -3.0 + 0.5 * res; y < 3.0; y += res) {
      const CellIndex c = index_of(Position(x, y), res);
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell = Cell{};
      ElevationMap::fuse(cell, static_cast<float>(f(center_of(c, res).x())), 1e-4F, 0.0F, map.forget());
    }
  }
}

PathParams single_line() {
  PathParams pp;
  pp.neighbours = 1;
  pp.lateral_half_width = 0.0;
  pp.outlier_tolerance = 0.0;
  return pp;
}

TEST(NominalPath, AShadowGapBehindACrestIsInterpolatedWithoutACrest) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -2.0, 5.2, crest);
  paint_fn(map, 5.8, 12.0, crest);
  NominalPathFitter fitter(single_line());
  const Eigen::Vector3d e(1.1, 0.1, 0.0);  // points at cell centres x = 1.1 + 0.2 k
  const NominalPath& p = fitter.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(p.valid) << p.invalid_reason;
  EXPECT_EQ(p.interpolated, 3);  // x = 5.3, 5.5, 5.7
  EXPECT_NEAR(p.s_data_end, 8.0, 1e-9);
  // The known neighbours: x = 5.1 (0.0988) and 5.9 (0.0891): the fill is between them (the
  // natural spline through the observed points alone would follow the trend across).
  const double za = crest(5.1), zb = crest(5.9);
  for (double x = 5.15; x < 5.9; x += 0.05) {
    const double z = p.curve.evaluate(x - 1.1).z;
    EXPECT_LE(z, za + 2e-4) << x;
    EXPECT_GE(z, zb - 2e-4) << x;
  }
  // The true terrain is within 1 cm there (the chord of a gentle crest).
  for (double x = 5.3; x < 5.8; x += 0.2) EXPECT_NEAR(p.curve.evaluate(x - 1.1).z, crest(x), 0.01) << x;
  // Confidence: 38 observed + 0.5 · 3 interpolated of 41, times v_ref / (v_ref + 1e-4).
  EXPECT_NEAR(p.confidence, (38.0 + 1.5) / 41.0 * 0.0025 / 0.0026, 1e-4);
}

TEST(NominalPath, FullyObservedGroundIsUnchangedByTheOcclusionHandling) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -2.0, 12.0, crest);
  NominalPathFitter fitter(PathParams{});
  const NominalPath& p = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(p.valid);
  EXPECT_EQ(p.interpolated, 0);
  EXPECT_EQ(p.held, 0);
  EXPECT_DOUBLE_EQ(p.coverage, 1.0);
  EXPECT_NEAR(p.s_data_end, 8.0, 1e-9);
  EXPECT_EQ(p.curve.size(), 40U);
  EXPECT_NEAR(p.confidence, 0.0025 / 0.0026, 1e-4);
}

TEST(NominalPath, BeyondTheLastObservedPointThePreviousShapeIsHeldWithLowerConfidence) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -2.0, 12.0, crest);
  NominalPathFitter fitter(single_line());
  const NominalPath first = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(first.valid);
  // 1 s later, 0.4 m on, and the map has nothing beyond x = 4.0 (e.g. a new map after a restart
  // of the lidar intake whose far cells are not in yet; or behind a crest): the previous path is
  // held from there to its end (x = 9.1), 5.0 m of shape instead of an invalid path.
  ElevationMap near(GridParams{}, ForgetParams{});
  near.set_time_origin(0.0);
  paint_fn(near, -2.0, 4.0, crest);
  const NominalPath& held = fitter.fit(near, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
  ASSERT_TRUE(held.valid) << held.invalid_reason;
  EXPECT_EQ(held.held, 26);    // x = 4.1 .. 9.1 (the previous path's end)
  EXPECT_EQ(held.interpolated, 0);
  EXPECT_NEAR(held.s_data_end, 7.6, 1e-9);
  for (double x = 4.5; x <= 9.0; x += 0.5) {
    EXPECT_NEAR(held.curve.evaluate(x - 1.5).z, first.curve.evaluate(x - 1.1).z, 2e-3) << x;
  }
  // 13 observed points (x = 1.5..3.9) + 0.5 · 26 held of 41; the cells, painted at t = 0 with
  // 1e-4 m², have forgotten for 1 s at q = 1e-4 m²/s: 2e-4 m².
  EXPECT_NEAR(held.confidence, (13.0 + 13.0) / 41.0 * 0.0025 / 0.0027, 1e-4);
  EXPECT_LT(held.confidence, first.confidence * 0.7F);
  // Too old (> clamp_max_age) or turned (> clamp_max_heading): nothing is held.
  NominalPathFitter late(single_line());
  ASSERT_TRUE(late.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  const NominalPath& old = late.fit(near, 4.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
  EXPECT_EQ(old.held, 0);
  EXPECT_FALSE(old.valid) << "known only to 2.4 m";
  NominalPathFitter turned(single_line());
  ASSERT_TRUE(turned.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  EXPECT_EQ(turned.fit(near, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.4).held, 0);
}

TEST(NominalPath, AHeldShapeThatDisagreesWithTheMapIsNotHeld) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -2.0, 12.0, crest);
  NominalPathFitter fitter(single_line());
  ASSERT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  // The ground before the unobserved part was cut 10 cm: the old shape beyond does not fit it.
  ElevationMap cut(GridParams{}, ForgetParams{});
  cut.set_time_origin(0.0);
  paint_flat(cut, -2.0, 4.0, -0.10F);
  const NominalPath& p = fitter.fit(cut, 1.0, Eigen::Vector3d(1.5, 0.1, 0.0), 0.0);
  EXPECT_EQ(p.held, 0);
  EXPECT_FALSE(p.valid);
}

TEST(NominalPath, AStaleLidarMakesThePathInvalid) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 12.0);
  NominalPathFitter fitter(PathParams{});  // max_data_age 1 s
  const Eigen::Vector3d e(1.1, 0.1, 0.0);
  EXPECT_TRUE(fitter.fit(map, 10.0, e, 0.0, false, 9.2).valid) << "a frame 0.8 s old";
  const NominalPath& stale = fitter.fit(map, 11.0, e, 0.0, false, 9.2);
  EXPECT_FALSE(stale.valid);
  EXPECT_NE(stale.invalid_reason.find("newest lidar frame 1.8 s old"), std::string::npos) << stale.invalid_reason;
  EXPECT_TRUE(fitter.fit(map, 12.0, e, 0.0).valid) << "not checked without a frame time";
  const NominalPath& none = fitter.fit(map, 13.0, e, 0.0, false, -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.invalid_reason, "no lidar frame integrated yet");
}


// A map like the lidar leaves it: terrain plus 1 cm noise, a few dust cells 20 cm high, and a
// third of the cells never observed (lines between the scanner's columns, holes), fixed seed.
void paint_scanned(ElevationMap& map, unsigned seed) {
  const double res = map.resolution();
  std::uint32_t r = seed;
  const auto next = [&] {  // xorshift: the same sequence on every platform
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    return static_cast<double>(r) / 4294967296.0;
  };
  for (double x = -4.0 + 0.5 * res; x < 16.0; x += res) {
    for (double y = -5.0 + 0.5 * res; y < 5.0; y += res) {
      const double u = next(), n = next() - 0.5, d = next();
      if (u < 0.33) continue;
      const CellIndex c = index_of(Position(x, y), res);
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell = Cell{};
      const double z = terrain(center_of(c, res).x()) + 0.02 * n + (d < 0.01 ? 0.2 : 0.0);
      ElevationMap::fuse(cell, static_cast<float>(z), 1e-4F, static_cast<float>(next()), map.forget());
    }
  }
}

TEST(NominalPath, SharedRowsGiveTheWindowsMeansExactly) {
  // kRows (the default) reads each line of cells across once for the N windows holding it;
  // kWindows reads every window afresh. Same cells, same order: the same paths, bit for bit,
  // over 40 successive fits (clamped, held, outliers), at a heading off the grid's axes too,
  // with the window mean and with the curvature fit.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_scanned(map, 7U);
  // Also with the curvature fit on (curvature_t 2): its rows come from the same cells.
  for (const auto& [psi, curvature_t] : {std::pair{0.0, 0.0}, std::pair{0.37, 0.0},
                                        std::pair{0.0, 2.0}, std::pair{0.37, 2.0}}) {
    PathParams pp;
    pp.curvature_t = curvature_t;
    NominalPathFitter rows(pp, WindowSampling::kRows);
    NominalPathFitter windows(pp, WindowSampling::kWindows);
    const Eigen::Vector2d dir(std::cos(psi), std::sin(psi));
    int valid = 0, outliers = 0;
    for (int k = 0; k < 40; ++k) {
      // Off the cell boundaries: a point exactly on one may round to either side, and the two
      // sum s + j·res differently there (one row is one position in kRows).
      const Eigen::Vector2d p = Eigen::Vector2d(-1.0313, -0.4127) + (0.04507 * k) * dir;
      const Eigen::Vector3d e(p.x(), p.y(), 0.0);
      const NominalPath& a = rows.fit(map, 0.1 * k, e, psi);
      const NominalPath& b = windows.fit(map, 0.1 * k, e, psi);
      ASSERT_EQ(a.valid, b.valid) << k;
      ASSERT_EQ(a.clamped, b.clamped) << k;
      EXPECT_EQ(a.outlier_cells, b.outlier_cells) << k;
      EXPECT_EQ(a.coverage, b.coverage) << k;
      EXPECT_EQ(a.mean_variance, b.mean_variance) << k;
      ASSERT_EQ(a.curve.size(), b.curve.size()) << k;
      for (std::size_t i = 0; i < a.curve.size(); ++i) {
        EXPECT_EQ(a.curve.segment(i).g0, b.curve.segment(i).g0) << k << " " << i;
        EXPECT_EQ(a.curve.segment(i).g1, b.curve.segment(i).g1) << k << " " << i;
      }
      valid += a.valid ? 1 : 0;
      outliers += a.outlier_cells;
    }
    EXPECT_EQ(valid, 40) << psi << " " << curvature_t;
    EXPECT_GT(outliers, 0) << "the dust cells were in the windows";
  }
}

TEST(NominalPath, TenFitsASecondStayC1AtEveryHandoverAndOnTheTerrain) {
  // 10 Hz at 0.45 m/s: a new path every 4.5 cm, each clamped to the one in use at its start.
  // The chain of clamps must neither break C1 at a handover nor drift from the terrain (each
  // start is the previous path's value, each blend reaches the map 1 m ahead).
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -2.0, 20.0);
  NominalPathFitter fitter(PathParams{});
  NominalPath previous;
  double worst = 0.0;
  for (int k = 0; k < 100; ++k) {
    const double x = 0.1 + 0.045 * k;
    const NominalPath& p = fitter.fit(map, 0.1 * k, Eigen::Vector3d(x, 0.1, 0.0), 0.0);
    ASSERT_TRUE(p.valid) << k << ": " << p.invalid_reason;
    if (k > 0) {
      ASSERT_TRUE(p.clamped) << k;
      const spline::Sample old = previous.curve.evaluate(x - previous.start_I.x());
      const spline::Sample now = p.curve.evaluate(0.0);
      EXPECT_NEAR(now.z, old.z, 1e-12) << k;
      EXPECT_NEAR(now.dzds, old.dzds, 1e-12) << k;
    }
    for (double s = 0.0; s <= 6.0; s += 0.1) worst = std::max(worst, std::fabs(p.curve.evaluate(s).z - terrain(x + s)));
    previous = p;
  }
  // The window's averaging of a curved terrain (N = 13 cells, 2.4 m) and the blend: millimetres.
  EXPECT_LT(worst, 0.01);
}


// Flat to x = 4 m, then a 10 % ramp up.
double ramp_at_4(double x) { return x < 4.0 ? 0.0 : 0.1 * (x - 4.0); }

// The feedforward slope dozer-control takes from the paths while e travels from x = 0.1 to 9 m
// over the ramp in steps of 2.25 cm (20 Hz at 0.45 m/s), a path fitted every `every` steps: the
// 2 m secant around e on the path in use, linear before s = 0 as PiecewiseCubic continues it,
// with the handover fade of BladeLaw as shipped (docs/control.md: the step to a new path's slope,
// at most ±0.01, fades linearly over 2 m of travel). Each handover is checked C1. Returns
// ∫ slope dx over the travel [m]: for the same ramp, 0.1 m less means the slope comes 1 m later.
double feedforward_slope_area(const PathParams& pp, int every) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -3.0, 20.0, ramp_at_4);
  NominalPathFitter fitter(pp);
  NominalPath in_use;
  double area = 0.0, offset = 0.0, faded = 0.0, slope_out = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double x = 0.1 + 0.0225 * k;
    const double s = x - (k == 0 ? x : in_use.start_I.x());
    if (k % every == 0) {
      const NominalPath& p = fitter.fit(map, 0.05 * k, Eigen::Vector3d(x, 0.1, 0.0), 0.0);
      EXPECT_TRUE(p.valid) << k << ": " << p.invalid_reason;
      if (k > 0) {
        EXPECT_TRUE(p.clamped) << k;
        const spline::Sample old = in_use.curve.evaluate(s);
        const spline::Sample now = p.curve.evaluate(0.0);
        EXPECT_NEAR(now.z, old.z, 1e-12) << k;
        EXPECT_NEAR(now.dzds, old.dzds, 1e-12) << k;
      }
      in_use = p;
    }
    const double se = x - in_use.start_I.x();
    const double secant = (in_use.curve.evaluate(se + 1.0).z - in_use.curve.evaluate(se - 1.0).z) / 2.0;
    if (k % every == 0) {
      offset = k > 0 ? std::clamp(slope_out - secant, -0.01, 0.01) : 0.0;
      faded = 0.0;
    } else {
      faded += 0.0225;
    }
    slope_out = secant + offset * std::max(0.0, 1.0 - faded / 2.0);
    area += slope_out * 0.0225;
  }
  return area;
}

TEST(NominalPath, TwentyFitsASecondKeepUpWithTheSlopeOfOneFitASecond) {
  // At 20 Hz each path is clamped 2.25 cm into the last one. With a new blend at every fit e
  // stayed in the first centimetres of a blend, and the feedforward slope over the ramp came
  // 0.09 m of travel after the 1 Hz one, on a map that does not change (in the closed loop
  // 0.10–0.15 m; docs/performance.md "Path latency"). With the blend's end held in place
  // (clamp_blend_hold 0.3) e passes through each blend as at 1 Hz: the slope is no later. (The
  // closed loop did not gain from it: docs/performance.md "Path latency"; the shipped value is 0.)
  PathParams before;
  before.clamp_blend_hold = 0.0;  // a new blend at every fit, as before
  const double one_hz = feedforward_slope_area(before, 20);
  EXPECT_NEAR(one_hz, 0.1 * (9.0 - 4.0), 0.1) << "the ramp's slope from about x = 4 on";
  const double lag_before = (one_hz - feedforward_slope_area(before, 1)) / 0.1;
  PathParams held;
  held.clamp_blend_hold = 0.3;
  const double lag = (one_hz - feedforward_slope_area(held, 1)) / 0.1;
  EXPECT_GT(lag_before, 0.05) << "a new blend at every fit: the 20 Hz slope lagged [m of travel]";
  EXPECT_LE(lag, 0.0) << "20 Hz, blend held: no later than 1 Hz [m of travel]";
}

// The kept part's value at the join from the left: the segment before the join's knot,
// evaluated at its far end (evaluate() at the join gives the fitted segment, the right side).
spline::Sample left_of(const spline::PiecewiseCubic& c, double join) {
  const std::size_t k = c.find(join);
  EXPECT_GT(k, 0U);
  EXPECT_NEAR(c.segment(k).s0, join, 1e-12) << "the join is a knot";
  const spline::Segment& g = c.segment(k - 1);
  const double d = join - g.s0;
  return spline::Sample{g.g0 + d * (g.g1 + d * (g.g2 + d * g.g3)), g.g1 + d * (2.0 * g.g2 + 3.0 * d * g.g3),
                        0.0, false};
}

PathParams incremental() {
  PathParams pp;
  pp.keep_ahead = 1.2;
  pp.keep_behind = 1.5;
  return pp;
}

TEST(NominalPath, AnIncrementalRefitKeepsThePathInUseAroundTheBladeAndJoinsItC1) {
  // 10 Hz at 0.45 m/s: a path every 4.5 cm. Each keeps the one in use from 1.5 m behind e to the
  // join 1.2 m ahead (snapped to a kept knot < 0.1 m below), fitted beyond: at the blade and over
  // the 2 m secant window it is the path in use exactly, C1 at the join, and the chain of
  // fits neither drifts from the terrain nor packs knots closer than half a step.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -3.0, 20.0);
  NominalPathFitter fitter(incremental());
  NominalPath in_use;
  double worst = 0.0;
  int kept = 0;
  for (int k = 0; k < 100; ++k) {
    const double x = 0.1 + 0.045 * k;
    const NominalPath& p = fitter.fit(map, 0.1 * k, Eigen::Vector3d(x, 0.1, 0.0), 0.0);
    ASSERT_TRUE(p.valid) << k << ": " << p.invalid_reason;
    if (k > 0) {
      ASSERT_TRUE(p.clamped) << k;
      ASSERT_GT(p.keep_end, 1.1 - 1e-9) << k;
      ASSERT_LE(p.keep_end, 1.2 + 1e-9) << k;
      ++kept;
      const double d = x - in_use.start_I.x();  // the new start on the path in use
      for (double s = -1.0; s <= p.keep_end; s += 0.05) {
        const spline::Sample old = in_use.curve.evaluate(d + s);
        const spline::Sample now = p.curve.evaluate(s);
        EXPECT_NEAR(now.z, old.z, 1e-9) << k << " s " << s;
        EXPECT_NEAR(now.dzds, old.dzds, 1e-9) << k << " s " << s;
      }
      const spline::Sample left = left_of(p.curve, p.keep_end);
      const spline::Sample right = p.curve.evaluate(p.keep_end);
      EXPECT_NEAR(left.z, right.z, 1e-9) << k << ": z continuous at the join";
      EXPECT_NEAR(left.dzds, right.dzds, 1e-9) << k << ": dz/ds continuous at the join";
      EXPECT_GE(p.curve.s_begin(), -1.5 - 1e-9) << k << ": the kept part reaches keep_behind back";
      for (std::size_t i = 1; i < p.curve.size(); ++i)
        EXPECT_GE(p.curve.segment(i).s0 - p.curve.segment(i - 1).s0, 0.1 - 1e-9) << k << " knot " << i;
    }
    for (double s = 0.0; s <= 6.0; s += 0.1) worst = std::max(worst, std::fabs(p.curve.evaluate(s).z - terrain(x + s)));
    in_use = p;
  }
  EXPECT_EQ(kept, 99);
  // The windows' averaging (N = 13 cells) and the blend beyond each join: millimetres.
  EXPECT_LT(worst, 0.01);
}

TEST(NominalPath, AKeptPartFollowsThePathInUseAlongATurnedHeading) {
  // The machine turns by 0.05 rad between two fits: the kept part along the new heading is the
  // path in use where control evaluates it, at s_prev = d + cos(0.05)·s (eq. 6 scaled by it).
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -3.0, 20.0);
  NominalPathFitter fitter(incremental());
  const NominalPath first = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(first.valid) << first.invalid_reason;
  const double psi = 0.05;
  const NominalPath& p = fitter.fit(map, 0.1, Eigen::Vector3d(1.15, 0.1, 0.0), psi);
  ASSERT_TRUE(p.valid) << p.invalid_reason;
  ASSERT_GT(p.keep_end, 0.0);
  const double c = std::cos(psi);
  for (double s = -1.0; s <= p.keep_end; s += 0.05) {
    const spline::Sample old = first.curve.evaluate(0.05 + c * s);
    const spline::Sample now = p.curve.evaluate(s);
    EXPECT_NEAR(now.z, old.z, 1e-9) << s;
    EXPECT_NEAR(now.dzds, c * old.dzds, 1e-9) << s;
  }
}

TEST(NominalPath, ATerrainChangeAtTheJoinRefitsTheWholePath) {
  // A 10 cm step painted at x = 2.2..4 m after the first fit: beyond the join (e + 1.2 m) the map
  // now disagrees with the path in use by more than clamp_tolerance, so nothing is kept (the path
  // in use carried the old ground), and the clamp at e decides as without keep_ahead.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -3.0, 20.0);
  NominalPathFitter fitter(incremental());
  ASSERT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  ASSERT_GT(fitter.fit(map, 0.1, Eigen::Vector3d(1.15, 0.1, 0.0), 0.0).keep_end, 0.0)
      << "unchanged ground: kept";
  for (double x = 2.3; x < 4.0; x += 0.2) paint_flat(map, x - 0.1, x + 0.1, static_cast<float>(terrain(x) + 0.1));
  const NominalPath& p = fitter.fit(map, 0.2, Eigen::Vector3d(1.2, 0.1, 0.0), 0.0);
  ASSERT_TRUE(p.valid) << p.invalid_reason;
  EXPECT_EQ(p.keep_end, 0.0);
  EXPECT_TRUE(p.clamped) << "the ground at e is unchanged: clamped at e";
  EXPECT_GT(p.curve.evaluate(2.0).z, terrain(3.2) + 0.05) << "the step is in the path";
}

PathParams confirming() {
  PathParams pp;
  pp.period = 0.05;
  pp.confirm_tolerance = 0.02;
  return pp;
}

TEST(NominalPath, AFitThatAgreesWithThePathInUseConfirmsItUnchanged) {
  // Unchanged ground, e 2.25 cm further per fit at 20 Hz: each fit agrees with the path in use,
  // so that path goes out again (same fit time, start and curve; a new seq) until it is
  // confirm_max_age old, when the fit replaces it.
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -3.0, 20.0);
  NominalPathFitter fitter(confirming());
  const NominalPath first = fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0);
  ASSERT_TRUE(first.valid) << first.invalid_reason;
  EXPECT_FALSE(first.confirmed);
  std::uint64_t seq = first.seq;
  int k = 1;
  for (; k < 19; ++k) {
    const NominalPath& p = fitter.fit(map, 0.05 * k, Eigen::Vector3d(1.1 + 0.0225 * k, 0.1, 0.0), 0.0);
    ASSERT_TRUE(p.valid) << k;
    EXPECT_TRUE(p.confirmed) << k;
    EXPECT_GT(p.seq, seq) << "every path has its own seq";
    seq = p.seq;
    EXPECT_EQ(p.t, first.t) << k;
    EXPECT_EQ(p.start_I, first.start_I) << k;
    ASSERT_EQ(p.curve.size(), first.curve.size()) << k;
    for (std::size_t j = 0; j < p.curve.size(); ++j) EXPECT_EQ(p.curve.segment(j).g0, first.curve.segment(j).g0);
  }
  EXPECT_EQ(fitter.confirmed(), 18U);
  // 1.0 s after the path in use was fitted: replaced, and the next fits confirm the new one.
  const NominalPath& fresh = fitter.fit(map, 1.0, Eigen::Vector3d(1.1 + 0.0225 * 20, 0.1, 0.0), 0.0);
  ASSERT_TRUE(fresh.valid);
  EXPECT_FALSE(fresh.confirmed);
  EXPECT_EQ(fresh.t, 1.0);
  const NominalPath& next = fitter.fit(map, 1.05, Eigen::Vector3d(1.1 + 0.0225 * 21, 0.1, 0.0), 0.0);
  EXPECT_TRUE(next.confirmed);
  EXPECT_EQ(next.t, 1.0);
}

TEST(NominalPath, AChangeAheadBeyondTheToleranceReplacesThePathInUseAtTheNextFit) {
  // 6 cm dug out of the ground over 1.4 m between two fits. 1.6 m ahead of e (within
  // confirm_ahead; the points' 2.6 m windows average it to ~3 cm, beyond confirm_tolerance) the
  // next fit is sent, not the path in use; 5 m ahead (every point it moves lies beyond
  // confirm_ahead) the path in use stays confirmed.
  for (const double ahead : {1.6, 5.0}) {
    ElevationMap map(GridParams{}, ForgetParams{});
    map.set_time_origin(0.0);
    paint(map, -3.0, 20.0);
    NominalPathFitter fitter(confirming());
    ASSERT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
    ASSERT_TRUE(fitter.fit(map, 0.05, Eigen::Vector3d(1.12, 0.1, 0.0), 0.0).confirmed);
    const double x0 = 1.1 + ahead;
    for (double x = x0 + 0.1; x < x0 + 1.4; x += 0.2) {
      paint_flat(map, x - 0.1, x + 0.1, static_cast<float>(terrain(x) - 0.06));
    }
    const NominalPath& p = fitter.fit(map, 0.1, Eigen::Vector3d(1.14, 0.1, 0.0), 0.0);
    ASSERT_TRUE(p.valid) << p.invalid_reason;
    if (ahead < 3.0) {
      EXPECT_FALSE(p.confirmed);
      EXPECT_EQ(p.t, 0.1);
      EXPECT_LT(p.curve.evaluate(x0 + 0.7 - 1.14).z, terrain(x0 + 0.7) - 0.02) << "the dip is in the path";
    } else {
      EXPECT_TRUE(p.confirmed);
      EXPECT_EQ(p.t, 0.0);
    }
  }
}

TEST(NominalPath, AnObstacleVerdictThatChangesIsNeverAConfirmation) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint(map, -3.0, 20.0);
  NominalPathFitter fitter(confirming());
  ASSERT_TRUE(fitter.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  const NominalPath& p = fitter.fit(map, 0.05, Eigen::Vector3d(1.12, 0.1, 0.0), 0.0, true);
  EXPECT_FALSE(p.confirmed);
  EXPECT_TRUE(p.obstacle);
  EXPECT_EQ(p.confidence, 0.0F);
  PathParams off = confirming();
  off.confirm_tolerance = 0.0;
  NominalPathFitter plain(off);
  ASSERT_TRUE(plain.fit(map, 0.0, Eigen::Vector3d(1.1, 0.1, 0.0), 0.0).valid);
  EXPECT_FALSE(plain.fit(map, 0.05, Eigen::Vector3d(1.12, 0.1, 0.0), 0.0).confirmed) << "0: off";
  EXPECT_EQ(plain.confirmed(), 0U);
}

// The feedforward model of feedforward_slope_area, without control's fade: the largest step of
// the 2 m secant at e across a handover, with a path every `every` steps of 2.25 cm over the ramp.
double largest_secant_step(const PathParams& pp, int every, double* area) {
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_fn(map, -3.0, 20.0, ramp_at_4);
  NominalPathFitter fitter(pp);
  NominalPath in_use;
  double worst = 0.0;
  *area = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double x = 0.1 + 0.0225 * k;
    const auto secant = [&](const NominalPath& p) {
      const double se = x - p.start_I.x();
      return (p.curve.evaluate(se + 1.0).z - p.curve.evaluate(se - 1.0).z) / 2.0;
    };
    if (k % every == 0) {
      const NominalPath& p = fitter.fit(map, 0.05 * k, Eigen::Vector3d(x, 0.1, 0.0), 0.0);
      EXPECT_TRUE(p.valid) << k << ": " << p.invalid_reason;
      if (k > 0) worst = std::max(worst, std::fabs(secant(p) - secant(in_use)));
      in_use = p;
    }
    *area += secant(in_use) * 0.0225;
  }
  return worst;
}

TEST(NominalPath, AnIncrementalRefitChangesNothingTheBladesSecantSeesAtAHandover) {
  // Over the ramp at 20 Hz, refitted whole, each handover steps control's secant (what its fade
  // then smooths); kept from 1.5 m behind to 1.2 m ahead, no handover moves it (1e-9), and the
  // slope still rises with the ramp as at 1 Hz.
  double area_1hz = 0.0, area_refit = 0.0, area_kept = 0.0;
  largest_secant_step(PathParams{}, 20, &area_1hz);
  const double refit = largest_secant_step(PathParams{}, 1, &area_refit);
  const double kept = largest_secant_step(incremental(), 1, &area_kept);
  EXPECT_GT(refit, 1e-4) << "refitted at e, a handover steps the secant";
  EXPECT_LT(kept, 1e-9);
  EXPECT_NEAR(area_kept, 0.1 * (9.0 - 4.0), 0.1) << "the ramp's slope from about x = 4 on";
  std::printf("secant area 1 Hz %.4f, 20 Hz refit %.4f, 20 Hz kept %.4f [m]; largest handover step refit %.2e kept %.2e\n",
              area_1hz, area_refit, area_kept, refit, kept);
}

// Frames every 50 ms with ±2 ms of stamp jitter: which of them make a fit due.
// Curved ground (docs/mapping.md "Curved ground"): a map of z = f(x) + noise in [−0.5, 0.5)·noise
// (σ = noise/√12), a fifth of the cells never observed, fixed seed.
void paint_noisy(ElevationMap& map, double (*f)(double), double noise, unsigned seed) {
  const double res = map.resolution();
  std::uint32_t r = seed;
  const auto next = [&] {  // xorshift, as paint_scanned
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    return static_cast<double>(r) / 4294967296.0;
  };
  for (double x = -4.0 + 0.5 * res; x < 16.0; x += res) {
    for (double y = -3.0 + 0.5 * res; y < 3.0; y += res) {
      const double u = next(), n = next() - 0.5;
      if (u < 0.2) continue;
      const CellIndex c = index_of(Position(x, y), res);
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell = Cell{};
      const double z = f(center_of(c, res).x()) + noise * n;
      // The cell's variance is the noise's (uniform over `noise`: noise²/12), floored at 1e-6.
      const auto v = static_cast<float>(std::max(noise * noise / 12.0, 1e-6));
      ElevationMap::fuse(cell, static_cast<float>(z), v, 0.0F, map.forget());
    }
  }
}

double wave_3m(double x) { return 0.12 * std::cos(2.0 * std::numbers::pi * x / 3.0); }
double level(double /*x*/) { return 0.0; }

// Half the range of z_G over s in [1, 7] m.
double half_range(const NominalPath& p) {
  double lo = 1e9, hi = -1e9;
  for (double s = 1.0; s <= 7.0; s += 0.02) {
    lo = std::min(lo, p.curve.evaluate(s).z);
    hi = std::max(hi, p.curve.evaluate(s).z);
  }
  return 0.5 * (hi - lo);
}

// RMS over s in [1, 7] m of z_G and of control's 2 m secant (z_G(s+1) − z_G(s−1))/2, the slope
// the blade law feeds forward (docs/control.md "Blade law").
std::pair<double, double> rms_z_and_secant(const NominalPath& p) {
  double z2 = 0.0, g2 = 0.0;
  int n = 0;
  for (double s = 1.0; s <= 7.0; s += 0.05, ++n) {
    const double z = p.curve.evaluate(s).z;
    const double g = 0.5 * (p.curve.evaluate(s + 1.0).z - p.curve.evaluate(s - 1.0).z);
    z2 += z * z;
    g2 += g * g;
  }
  return {std::sqrt(z2 / n), std::sqrt(g2 / n)};
}

TEST(NominalPath, TheCurvatureFitKeepsMostOfAThreeMetreWave) {
  // periodic_3m's waves (0.12 m, λ 3 m) with 1 cm of cell noise: the mean of 13 cells (2.6 m,
  // nearly a wavelength) flattens them; the window's local quadratic keeps most of the amplitude
  // and stays within the data (no crest above the wave's).
  ElevationMap map(GridParams{}, ForgetParams{});
  map.set_time_origin(0.0);
  paint_noisy(map, wave_3m, 0.035, 3U);
  const Eigen::Vector3d e(0.05, 0.03, 0.0);
  NominalPathFitter mean_fitter(PathParams{});
  const NominalPath& mean = mean_fitter.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(mean.valid) << mean.invalid_reason;
  PathParams curved;
  curved.curvature_t = 2.0;
  NominalPathFitter fitter(curved);
  const NominalPath& p = fitter.fit(map, 0.0, e, 0.0);
  ASSERT_TRUE(p.valid) << p.invalid_reason;
  std::printf("3 m wave of 0.12 m: half range mean %.4f, curvature fit %.4f\n", half_range(mean),
              half_range(p));
  EXPECT_LT(half_range(mean), 0.7 * 0.12);
  EXPECT_GT(half_range(p), 0.85 * 0.12);
  EXPECT_LT(half_range(p), 0.12 + 0.01);
  const auto rms_error = [&](const NominalPath& q) {
    double err2 = 0.0;
    int n = 0;
    for (double s = 1.0; s <= 7.0; s += 0.05, ++n) {
      const double d = q.curve.evaluate(s).z - wave_3m(e.x() + s);
      err2 += d * d;
    }
    return std::sqrt(err2 / n);
  };
  std::printf("  RMS error against the wave: mean %.4f m, curvature fit %.4f m\n",
              rms_error(mean), rms_error(p));
  EXPECT_GT(rms_error(mean), 0.03);
  EXPECT_LT(rms_error(p), 0.02);
}

TEST(NominalPath, OnNoisyFlatGroundTheCurvatureFitIsAsSmoothAsTheMean) {
  // Level ground with 2 cm of cell noise (σ 5.8 mm) over five seeds: the curvature is within its
  // noise almost everywhere, so the path is the mean's: z_G and the blade's 2 m secant as smooth
  // as with the mean (within 10 %).
  // Against it, the bare local quadratic (a vanishing threshold: always the quadratic's centre)
  // is rougher by its 1.5× noise gain: the threshold is what keeps flat ground smooth.
  PathParams curved;
  curved.curvature_t = 2.0;
  PathParams always;
  always.curvature_t = 1e-9;
  double mean_z = 0.0, mean_g = 0.0, fit_z = 0.0, fit_g = 0.0, quad_z = 0.0, quad_g = 0.0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    ElevationMap map(GridParams{}, ForgetParams{});
    map.set_time_origin(0.0);
    paint_noisy(map, level, 0.02, seed);
    const Eigen::Vector3d e(0.05, 0.03, 0.0);
    NominalPathFitter a(PathParams{});
    NominalPathFitter b(curved);
    NominalPathFitter c(always);
    const NominalPath& pa = a.fit(map, 0.0, e, 0.0);
    const NominalPath& pb = b.fit(map, 0.0, e, 0.0);
    const NominalPath& pc = c.fit(map, 0.0, e, 0.0);
    ASSERT_TRUE(pa.valid && pb.valid && pc.valid) << seed;
    const auto [za, ga] = rms_z_and_secant(pa);
    const auto [zb, gb] = rms_z_and_secant(pb);
    const auto [zc, gc] = rms_z_and_secant(pc);
    mean_z += za;
    mean_g += ga;
    fit_z += zb;
    fit_g += gb;
    quad_z += zc;
    quad_g += gc;
  }
  std::printf("noisy flat: RMS z %.5f (mean) %.5f (curvature fit) %.5f (quadratic), secant %.5f "
              "%.5f %.5f\n", mean_z / 5, fit_z / 5, quad_z / 5, mean_g / 5, fit_g / 5, quad_g / 5);
  EXPECT_LT(fit_z, 1.1 * mean_z);
  EXPECT_LT(fit_g, 1.1 * mean_g);
  EXPECT_GT(quad_z, 1.2 * mean_z);
  EXPECT_GT(quad_g, 1.2 * mean_g);
}

std::vector<int> fitted_frames(double period, int frames) {
  PathSchedule sched(period);
  std::vector<int> out;
  for (int i = 0; i < frames; ++i) {
    const double stamp = 100.0 + 0.05 * i + ((i * 7) % 5 - 2) * 0.001;
    if (sched.due_after_frame(stamp)) {
      out.push_back(i);
      sched.fitted(stamp + 0.06, stamp);
    }
  }
  return out;
}

TEST(PathSchedule, AFitFollowsTheFrameThatMakesItDue) {
  EXPECT_EQ(fitted_frames(0.1, 10), (std::vector<int>{0, 2, 4, 6, 8})) << "10 Hz: every second frame, jitter or not";
  EXPECT_EQ(fitted_frames(0.05, 4), (std::vector<int>{0, 1, 2, 3})) << "20 Hz: every frame";
  EXPECT_EQ(fitted_frames(1.0, 45), (std::vector<int>{0, 20, 40})) << "1 Hz: every twentieth";
}

TEST(PathSchedule, TimerFitsOnlyWhileNoFrameComes) {
  PathSchedule sched(0.1);
  sched.fitted(0.0, -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(sched.due_on_timer(0.3));
  EXPECT_TRUE(sched.due_on_timer(0.36));  // past period + kFallback
  EXPECT_NEAR(sched.timer_deadline(), 0.35, 1e-12);
  sched.fitted(0.35, 5.0);
  EXPECT_FALSE(sched.due_on_timer(0.5)) << "a frame fit re-arms the timer";
  EXPECT_FALSE(sched.due_after_frame(5.05)) << "the frame after the fitted one is not due at 10 Hz";
  EXPECT_TRUE(sched.due_after_frame(5.1));
  sched.fitted(0.8, -std::numeric_limits<double>::infinity());  // a timer fit without frames
  EXPECT_FALSE(sched.due_after_frame(5.05)) << "keeps the newest frame fitted";
}

}  // namespace
}  // namespace dozer::mapping
