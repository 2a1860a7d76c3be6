#include "dozer/mapping/volumes.hpp"

#include <gtest/gtest.h>

namespace dozer::mapping {
namespace {

constexpr double kRes = 0.2;

Cell& cell_at(ElevationMap& map, const CellIndex& c) {
  return map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
}

// Level ground at z = 0 observed well (variance 1e-4 m², 10 points) over x in [−12, 30) m,
// y in [−6, 6) m: the map before a pass.
void observe_level_ground(ElevationMap& map) {
  map.set_time_origin(0.0);
  for (int iy = -30; iy < 30; ++iy) {
    for (int ix = -60; ix < 150; ++ix) {
      Cell& c = cell_at(map, {ix, iy});
      c.z = 0.0F;
      c.variance = 1e-4F;
      c.count = 10;
    }
  }
}

// V moving along I x at speed v [m/s]; the edge 3 m ahead of V at height z_edge.
VehicleSample state(double x_V, double t, double z_edge = 0.5) {
  VehicleSample s;
  s.t = t;
  s.p_IV_I = Eigen::Vector3d(x_V, 0.0, 1.0);
  s.p_IE_I = Eigen::Vector3d(x_V + 3.0, 0.0, z_edge);
  return s;
}

// The machine driven along I x at 50 Hz: each step() travels v · 0.02 m [m/s], gives the survey
// the state and runs its update every 25th step (2 Hz); returns what on_state() closed.
struct Drive {
  VolumeSurvey& survey;
  ElevationMap& map;
  AsBuiltLayer& layer;
  double t = 0.0;  // [s]
  double x = 0.0;  // [m] V along I x
  auto step(double v) {
    x += v * 0.02;
    t += 0.02;
    auto closed = survey.on_state(map, layer, state(x, t));
    if (static_cast<long>(t / 0.02) % 25 == 0) survey.update(map, layer);
    return closed;
  }
};

TEST(PassDetector, APassStartsAtTheFirstForwardMotionAndAgainAfterBackingUp) {
  VolumeParams p;
  PassDetector d(p);
  int starts = 0;
  double x = 0.0, t = 0.0;
  auto drive = [&](double v, double seconds) {
    for (double k = 0; k < seconds / 0.02; ++k) {
      x += v * 0.02;
      t += 0.02;
      VehicleSample s = state(x, t);
      if (d.on_state(s) == PassDetector::Event::kPassStart) ++starts;
    }
  };
  drive(0.0, 1.0);
  EXPECT_EQ(starts, 0);
  drive(0.45, 5.0);
  EXPECT_EQ(starts, 1);
  drive(0.0, 1.0);
  drive(0.45, 5.0);  // stopping and going on is the same pass
  EXPECT_EQ(starts, 1);
  drive(-0.8, 5.0);
  EXPECT_EQ(starts, 1);
  drive(0.45, 2.0);
  EXPECT_EQ(starts, 2);
}

TEST(VolumeSurvey, ACutAndAHeapAheadOfTheStopAreMeasuredFromTheMapBeforeAndAfter) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  observe_level_ground(map);
  AsBuiltParams ap;
  ap.blade = false;  // the lidar map only
  AsBuiltLayer layer(kRes, ap);
  VolumeParams vp;
  vp.swell = 1.25;
  VolumeSurvey survey(kRes, vp);
  double t = 0.0;
  double x = 0.0;
  auto step = [&](double v) {
    x += v * 0.02;
    t += 0.02;
    const VehicleSample s = state(x, t);
    auto closed = survey.on_state(map, layer, s);
    if (static_cast<long>(t / 0.02) % 25 == 0) survey.update(map, layer);
    return closed;
  };
  for (int k = 0; k < 50; ++k) step(0.0);
  // Drive 10 m; the ground behind the edge lowered by 10 cm over the blade's 3.2 m as it goes
  // (cells x ∈ [3, 13) m, |y| < 1.6 m), and a heap of 0.3 m left ahead of where it stops.
  for (int k = 0; k < 1112; ++k) {  // 10.008 m
    step(0.45);
    const double xe = x + 3.0;
    for (int ix = 15; ix * kRes + kRes <= xe && ix < 65; ++ix)
      for (int iy = -8; iy < 8; ++iy) cell_at(map, {ix, iy}).z = -0.1F;
  }
  EXPECT_TRUE(survey.in_pass());
  for (int ix = 66; ix < 71; ++ix)
    for (int iy = -8; iy < 8; ++iy) cell_at(map, {ix, iy}).z = 0.3F;  // the pile left at the end
  for (int k = 0; k < 500; ++k) step(-0.8);
  std::optional<PassVolume> v;
  for (int k = 0; k < 100 && !v; ++k) v = step(0.45);
  ASSERT_TRUE(v.has_value());
  // Cut: 50 × 16 cells of 0.04 m² by 0.1 m = 3.2 m³; placed: 5 × 16 × 0.04 × 0.3 = 0.96 m³,
  // all of it ahead of where the edge stopped (carried), 0.768 bank m³ at swell 1.25.
  EXPECT_NEAR(v->cut_bank_m3, 3.2, 1e-4);
  EXPECT_NEAR(v->placed_loose_m3, 0.96, 1e-4);
  EXPECT_NEAR(v->carried_loose_m3, 0.96, 1e-4);
  EXPECT_NEAR(v->placed_bank_m3, 0.768, 1e-4);
  // The estimate completes the heap's far side from its last raised cell (ix 70, 0.3 m) at the
  // angle of repose: ix 71 at 0.3 − tan(0.65)·0.2 = 0.14796 m, ix 72 below min_change.
  EXPECT_NEAR(v->placed_est_loose_m3, 0.96 + 16 * 0.04 * 0.147959, 1e-4);
  EXPECT_NEAR(v->carried_est_loose_m3, v->placed_est_loose_m3, 1e-9);
  EXPECT_EQ(v->pass, 0);
  EXPECT_TRUE(survey.in_pass());  // the next pass has begun
}

// The pile left at the pass's end is a wedge: its face against the blade, its far side sloping
// away from the machine at the angle of repose, out of the lidar's sight behind the crest. The
// map has only the crest's cells; the estimate completes the slope from them and the measured
// figures stay what the map shows.
TEST(VolumeSurvey, TheHeapsHiddenSideIsCompletedFromItsVisibleCrestAtTheAngleOfRepose) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  observe_level_ground(map);
  AsBuiltParams ap;
  ap.blade = false;
  AsBuiltLayer layer(kRes, ap);
  VolumeParams vp;
  vp.repose_angle = 0.65;  // tan = 0.760204
  VolumeSurvey survey(kRes, vp);
  Drive drive{survey, map, layer};
  for (int k = 0; k < 50; ++k) drive.step(0.0);
  for (int k = 0; k < 1112; ++k) drive.step(0.45);  // the edge stops at x = 13.008 m
  // The crest: cells ix 65 (centre 13.1 m) at 0.6 m in the strips iy ∈ [−8, 6]; strip 7 shows no
  // heap. A hidden cell seen higher than the slope keeps what was seen (ix 67, iy 0: 0.5 m).
  for (int iy = -8; iy < 7; ++iy) cell_at(map, {65, iy}).z = 0.6F;
  cell_at(map, {67, 0}).z = 0.5F;
  for (int k = 0; k < 500; ++k) drive.step(-0.8);
  std::optional<PassVolume> v;
  for (int k = 0; k < 100 && !v; ++k) v = drive.step(0.45);
  ASSERT_TRUE(v.has_value());
  // Measured: 15 × 0.6 m + 0.5 m over 0.04 m².
  EXPECT_NEAR(v->placed_loose_m3, (15 * 0.6 + 0.5) * 0.04, 1e-4);
  EXPECT_NEAR(v->carried_loose_m3, v->placed_loose_m3, 1e-9);
  // Completed: per strip 0.6 + 0.447959 + 0.295918 + 0.143878 m (ix 65..68; ix 69 below 0), in
  // strip 0 ix 67 at its seen 0.5 m and ix 68..70 sloping from it (0.347959, 0.195918,
  // 0.043878 m).
  const double strip = 0.6 + 0.447959 + 0.295918 + 0.143878;
  const double strip0 = 0.6 + 0.447959 + 0.5 + 0.347959 + 0.195918 + 0.043878;
  EXPECT_NEAR(v->carried_est_loose_m3, (14 * strip + strip0) * 0.04, 1e-4);
  EXPECT_NEAR(v->placed_est_loose_m3, v->carried_est_loose_m3, 1e-9);
  EXPECT_NEAR(v->cut_bank_m3, 0.0, 1e-9);
}

