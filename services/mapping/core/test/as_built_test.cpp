#include "dozer/mapping/as_built.hpp"

#include <gtest/gtest.h>

namespace dozer::mapping {
namespace {

constexpr double kRes = 0.2;

ElevationMap flat_map(float z, std::uint32_t count) {
  GridParams g;
  g.resolution = kRes;
  ElevationMap map(g, ForgetParams{});
  map.set_time_origin(100.0);
  for (int iy = -20; iy < 20; ++iy) {
    for (int ix = -20; ix < 60; ++ix) {
      const CellIndex c{ix, iy};
      Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
      cell.z = z;
      cell.variance = 1e-4F;
      cell.t = 0.0F;
      cell.count = count;
    }
  }
  return map;
}

// The edge across I y at x, height z, at absolute time t (map origin 100 s).
VehicleSample edge_at(double x, double z, double t) {
  VehicleSample s;
  s.t = t;
  s.p_IV_I = Eigen::Vector3d(x - 2.5, 0.0, 1.0);
  s.p_IE_I = Eigen::Vector3d(x, 0.0, z);
  return s;
}

TEST(AsBuilt, CellsTheEdgeCutTakeTheMeanEdgeHeightOfTheirCrossing) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  AsBuiltLayer layer(kRes, p);
  // The edge 10 cm below the mapped ground crosses cell ix = 10 ([2.0, 2.2) m) in four states
  // at −0.10, −0.11, −0.09, −0.10 m: its as-built height is their mean, −0.10 m.
  const double zs[] = {-0.10, -0.11, -0.09, -0.10};
  for (int k = 0; k < 4; ++k) layer.on_state(map, edge_at(2.02 + 0.05 * k, zs[k], 110.0 + 0.02 * k));
  EXPECT_NEAR(*layer.height(map, {10, 0}), -0.10F, 1e-6F);
  EXPECT_NEAR(*layer.height(map, {10, 7}), -0.10F, 1e-6F);   // y = 1.5 m: under the edge (±1.6 m)
  EXPECT_FLOAT_EQ(*layer.height(map, {10, 9}), 0.0F);        // y = 1.9 m: beside it, the map's
  EXPECT_FLOAT_EQ(*layer.height(map, {12, 0}), 0.0F);        // not reached yet: the map's
}

TEST(AsBuilt, AnEdgeAboveTheGroundMeasuresNothingAndNewerLidarWinsWhereTheGroundChanged) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltLayer layer(kRes, AsBuiltParams{});
  layer.on_state(map, edge_at(2.05, 0.005, 110.0));  // within blade_margin: not cutting
  EXPECT_EQ(layer.blade_cells(), 0U);
  layer.on_state(map, edge_at(2.05, -0.2, 111.0));
  EXPECT_NEAR(*layer.height(map, {10, 0}), -0.2F, 1e-6F);
  // The lidar sees the cell again later (backing up): within blade_override (5 cm) of the
  // edge's height it is the same ground and the edge's value stands; beyond it, something
  // changed there and the newer measurement wins.
  Cell& cell = map.tile_for_update(tile_of(CellIndex{10, 0}))->cells[static_cast<std::size_t>(offset_in_tile(CellIndex{10, 0}))];
  cell.z = -0.18F;
  cell.t = 20.0F;  // map time 20 s = absolute 120 s
  EXPECT_NEAR(*layer.height(map, {10, 0}), -0.2F, 1e-6F);
  cell.z = 0.1F;  // soil left there since
  EXPECT_NEAR(*layer.height(map, {10, 0}), 0.1F, 1e-6F);
}

