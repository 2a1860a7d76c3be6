// The PCL intake path (PclCloudFilter) against the core's inline filters (the fast path).
#include "dozer/mapping/pcl_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dozer/mapping/pipeline.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"
#include "sim_fixture.hpp"

namespace dozer::mapping {
namespace {

// Mount: lidar 1 m ahead of V, not rotated, so p_V = p_s + (1, 0, 0).
Eigen::Isometry3d mount() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(1.0, 0.0, 0.0);
  return X;
}

TEST(PclCloudFilter, EachPointGetsTheFirstFilterThatRejectsIt) {
  FilterParams f;
  f.range_min = 0.5;
  f.range_max = 30.0;
  f.boxes_V.push_back(Box{Eigen::Vector3d(-2, -1, -1), Eigen::Vector3d(1.2, 1, 1)});  // body: p_s.x < 0.2
  f.boxes_E.push_back(Box{Eigen::Vector3d(-0.5, -2, -0.5), Eigen::Vector3d(0.5, 2, 2)});
  PclCloudFilter pcl(f, mount());
  // Blade edge e 4 m ahead of V: p_e = p_V − (4, 0, 0) = p_s − (3, 0, 0).
  Eigen::Isometry3d X_VE = Eigen::Isometry3d::Identity();
  X_VE.translation() = Eigen::Vector3d(4.0, 0.0, 0.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CloudBuffer c;
  c.stamp = 1.0;
  //          kept    NaN   too near  too far  body   blade (e.x = 0.2)  ground ahead of the blade
  c.x = {10.0F, nan, 0.3F, 31.0F, 0.1F, 3.2F, 5.0F};
  c.y = {0.0F, 0.0F, 0.0F, 0.0F, 0.5F, 1.0F, 0.0F};
  c.z = {-2.0F, 0.0F, 0.0F, 0.0F, 0.6F, 1.0F, -1.5F};
  pcl.filter(X_VE, c);
  using P = Prefilter;
  EXPECT_EQ(c.prefilter, (std::vector<P>{P::kKeep, P::kNotFinite, P::kRange, P::kRange, P::kSelf, P::kSelf, P::kKeep}));
  EXPECT_EQ(pcl.pcl_points(), 7U);
}

// Both paths on the same simulated frames (blade, masts, arms, dust, no-return NaNs) agree on
// every counter and every cell.
TEST(PclCloudFilter, PclAndFastPathsFilterTheSamePointsOfSimulatedFrames) {
  test::SimRig rig(3);
  const MappingParams params = test::shipped_params();
  MappingPipeline pcl(params, FilterBackend::kPcl);
  MappingPipeline fast(params, FilterBackend::kFast);
  pcl.start(0.0);
  fast.start(0.0);
  sensor_msgs::msg::PointCloud2 msg;
  sim::sensors::PackOptions pack;
  pack.keep_no_return = true;
  int frames = 0;
  std::uint64_t machine_points = 0;
  while (frames < 30) {
    const bool got = rig.step([&](const sim::PlantState& s) {
      pcl.add_state(test::sample_of(s));
      fast.add_state(test::sample_of(s));
    });
    if (!got) continue;
    // States up to the frame's end are in the history already (the frame completes at its end).
    sim::sensors::pack_point_cloud(rig.frame, std::llround(rig.frame.t0 * 1e9), pack, msg);
    ASSERT_EQ(pcl.integrate(msg), "");
    ASSERT_EQ(fast.integrate(msg), "");
    if (frames == 0) {  // starts before the first vehicle state: no pose, nothing filtered
      ++frames;
      continue;
    }
    for (const auto& p : rig.frame.points) {
      machine_points += p.label == sim::sensors::LidarLabel::kBlade || p.label == sim::sensors::LidarLabel::kMast ||
                        p.label == sim::sensors::LidarLabel::kPushArm;
    }
    ++frames;
  }
  const PointCounters& a = pcl.counters().points;
  const PointCounters& b = fast.counters().points;
  EXPECT_EQ(a.in, 30U * 2590U);
  EXPECT_EQ(a.in, b.in);
  EXPECT_EQ(a.not_finite, b.not_finite);
  EXPECT_EQ(a.range, b.range);
  EXPECT_EQ(a.self, b.self);
  EXPECT_EQ(a.outlier, b.outlier);
  EXPECT_EQ(a.fused, b.fused);
  EXPECT_GE(a.self + a.range, machine_points) << "every blade/mast/arm point is a self or range point";
  EXPECT_GT(machine_points, 30U * 20U);
  EXPECT_GT(a.fused, 30U * 500U);
  std::size_t cells = 0;
  pcl.map().for_each_tile([&](const Tile& t) {
    const Tile* u = fast.map().find_tile(t.key);
    ASSERT_NE(u, nullptr);
    for (std::size_t i = 0; i < kCellsPerTile; ++i) {
      ASSERT_EQ(t.cells[i].count, u->cells[i].count);
      if (t.cells[i].observed()) {
        ASSERT_EQ(t.cells[i].z, u->cells[i].z);
        ++cells;
      }
    }
  });
  EXPECT_GT(cells, 500U);
}

}  // namespace
}  // namespace dozer::mapping