// Airborne dust the lidar hit where it saw nothing else leaves single cells far above the ground
// in the references; once the edge comes near they stay, and the ground seen afterwards would
// book them as cut. A reference more than `spike` above every height known within two cells is
// dust and counts as unseen; a ridge across the pass (the crest of a pile's face, cells beside
// each other at the same height) is ground and its removal is cut.
double cut_with_dust_and_a_ridge(double spike) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  observe_level_ground(map);
  cell_at(map, {40, 0}).z = 2.0F;  // dust
  cell_at(map, {45, 3}).z = 1.0F;  // dust
  for (int iy = -8; iy < 8; ++iy) cell_at(map, {50, iy}).z = 0.8F;  // a ridge across the lane
  AsBuiltParams ap;
  ap.blade = false;
  AsBuiltLayer layer(kRes, ap);
  VolumeParams vp;
  vp.spike = spike;
  VolumeSurvey survey(kRes, vp);
  Drive drive{survey, map, layer};
  for (int k = 0; k < 50; ++k) drive.step(0.0);
  for (int k = 0; k < 1112; ++k) {  // the edge to x = 13.008 m, past all three
    drive.step(0.45);
    if (drive.x + 3.0 > 12.0) {     // the ground seen behind the edge: dust gone, ridge pushed off
      cell_at(map, {40, 0}).z = 0.0F;
      cell_at(map, {45, 3}).z = 0.0F;
      for (int iy = -8; iy < 8; ++iy) cell_at(map, {50, iy}).z = 0.0F;
    }
  }
  for (int k = 0; k < 500; ++k) drive.step(-0.8);
  std::optional<PassVolume> v;
  for (int k = 0; k < 100 && !v; ++k) v = drive.step(0.45);
  return v ? v->cut_bank_m3 : -1.0;
}