TEST(AsBuilt, AFewHitCellFarAboveItsNeighboursIsDust) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltLayer layer(kRes, AsBuiltParams{});
  const CellIndex c{5, 5};
  Cell& cell = map.tile_for_update(tile_of(c))->cells[static_cast<std::size_t>(offset_in_tile(c))];
  cell.z = 0.8F;
  cell.count = 1;
  EXPECT_TRUE(layer.is_dust(map, c));
  EXPECT_FALSE(layer.height(map, c).has_value());
  // Observed often, it is ground (a real heap), and a small rise is not dust either.
  cell.count = 10;
  EXPECT_FALSE(layer.is_dust(map, c));
  cell.count = 1;
  cell.z = 0.05F;
  EXPECT_FALSE(layer.is_dust(map, c));
}

TEST(AsBuilt, ACellABladeEndCrossesIsCutOnlyOverItsShareUnderTheEdge) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.0;  // ends at y = ±1.5 m, mid-cell (cells of 0.2 m from y = 0)
  AsBuiltLayer layer(kRes, p);
  for (int k = 0; k < 4; ++k) layer.on_state(map, edge_at(2.02 + 0.05 * k, -0.1, 110.0 + 0.02 * k));
  EXPECT_NEAR(*layer.height(map, {10, 6}), -0.1F, 1e-6F);  // y in [1.2, 1.4): under the edge
  // y in [1.4, 1.6): the edge ends in its middle, so half of it is cut 10 cm and the rest (where
  // a windrow grows while the edge passes) keeps the map's 0: mean ground −5 cm.
  EXPECT_NEAR(*layer.height(map, {10, 7}), -0.05F, 1e-6F);
  EXPECT_NEAR(*layer.height(map, {10, -8}), -0.05F, 1e-6F);  // y in [-1.6, -1.4)
  EXPECT_FLOAT_EQ(*layer.height(map, {10, 8}), 0.0F);         // y in [1.6, 1.8): beside the edge
}

// Obstacle-layer points: above-ground points at (x, y, z) [m].
std::vector<ObstaclePoint> points_at(std::initializer_list<Eigen::Vector3f> ps) {
  std::vector<ObstaclePoint> v;
  for (const auto& q : ps) v.push_back(ObstaclePoint{q, true});
  return v;
}

TEST(AsBuilt, TheHeapAheadOfALoweredBladeIsSoilAndAnObstacleBesideItIsNot) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  AsBuiltLayer layer(kRes, p);
  // The edge at x = 2 m on the ground (blade down): the pile 0.5–1.2 m ahead, 1 m high (two
  // points in cell (13, 0) at 0.9 and 1.1 m: mean 1.0). A person 3 m to the side of the blade
  // (y = 4.5 m) and one 4 m ahead (x = 6 m, beyond heap_reach) are not the heap's.
  // Two frames (soil is seen again: heap_confirm).
  const auto frame = points_at({{2.65F, 0.05F, 0.9F}, {2.7F, 0.1F, 1.1F}, {2.0F, 4.5F, 1.5F}, {6.1F, 0.1F, 1.7F}});
  layer.on_points(map, frame, edge_at(2.0, 0.0, 110.0));
  layer.on_points(map, frame, edge_at(2.0, 0.0, 110.05));
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.0F, 1e-6F);
  EXPECT_FLOAT_EQ(*layer.height(map, {10, 22}), 0.0F);
  EXPECT_FLOAT_EQ(*layer.height(map, {30, 0}), 0.0F);
  // Left at the pass's end, the blade lifted and backing up: the heap's cells keep taking its
  // points, new cells ahead are not marked. (0.9 m is just beyond heap_confirm of 1.0 m in
  // float: a new surface once seen twice; 0.8 m then is the same surface, and the cell is the
  // mean of its four frames since: 0.85 m, heap_mean_frames.)
  for (const float z : {0.9F, 0.8F}) {
    for (const double t : {115.0, 115.05}) layer.on_points(map, points_at({{2.7F, 0.1F, z}, {0.7F, 0.1F, 1.0F}}), edge_at(0.5, 0.4, t));
  }
  EXPECT_NEAR(*layer.height(map, {13, 0}), 0.85F, 1e-6F);
  EXPECT_FLOAT_EQ(*layer.height(map, {3, 0}), 0.0F) << "ahead of a lifted blade: not the heap";
  // The blade cutting through the heap's cells later: its edge is the newer measurement.
  AsBuiltLayer::Source source{};
  ASSERT_TRUE(layer.height(map, {13, 0}, &source));
  EXPECT_EQ(source, AsBuiltLayer::Source::kHeap);
  ASSERT_TRUE(layer.height(map, {3, 0}, &source));
  EXPECT_EQ(source, AsBuiltLayer::Source::kMap);
  for (int k = 0; k < 4; ++k) layer.on_state(map, edge_at(2.62 + 0.05 * k, -0.05, 120.0 + 0.02 * k));
  EXPECT_NEAR(*layer.height(map, {13, 0}, &source), -0.05F, 1e-6F);
  EXPECT_EQ(source, AsBuiltLayer::Source::kEdge);
}

