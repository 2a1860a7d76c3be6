// Issue 4's map-quality tests with the simulator in-process: the `gentle` scenario's plant
// and terrain, the YVT-35LX lidar model with its ground-truth labels, the shipped mapping
// config, vehicle states = the plant's true pose (the pose error is the EKF's business).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dozer/mapping/pipeline.hpp"
#include "sim_fixture.hpp"

namespace dozer::mapping {
namespace {

using sim::sensors::LidarLabel;

struct CellError {
  double error;  // map − truth [m]
  std::uint32_t count;
};

// Cells of `map` whose centre lies from `x_from` to `x_to` ahead of e along the heading and
// within `half_width` across it, with their error against `truth`.
template <class Truth>
std::vector<CellError> cells_ahead(const ElevationMap& map, const sim::PlantState& s, double x_from, double x_to,
                                   double half_width, Truth&& truth) {
  std::vector<CellError> out;
  const Eigen::Vector3d fwd = s.q_IV * Eigen::Vector3d::UnitX();
  const Eigen::Vector2d u = fwd.head<2>().normalized();
  const Eigen::Vector2d v(-u.y(), u.x());
  const double res = map.resolution();
  map.for_each_tile([&](const Tile& t) {
    for (int i = 0; i < kCellsPerTile; ++i) {
      const Cell& c = t.cells[static_cast<std::size_t>(i)];
      if (!c.observed()) continue;
      const CellIndex ci{first_cell(t.key).ix + (i & kTileMask), first_cell(t.key).iy + (i >> kTileShift)};
      const Position p = center_of(ci, res);
      const Eigen::Vector2d d = p - s.p_IE_I.head<2>();
      const double along = d.dot(u);
      if (along < x_from || along > x_to || std::abs(d.dot(v)) > half_width) continue;
      out.push_back({static_cast<double>(c.z) - truth(p.x(), p.y()), c.count});
    }
  });
  return out;
}

double rmse(const std::vector<CellError>& e, std::uint32_t min_count, std::size_t* n = nullptr) {
  double sum = 0.0;
  std::size_t k = 0;
  for (const auto& c : e) {
    if (c.count < min_count) continue;
    sum += c.error * c.error;
    ++k;
  }
  if (n != nullptr) *n = k;
  return k > 0 ? std::sqrt(sum / static_cast<double>(k)) : 1e9;
}

TEST(SimMapping, GentlePassElevationRmseWithin3cmAheadOfTheBlade) {
  test::SimRig rig(2);
  const MappingParams params = test::shipped_params();
  MappingPipeline map(params, FilterBackend::kFast);
  map.start(0.0);
  CloudBuffer cloud;
  int frames = 0;
  // 1 s parked (start_delay), then 0.45 m/s: 9 s of driving ≈ 3.6 m, the view sweeps the
  // first ~15 m of the pass.
  while (rig.plant.state().t < 10.0) {
    if (!rig.step([&](const sim::PlantState& s) { map.add_state(test::sample_of(s)); })) continue;
    test::to_buffer(rig.frame, cloud);
    map.integrate(cloud);
    ++frames;
  }
  const sim::PlantState& s = rig.plant.state();
  // Ahead of the pile (its length) and its spill margin; the truth is the terrain now.
  const double from = s.pile_length + 0.5;
  const auto e = cells_ahead(map.map(), s, from, 10.0, 1.6, [&](double x, double y) {
    return rig.plant.terrain().surface_height(x, y);
  });
  std::size_t n = 0;
  const double r = rmse(e, 5, &n);
  std::printf("gentle pass: %d frames, %zu cells observed >= 5 times in [%.2f, 10] m ahead, RMSE %.4f m\n", frames,
              n, from, r);
  EXPECT_GT(n, 600U) << "most of a 3.2 m × 9 m strip is observed";
  EXPECT_LE(r, 0.03);
  EXPECT_GE(frames, 190);
}

TEST(SimMapping, BladeMastAndArmPointsNeverEnterTheMapAndDustIsRejected) {
  test::SimRig rig(4);
  const MappingParams params = test::shipped_params();
  // Three maps fed the same states: every frame as it is, the frame without its dust returns,
  // and only the machine's own returns (the rest NaN: a missing neighbour never triggers the
  // outlier test, so each machine point meets the filters on its own).
  MappingPipeline full(params, FilterBackend::kFast);
  MappingPipeline no_dust(params, FilterBackend::kFast);
  MappingPipeline machine_only(params, FilterBackend::kFast);
  for (auto* m : {&full, &no_dust, &machine_only}) m->start(0.0);
  CloudBuffer a, b, c;
  std::uint64_t machine = 0, dust = 0;
  int frames = 0;
  while (rig.plant.state().t < 4.0) {
    if (!rig.step([&](const sim::PlantState& s) {
          for (auto* m : {&full, &no_dust, &machine_only}) m->add_state(test::sample_of(s));
        })) {
      continue;
    }
    test::to_buffer(rig.frame, a);
    b = a;
    c = a;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t i = 0; i < rig.frame.points.size(); ++i) {
      const LidarLabel l = rig.frame.points[i].label;
      const bool is_machine = l == LidarLabel::kBlade || l == LidarLabel::kMast || l == LidarLabel::kPushArm;
      machine += is_machine;
      dust += l == LidarLabel::kDust;
      if (l == LidarLabel::kDust) b.x[i] = b.y[i] = b.z[i] = nan;
      if (!is_machine) c.x[i] = c.y[i] = c.z[i] = nan;
    }
    full.integrate(a);
    no_dust.integrate(b);
    machine_only.integrate(c);
    ++frames;
  }
  ASSERT_GT(frames, 70);
  EXPECT_GT(machine, static_cast<std::uint64_t>(frames) * 20U);
  EXPECT_GT(dust, 50U) << "the lidar model's dust rate is 100/s";
  EXPECT_EQ(machine_only.counters().points.fused, 0U);
  EXPECT_EQ(machine_only.counters().points.self, machine);
  // Dust changed no cell: the map with dust equals the map without it, cell by cell.
  std::size_t differing = 0;
  full.map().for_each_tile([&](const Tile& t) {
    const Tile* u = no_dust.map().find_tile(t.key);
    ASSERT_NE(u, nullptr);
    for (std::size_t i = 0; i < kCellsPerTile; ++i) {
      differing += t.cells[i].count != u->cells[i].count || (t.cells[i].observed() && t.cells[i].z != u->cells[i].z);
    }
  });
  EXPECT_EQ(differing, 0U);
  EXPECT_EQ(full.counters().points.fused, no_dust.counters().points.fused);
  std::printf("%d frames: %llu machine points (all self), %llu dust returns (outlier %llu, obstacle %llu in the full map)\n",
              frames, static_cast<unsigned long long>(machine), static_cast<unsigned long long>(dust),
              static_cast<unsigned long long>(full.counters().points.outlier),
              static_cast<unsigned long long>(full.counters().points.obstacle));
}

TEST(SimMapping, TerrainLoweredBy10cmIsFollowedWithin2cmIn2s) {
  test::SimRig rig(5);
  const MappingParams params = test::shipped_params();
  MappingPipeline map(params, FilterBackend::kFast);
  map.start(0.0);
  // Parked machine (start_delay 1 s): let the plant settle, then frames at a frozen state.
  while (rig.plant.state().t < 0.5) rig.plant.step(0.01);
  sim::PlantState s = rig.plant.state();
  CloudBuffer cloud;
  double t = s.t;
  auto frame = [&] {
    t += 0.05;
    s.t = t;
    for (int k = -5; k <= 5; ++k) {
      sim::PlantState q = s;
      q.t = t + 0.01 * k;
      map.add_state(test::sample_of(q));
    }
    rig.lidar.generate_frame(s, rig.plant.terrain(), t, rig.frame);
    test::to_buffer(rig.frame, cloud);
    map.integrate(cloud);
  };
  for (int i = 0; i < 40; ++i) frame();  // 2 s
  // Lower a patch 3–6 m ahead of the blade, 2.4 m wide, by 10 cm.
  sim::Terrain& terrain = rig.plant.terrain_mut();
  const Eigen::Vector2d e = s.p_IE_I.head<2>();
  const double swell = rig.file.scenario.soil.swell;
  auto in_patch = [&](double x, double y) { return x >= e.x() + 3.0 && x <= e.x() + 6.0 && std::abs(y - e.y()) <= 1.2; };
  for (int iy = 0; iy < terrain.ny(); ++iy) {
    for (int ix = 0; ix < terrain.nx(); ++ix) {
      const sim::NodeIndex n{ix, iy};
      const Eigen::Vector2d p = terrain.position(n);
      if (in_patch(p.x(), p.y())) terrain.cut_to(n, terrain.surface_at(n) - 0.10, swell);
    }
  }
  const double cell = params.grid.resolution;
  auto patch_errors = [&] {
    const auto all = cells_ahead(map.map(), s, 3.0 + cell, 6.0 - cell, 1.2 - cell,
                                 [&](double x, double y) { return rig.plant.terrain().surface_height(x, y); });
    std::vector<double> abs_err;
    for (const auto& c : all) abs_err.push_back(std::abs(c.error));
    std::sort(abs_err.begin(), abs_err.end());
    return abs_err;
  };
  const auto before = patch_errors();
  ASSERT_GT(before.size(), 100U);
  EXPECT_GT(before[before.size() / 2], 0.08) << "right after the cut the map still shows the old surface";
  for (int i = 0; i < 39; ++i) frame();  // 1.95 s of renewed observation
  const auto after = patch_errors();
  const double p95 = after[after.size() * 95 / 100];
  const double median = after[after.size() / 2];
  std::printf("lowered patch: %zu cells, |error| median %.4f m, 95th percentile %.4f m after 1.95 s\n", after.size(),
              median, p95);
  EXPECT_LE(p95, 0.02);
}

}  // namespace
}  // namespace dozer::mapping
