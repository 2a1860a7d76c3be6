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

}  // namespace
}  // namespace dozer::mapping
