// MappingPipeline: messages out, restart from the store, config of the service.
#include "dozer/mapping/pipeline.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include <unistd.h>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"
#include "sim_fixture.hpp"

namespace dozer::mapping {
namespace {

namespace fs = std::filesystem;

// Drives the gentle scenario for `seconds`, feeding `p`.
void drive(test::SimRig& rig, MappingPipeline& p, double until) {
  CloudBuffer cloud;
  while (rig.plant.state().t < until) {
    if (!rig.step([&](const sim::PlantState& s) { p.add_state(test::sample_of(s)); })) continue;
    test::to_buffer(rig.frame, cloud);
    p.integrate(cloud);
  }
}

TEST(MappingPipeline, TilesPathAndRestartFromTheStore) {
  const fs::path dir = fs::temp_directory_path() / ("dozer_pipeline_store_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const MappingParams params = test::shipped_params();
  test::SimRig rig(2);
  std::vector<dozer_msgs::msg::MapTile> tiles;
  std::size_t stored = 0;
  double z_probe = 0.0;
  CellIndex probe{};
  {
    FileTileStore store(dir, params.grid.resolution);
    MappingPipeline p(params, FilterBackend::kFast, &store);
    EXPECT_EQ(p.start(0.0), 0U);
    drive(rig, p, 8.0);
    ASSERT_GT(p.take_tiles(tiles), 0U);
    // Every tile decodes, carries its revision and the stamp of its newest cell.
    for (const auto& m : tiles) {
      maptile::TileLayers l;
      ASSERT_TRUE(maptile::from_msg(m, l));
      EXPECT_GE(m.revision(), 1U);
      EXPECT_LE(m.stamp().sec(), 8);
    }
    EXPECT_EQ(p.take_tiles(tiles), 0U) << "nothing changed since";
    const NominalPath* path = p.fit_path();
    ASSERT_NE(path, nullptr);
    EXPECT_TRUE(path->valid) << path->invalid_reason;
    dozer_msgs::msg::NominalPath msg;
    p.to_msg(*path, msg);
    spline::PiecewiseCubic curve;
    EXPECT_TRUE(spline::from_msg(msg, curve));
    EXPECT_NEAR(msg.newest_lidar_stamp().sec() + 1e-9 * msg.newest_lidar_stamp().nanosec(),
                p.counters().newest_lidar_stamp, 1e-6);
    EXPECT_GT(p.counters().newest_lidar_stamp, 7.8);
    // A cell 5 m ahead of the blade, remembered for after the restart.
    probe = index_of(Position(rig.plant.state().p_IE_I.x() + 5.0, rig.plant.state().p_IE_I.y()), params.grid.resolution);
    const Cell* c = p.map().find_cell(probe);
    ASSERT_TRUE(c != nullptr && c->observed());
    z_probe = c->z;
    stored = p.persist();
    EXPECT_EQ(stored, p.map().resident_tiles());
  }
  // A restarted service: the whole stored map comes back and is offered for publication.
  FileTileStore store(dir, params.grid.resolution);
  MappingPipeline q(params, FilterBackend::kFast, &store);
  EXPECT_EQ(q.start(100.0), stored);
  const Cell* c = q.map().find_cell(probe);
  ASSERT_TRUE(c != nullptr && c->observed());
  EXPECT_NEAR(c->z, z_probe, 0.0005F);
  std::vector<dozer_msgs::msg::MapTile> again;
  EXPECT_EQ(q.take_tiles(again), stored);
  fs::remove_all(dir);
}

TEST(MappingPipeline, VehicleStateMessageBecomesASample) {
  dozer_msgs::msg::VehicleState m;
  m.header().stamp().sec(12);
  m.header().stamp().nanosec(500000000);
  m.pose_IV().position().x(1.0);
  m.pose_IV().position().z(2.0);
  // 90° yaw: (x, y, z, w) = (0, 0, sin 45°, cos 45°).
  m.pose_IV().orientation().z(std::sqrt(0.5));
  m.pose_IV().orientation().w(std::sqrt(0.5));
  m.pose_covariance()[14] = 0.04;  // (2, 2): z variance
  m.pose_IE().position().x(4.0);
  const VehicleSample s = from_msg(m);
  EXPECT_DOUBLE_EQ(s.t, 12.5);
  EXPECT_EQ(s.p_IV_I, Eigen::Vector3d(1.0, 0.0, 2.0));
  EXPECT_NEAR((s.q_IV * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.pose_covariance(2, 2), 0.04);
  EXPECT_DOUBLE_EQ(s.p_IE_I.x(), 4.0);
  EXPECT_NEAR(s.q_IE.angularDistance(s.q_IV), 0.0, 1e-12) << "an unset X_IE attitude takes V's";
}

TEST(MappingServiceConfig, ShippedFileAndStoreFolder) {
  const auto c = config::load_file<ServiceConfig>(test::repo("config/mapping.yaml"));
  EXPECT_EQ(validate(c.mapping), "");
  EXPECT_DOUBLE_EQ(c.mapping.grid.resolution, 0.2);
  // The self filter and the lidar mount are the machine description's (config/machine).
  EXPECT_EQ(c.machine, "config/machine/dh13k.yaml");
  EXPECT_TRUE(c.machine_override.empty());
  EXPECT_TRUE(c.mapping.filter.boxes_V.empty());
  const MappingParams p = test::shipped_params();
  EXPECT_FALSE(p.filter.boxes_V.empty());
  EXPECT_FALSE(p.filter.boxes_E.empty());
  EXPECT_EQ(p.mount.p_VS_V, Eigen::Vector3d(0.8, 0.0, 1.3));
  EXPECT_EQ(c.intake.filter, "pcl");
  EXPECT_EQ(c.store.directory, "");
  EXPECT_EQ(resolve_store_directory(c.store, nullptr), "");
  EXPECT_EQ(resolve_store_directory(c.store, "/var/lib/dozer"), "/var/lib/dozer/map");
  StoreParams off;
  off.directory = "off";
  EXPECT_EQ(resolve_store_directory(off, "/var/lib/dozer"), "");
  StoreParams explicit_dir;
  explicit_dir.directory = "/tmp/m";
  EXPECT_EQ(resolve_store_directory(explicit_dir, "/var/lib/dozer"), "/tmp/m");
  EXPECT_THROW(config::load_string<ServiceConfig>("intake: {filter: octree}", "t.yaml"), config::Error);
}

// The obstacle verdict rides on the path: clear on gentle (nothing stands there), and the
// pipeline reports no change to publish off the period.
TEST(MappingPipeline, PathCarriesTheObstacleVerdict) {
  const MappingParams params = test::shipped_params();
  test::SimRig rig(2);
  MappingPipeline p(params, FilterBackend::kFast);
  drive(rig, p, 6.0);
  const NominalPath* path = p.fit_path();
  ASSERT_NE(path, nullptr);
  dozer_msgs::msg::NominalPath msg;
  p.to_msg(*path, msg);
  EXPECT_FALSE(msg.obstacle());
  EXPECT_EQ(msg.obstacle_s(), 0.0);
  ASSERT_TRUE(p.obstacle_now().has_value());
  EXPECT_FALSE(p.obstacle_now()->ahead);
  EXPECT_FALSE(p.obstacle_changed()) << "the verdict the path carries is the current one";
}

}  // namespace
}  // namespace dozer::mapping