// heap_min_points: a frame's single above-ground point in a heap cell (a dust return) is not
// soil; two in the same cell are.
TEST(AsBuilt, AHeapCellTakesAFramesPointsOnlyFromHeapMinPointsOn) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  p.heap_min_points = 2;
  p.heap_confirm = 0.0;  // every frame counts: heap_min_points alone
  AsBuiltLayer layer(kRes, p);
  const VehicleSample s = edge_at(2.0, 0.0, 110.0);
  layer.on_points(map, points_at({{2.65F, 0.05F, 2.0F}}), s);
  EXPECT_FLOAT_EQ(*layer.height(map, {13, 0}), 0.0F) << "one point: dust";
  layer.on_points(map, points_at({{2.65F, 0.05F, 0.9F}, {2.7F, 0.1F, 1.1F}}), edge_at(2.0, 0.0, 110.1));
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.0F, 1e-6F);
}

// heap_confirm: the airborne dust in front of the blade returns single points at random heights
// (in design_pad_gentle seed 1 they left heap cells 2.2–2.6 m above ground 0.08 m, and the lee
// side completed from them booked 2.8 m³ of placed soil where the truth has none). A frame's
// height is taken only when the same surface is seen again.
TEST(AsBuilt, AHeapCellTakesAHeightOnlyWhenASecondFrameConfirmsIt) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  p.heap_mean_frames = 1;  // the newest confirmed frame (the mean: the next test)
  AsBuiltLayer layer(kRes, p);
  const auto at = [&](float z, double t) { layer.on_points(map, points_at({{2.65F, 0.05F, z}}), edge_at(2.0, 0.0, t)); };
  // A dust point alone in a cell the pile never reached: the map's ground stays.
  at(2.4F, 110.0);
  EXPECT_FLOAT_EQ(*layer.height(map, {13, 0}), 0.0F) << "one frame's point: not yet soil";
  // Another dust point 1 m away in height in the next frame: still not confirmed.
  at(1.4F, 110.05);
  EXPECT_FLOAT_EQ(*layer.height(map, {13, 0}), 0.0F);
  // The pile's crest, seen in two frames within heap_confirm of each other: soil.
  at(0.95F, 110.1);
  at(1.0F, 110.15);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.0F, 1e-6F);
  // A dust point over the crest does not replace it; the crest seen again still updates it.
  at(2.2F, 110.2);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.0F, 1e-6F);
  at(1.05F, 110.25);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.05F, 1e-6F);
  // A new surface (more soil pushed on) is taken once seen twice, but not from a frame older
  // than heap_confirm_time.
  at(1.3F, 111.0);
  at(1.32F, 111.0 + p.heap_confirm_time + 0.05);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.05F, 1e-6F) << "the first of the two is too old";
  at(1.31F, 111.0 + p.heap_confirm_time + 0.1);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.31F, 1e-6F);
}

