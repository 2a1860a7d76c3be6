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
  CellIndex index;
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
      out.push_back({static_cast<double>(c.z) - truth(p.x(), p.y()), c.count, ci});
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
  EXPECT_GT(n, 300U) << "at least 12 m² of the 3.2 m × 9.5 m strip";
  EXPECT_LE(r, 0.03);
  EXPECT_GE(frames, 190);
}

TEST(SimMapping, BladeMastAndArmPointsNeverEnterTheMapAndDustIsRejected) {
  test::SimRig rig(4);
  const MappingParams params = test::shipped_params();
  // The PCL path leaves its per-point verdicts in the cloud: a point it rejects never reaches
  // the fusion (the fast path decides the same, PclCloudFilter test).
  MappingPipeline map(params, FilterBackend::kPcl);
  map.start(0.0);
  CloudBuffer cloud;
  std::uint64_t machine = 0, machine_kept = 0, dust = 0;
  int frames = 0;
  while (rig.plant.state().t < 4.0) {
    if (!rig.step([&](const sim::PlantState& s) { map.add_state(test::sample_of(s)); })) continue;
    test::to_buffer(rig.frame, cloud);
    map.integrate(cloud);
    if (cloud.prefilter.empty()) continue;  // the first frame starts before the first state
    ++frames;
    for (std::size_t i = 0; i < rig.frame.points.size(); ++i) {
      const LidarLabel l = rig.frame.points[i].label;
      dust += l == LidarLabel::kDust;
      if (l != LidarLabel::kBlade && l != LidarLabel::kMast && l != LidarLabel::kPushArm) continue;
      ++machine;
      machine_kept += cloud.prefilter[i] != Prefilter::kSelf && cloud.prefilter[i] != Prefilter::kRange;
    }
  }
  ASSERT_GT(frames, 70);
  EXPECT_GT(machine, static_cast<std::uint64_t>(frames) * 20U);
  EXPECT_EQ(machine_kept, 0U);
  // Dust returns float 0.3–2.5 m above the edge: one fused would lift its cell by decimetres.
  // Every cell ahead of the pile stays within 10 cm of the true surface.
  EXPECT_GT(dust, 50U) << "the lidar model's dust rate is 100/s";
  const sim::PlantState& s = rig.plant.state();
  const auto cells = cells_ahead(map.map(), s, s.pile_length + 0.5, 15.0, 3.0, [&](double x, double y) {
    return rig.plant.terrain().surface_height(x, y);
  });
  // Every cell, also one seen once: a dust return beside the blade's end, whose scan neighbours
  // are blade returns, has no neighbour to vouch for it (the self-filtered ones do not:
  // Integrator.SelfFilteredNeighboursDoNotVouchForADustReturn); until 2026-12-24 one such
  // return, 1.13 m up, was the only return of a cell here.
  double worst = 0.0;
  for (const auto& c : cells) worst = std::max(worst, std::abs(c.error));
  EXPECT_GT(cells.size(), 500U);
  EXPECT_LT(worst, 0.10);
  std::printf("%d frames: %llu machine points (none kept), %llu dust returns, %llu outliers; worst cell error %.3f m over %zu cells\n",
              frames, static_cast<unsigned long long>(machine), static_cast<unsigned long long>(dust),
              static_cast<unsigned long long>(map.counters().points.outlier), worst, cells.size());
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
  // Lower a patch 2–9 m ahead of the blade, 3.2 m wide, by 10 cm.
  sim::Terrain& terrain = rig.plant.terrain_mut();
  const Eigen::Vector2d e = s.p_IE_I.head<2>();
  const double swell = rig.file.scenario.soil.swell;
  auto in_patch = [&](double x, double y) { return x >= e.x() + 2.0 && x <= e.x() + 9.0 && std::abs(y - e.y()) <= 1.6; };
  for (int iy = 0; iy < terrain.ny(); ++iy) {
    for (int ix = 0; ix < terrain.nx(); ++ix) {
      const sim::NodeIndex n{ix, iy};
      const Eigen::Vector2d p = terrain.position(n);
      if (in_patch(p.x(), p.y())) terrain.cut_to(n, terrain.surface_at(n) - 0.10, swell);
    }
  }
  const double cell = params.grid.resolution;
  auto patch = [&] {
    return cells_ahead(map.map(), s, 2.0 + cell, 9.0 - cell, 1.6 - cell,
                       [&](double x, double y) { return rig.plant.terrain().surface_height(x, y); });
  };
  const auto before = patch();
  ASSERT_GT(before.size(), 60U);
  std::size_t stale = 0;
  for (const auto& c : before) stale += c.error > 0.08;
  EXPECT_GT(stale, before.size() * 9 / 10) << "right after the cut the map still shows the old surface";
  for (int i = 0; i < 39; ++i) frame();  // 1.95 s of renewed observation
  // Cells observed again at least 10 times (5 Hz) in those 1.95 s.
  std::vector<double> abs_err;
  for (const auto& c : patch()) {
    const auto old = std::find_if(before.begin(), before.end(), [&](const CellError& b) { return b.index == c.index; });
    if (old != before.end() && c.count >= old->count + 10) abs_err.push_back(std::abs(c.error));
  }
  std::sort(abs_err.begin(), abs_err.end());
  ASSERT_GT(abs_err.size(), 40U);
  std::printf("lowered patch: %zu of %zu cells re-observed >= 10 times, |error| median %.4f m, max %.4f m after 1.95 s\n",
              abs_err.size(), before.size(), abs_err[abs_err.size() / 2], abs_err.back());
  EXPECT_LE(abs_err.back(), 0.02);
}

}  // namespace
}  // namespace dozer::mapping