TEST(VolumeSurvey, ASingleCellFarAboveItsNeighboursIsDustAndARidgeIsGround) {
  // The ridge: 16 cells × 0.04 m² × 0.8 m; the two dust cells: nothing.
  EXPECT_NEAR(cut_with_dust_and_a_ridge(0.3), 16 * 0.04 * 0.8, 1e-4);
  // Without the rule (a spike threshold above both) the dust is booked: (2.0 + 1.0) × 0.04 m³.
  EXPECT_NEAR(cut_with_dust_and_a_ridge(3.0), 16 * 0.04 * 0.8 + 3.0 * 0.04, 1e-4);
}

// The completed heap stays the surface for the next pass while the lidar sees nothing new there:
// a second pass along the same lane that stops short of the heap books nothing, and its "before"
// and "after" in the hidden cells are the completed heights, not the old ground the map keeps.
TEST(VolumeSurvey, TheCompletedHeapIsTheNextPassesSurfaceUntilTheLidarSeesItChange) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  observe_level_ground(map);
  AsBuiltParams ap;
  ap.blade = false;
  AsBuiltLayer layer(kRes, ap);
  VolumeParams vp;
  VolumeSurvey survey(kRes, vp);
  survey.record_cells(true);
  Drive drive{survey, map, layer};
  for (int k = 0; k < 50; ++k) drive.step(0.0);
  for (int k = 0; k < 1112; ++k) drive.step(0.45);  // the edge stops at x = 13.008 m
  for (int iy = -8; iy < 7; ++iy) cell_at(map, {65, iy}).z = 0.6F;  // the crest, seen
  for (int k = 0; k < 1100; ++k) drive.step(-0.45);  // back to the start
  std::optional<PassVolume> v0;
  for (int k = 0; k < 100 && !v0; ++k) v0 = drive.step(0.45);
  ASSERT_TRUE(v0.has_value());
  EXPECT_GT(v0->carried_est_loose_m3, v0->carried_loose_m3 + 0.5);
  for (int k = 0; k < 1000; ++k) drive.step(0.45);  // pass 1: the same lane, nothing changes
  for (int k = 0; k < 500; ++k) drive.step(-0.8);
  std::optional<PassVolume> v1;
  for (int k = 0; k < 100 && !v1; ++k) v1 = drive.step(0.45);
  ASSERT_TRUE(v1.has_value());
  EXPECT_NEAR(v1->cut_bank_m3, 0.0, 1e-9);
  EXPECT_NEAR(v1->placed_est_loose_m3, 0.0, 1e-9);
  // In pass 1 the hidden cell behind the crest (ix 66, iy 0) has pass 0's completed height
  // before and after: 0.6 − tan(0.65)·0.2 = 0.447959 m.
  ASSERT_EQ(survey.cell_records().size(), 2U);
  bool found = false;
  for (const auto& r : survey.cell_records()[1]) {
    if (r.c.ix != 66 || r.c.iy != 0) continue;
    found = true;
    EXPECT_NEAR(r.before, 0.447959F, 1e-4F);
    EXPECT_NEAR(r.after, 0.447959F, 1e-4F);
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace dozer::mapping