// heap_mean_frames: on a pile's face the frames' footprints slide across a cell as the machine
// backs away, from its high side to its low side (multipass: a cell whose true mean is 0.855 m
// was hit by 10 frames from 0.90 down to 0.74 m). The newest frame reads the cell's low edge;
// the mean of the confirmed frames reads its middle, and a new surface restarts it.
TEST(AsBuilt, AHeapCellOnAFaceIsTheMeanOfItsConfirmedFrames) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  AsBuiltLayer layer(kRes, p);
  const auto at = [&](float z, double t) { layer.on_points(map, points_at({{2.65F, 0.05F, z}}), edge_at(2.0, 0.0, t)); };
  double t = 110.0;
  double sum = 0.0;
  for (int k = 0; k < 10; ++k, t += 0.05) {
    const float z = 0.90F - 0.016F * static_cast<float>(k);
    at(z, t);
    sum += static_cast<double>(z);
  }
  EXPECT_NEAR(*layer.height(map, {13, 0}), sum / 10.0, 1e-5) << "the ten frames' mean, not the last 0.756";
  AsBuiltParams newest = p;
  newest.heap_mean_frames = 1;
  AsBuiltLayer last(kRes, newest);
  t = 110.0;
  for (int k = 0; k < 10; ++k, t += 0.05) {
    last.on_points(map, points_at({{2.65F, 0.05F, 0.90F - 0.016F * static_cast<float>(k)}}), edge_at(2.0, 0.0, t));
  }
  EXPECT_NEAR(*last.height(map, {13, 0}), 0.756, 1e-5) << "heap_mean_frames 1: the newest frame";
  // More soil pushed on (0.3 m higher, seen twice): the mean restarts from the new surface.
  at(1.2F, t);
  at(1.22F, t + 0.05);
  EXPECT_NEAR(*layer.height(map, {13, 0}), 1.21, 1e-5);
}

// heap_over: the blade heaps soil no higher than its top. Repeated points above it (the dust box's
// top, where grazing beams return at one height frame after frame while the machine stands: in
// design_pad_gentle seed 1, cells at 2.8–3.0 m over ground at 0 confirmed each other) are not its
// soil; a heap of the blade's height is.
TEST(AsBuilt, AHeapPointAboveTheBladesTopIsNotSoil) {
  ElevationMap map = flat_map(0.0F, 20);
  AsBuiltParams p;
  p.blade_width = 3.2;
  p.blade_height = 1.1;
  p.heap_over = 0.3;
  AsBuiltLayer layer(kRes, p);
  for (const double t : {110.0, 110.05, 110.1}) {
    layer.on_points(map, points_at({{2.65F, 0.05F, 2.9F}, {2.65F, 0.45F, 1.35F}}), edge_at(2.0, 0.0, t));
  }
  EXPECT_FLOAT_EQ(*layer.height(map, {13, 0}), 0.0F) << "2.9 m: over the 1.1 m blade's top + 0.3 m";
  EXPECT_NEAR(*layer.height(map, {13, 2}), 1.35F, 1e-6F) << "1.35 m: within it";
  // The cap follows the blade: marked again with the edge 0.5 m higher (pushing onto a heap), the
  // cell takes heights up to 1.9 m.
  for (const double t : {111.0, 111.05}) {
    layer.on_points(map, points_at({{2.65F, 0.05F, 1.8F}}), edge_at(2.0, 0.5, t));
  }
  EXPECT_FLOAT_EQ(*layer.height(map, {13, 0}), 0.0F) << "the blade is not down there (0.5 m over the ground)";
  ElevationMap raised = flat_map(0.45F, 20);
  for (const double t : {112.0, 112.05}) {
    layer.on_points(raised, points_at({{2.65F, 0.05F, 1.8F}}), edge_at(2.0, 0.5, t));
  }
  EXPECT_NEAR(*layer.height(raised, {13, 0}), 1.8F, 1e-6F);
}

}  // namespace
}  // namespace dozer::mapping
