// MappingPipeline: messages out, restart from the store, config of the service.
#include "dozer/mapping/pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include <unistd.h>

#include "dozer/maptile/msg.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"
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
    z_probe = static_cast<double>(c->z);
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

// A cloud must be in the configured lidar frame: one in another frame (a driver's default such
// as "velodyne") would be placed with the wrong mount, so it is refused and counted; the same
// cloud in the lidar frame is integrated.
// The 128-beam spinning lidar's PointCloud2 (all 131 072 points, no-return beams as NaN), read
// in place by both backends: the same decisions and bit-equal cells, and the frames' 0.1 s span
// learnt for covers().
TEST(MappingPipeline, SpinningLidarCloudsThroughBothBackendsInPlace) {
  MappingParams params = test::shipped_params();
  params.obstacle.clear_cell = 0.4;
  sim::sensors::LidarParams lp;
  lp.pattern = sim::sensors::spinning_pattern();
  test::SimRig rig(2, "config/scenarios/gentle.yaml", lp);
  MappingPipeline fast(params, FilterBackend::kFast);
  MappingPipeline pcl(params, FilterBackend::kPcl);
  EXPECT_EQ(fast.frame_span_max(), MappingPipeline::kFrameSpan);
  sensor_msgs::msg::PointCloud2 msg;
  int frames = 0;
  double newest = 0.0, last_stamp = 0.0;
  while (frames < 3) {
    const bool done = rig.step([&](const sim::PlantState& s) {
      fast.add_state(test::sample_of(s));
      pcl.add_state(test::sample_of(s));
      newest = s.t;
    });
    if (!done) continue;
    ++frames;
    last_stamp = rig.frame.t0;
    sim::sensors::pack_point_cloud(rig.frame, static_cast<std::int64_t>(std::llround(rig.frame.t0 * 1e9)),
                                   {.frame_id = "s", .keep_no_return = true}, msg);
    ASSERT_EQ(msg.width(), 131072U);
    ASSERT_EQ(fast.integrate(msg), "");
    ASSERT_EQ(pcl.integrate(msg), "");
  }
  const PointCounters& a = fast.counters().points;
  const PointCounters& b = pcl.counters().points;
  EXPECT_EQ(a.in, 3U * 131072U);
  // About 16 000 fused a frame: gentle's terrain is 12 m wide, the range gate 30 m (measured 47 423).
  EXPECT_GT(a.fused, 3U * 12000U);
  EXPECT_EQ(a.fused, b.fused);
  EXPECT_EQ(a.not_finite, b.not_finite);
  EXPECT_EQ(a.range, b.range);
  EXPECT_EQ(a.self, b.self);
  EXPECT_EQ(a.outlier, b.outlier);
  EXPECT_GT(a.self, 0U);  // the blade and masts are in view
  std::size_t cells = 0;
  fast.map().for_each_tile([&](const Tile& t) {
    const Tile* u = pcl.map().find_tile(t.key);
    ASSERT_NE(u, nullptr);
    for (std::size_t i = 0; i < kCellsPerTile; ++i) {
      if (!t.cells[i].observed()) continue;
      ++cells;
      ASSERT_EQ(t.cells[i].z, u->cells[i].z);
      ASSERT_EQ(t.cells[i].count, u->cells[i].count);
    }
  });
  EXPECT_GT(cells, 3000U);  // measured 4573
  // The frames span 0.1 s (the last column fires at 1023/1024 of it).
  EXPECT_NEAR(fast.frame_span_max(), 0.1 * 1023.0 / 1024.0, 1e-6);
  EXPECT_TRUE(fast.covers(newest - 0.1));
  EXPECT_FALSE(fast.covers(newest - 0.09));
  EXPECT_GT(last_stamp, 0.0);
}

TEST(MappingPipeline, ACloudInAnotherFrameIsRefusedAndCounted) {
  const MappingParams params = test::shipped_params();
  test::SimRig rig(2);
  MappingPipeline p(params, FilterBackend::kFast);
  p.set_lidar_frame("s");
  sensor_msgs::msg::PointCloud2 msg;
  int frames = 0;
  while (frames < 4 && rig.plant.state().t < 5.0) {
    if (!rig.step([&](const sim::PlantState& s) { p.add_state(test::sample_of(s)); })) continue;
    ++frames;
    const auto stamp_ns = static_cast<std::int64_t>(std::llround(rig.frame.t0 * 1e9));
    sim::sensors::pack_point_cloud(rig.frame, stamp_ns, {.frame_id = "velodyne"}, msg);
    const std::string why = p.integrate(msg);
    EXPECT_NE(why.find("frame_id 'velodyne' is not the lidar frame 's'"), std::string::npos) << why;
    sim::sensors::pack_point_cloud(rig.frame, stamp_ns, {.frame_id = "s"}, msg);
    EXPECT_EQ(p.integrate(msg), "");
  }
  ASSERT_EQ(frames, 4);
  EXPECT_EQ(p.counters().frames_refused_frame_id, 4U);
  EXPECT_EQ(p.counters().frames_refused, 4U);
  EXPECT_EQ(p.counters().frames, 4U);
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

// A VehicleState as dozer-control publishes it: LOC_OK, a small covariance, plant state `s`.
dozer_msgs::msg::VehicleState genuine(const sim::PlantState& s) {
  dozer_msgs::msg::VehicleState m;
  const double sec = std::floor(s.t);
  m.header().stamp().sec(static_cast<std::int32_t>(sec));
  m.header().stamp().nanosec(static_cast<std::uint32_t>(std::llround((s.t - sec) * 1e9)));
  m.pose_IV().position().x(s.p_IV_I.x());
  m.pose_IV().position().y(s.p_IV_I.y());
  m.pose_IV().position().z(s.p_IV_I.z());
  m.pose_IV().orientation().x(s.q_IV.x());
  m.pose_IV().orientation().y(s.q_IV.y());
  m.pose_IV().orientation().z(s.q_IV.z());
  m.pose_IV().orientation().w(s.q_IV.w());
  m.pose_IE().position().x(s.p_IE_I.x());
  m.pose_IE().position().y(s.p_IE_I.y());
  m.pose_IE().position().z(s.p_IE_I.z());
  m.pose_IE().orientation().x(s.q_IE.x());
  m.pose_IE().orientation().y(s.q_IE.y());
  m.pose_IE().orientation().z(s.q_IE.z());
  m.pose_IE().orientation().w(s.q_IE.w());
  const double diag[6] = {1e-4, 1e-4, 4e-4, 1e-5, 1e-5, 1e-4};
  for (std::size_t i = 0; i < 6; ++i) m.pose_covariance()[7 * i] = diag[i];
  m.localization_status(dozer_msgs::msg::VehicleState_Constants::LOC_OK);
  return m;
}

TEST(PoseGate, EachKindOfUntrustworthyStateIsRefusedWithItsReason) {
  sim::PlantState ps;
  ps.t = 100.0;
  ps.p_IV_I = {10.0, 5.0, 1.0};
  ps.p_IE_I = {14.0, 5.0, 0.2};
  const PoseParams p;  // the defaults of config/mapping.yaml
  const double now = 100.0;
  const auto ok = genuine(ps);
  EXPECT_EQ(gate_pose(ok, p, now), PoseVerdict::kOk);
  namespace C = dozer_msgs::msg::VehicleState_Constants;
  for (const std::uint8_t loc : {C::LOC_UNINITIALIZED, C::LOC_CONVERGING, C::LOC_FAILED}) {
    auto m = ok;
    m.localization_status(loc);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kNotLocalized) << int(loc);
  }
  {
    // Dead reckoning (GNSS lost or RTK float): its height is good for seconds, so its states
    // place points by default, within the bounds; a config may refuse them.
    auto m = ok;
    m.localization_status(C::LOC_DEAD_RECKONING);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kOk);
    m.pose_covariance()[0] = 0.6 * 0.6;  // along-track σ after seconds without GNSS
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kOk);
    m.pose_covariance()[14] = 0.06 * 0.06;  // σz beyond max_height_sigma (0.05 m)
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kCovariance);
    PoseParams strict = p;
    strict.dead_reckoning = false;
    m = ok;
    m.localization_status(C::LOC_DEAD_RECKONING);
    EXPECT_EQ(gate_pose(m, strict, now), PoseVerdict::kNotLocalized);
  }
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  {
    auto m = ok;
    m.pose_IV().position().x(kNaN);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kInvalid);
    m = ok;
    m.pose_IV().orientation().w(kInf);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kInvalid);
    m = ok;
    m.pose_IV().orientation().w(0.0);  // (0, 0, 0, 0): no rotation at all
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kInvalid);
    m = ok;
    m.pose_IE().position().z(kNaN);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kInvalid);
    m = ok;
    m.pose_covariance()[3] = kNaN;  // off the diagonal too
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kInvalid);
  }
  {
    auto m = ok;
    m.pose_covariance()[0] = 1e6;  // σx = 1 km
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kCovariance);
    m = ok;
    m.pose_covariance()[35] = 0.06 * 0.06;  // σ yaw 0.06 rad > 0.05
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kCovariance);
    m = ok;
    m.pose_covariance()[14] = -1e-4;
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kCovariance);
    m = ok;
    m.pose_covariance()[0] = 0.99 * 0.99;  // inside the bound (1 m horizontally)
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kOk);
  }
  {
    auto m = ok;
    m.header().stamp().sec(100 + 3600);
    EXPECT_EQ(gate_pose(m, p, now), PoseVerdict::kFuture);
    EXPECT_EQ(gate_pose(m, p, std::numeric_limits<double>::quiet_NaN()), PoseVerdict::kOk) << "no clock: unchecked";
    EXPECT_EQ(gate_pose(ok, p, now - 0.4), PoseVerdict::kOk) << "within max_future";
    EXPECT_EQ(gate_pose(ok, p, now - 0.6), PoseVerdict::kFuture);
  }
}

TEST(PoseGate, ForgedStatesNeverFreezeThePoseHistory) {
  const MappingParams params = test::shipped_params();
  MappingPipeline p(params, FilterBackend::kFast);
  sim::PlantState ps;
  namespace C = dozer_msgs::msg::VehicleState_Constants;
  for (int i = 0; i < 300; ++i) {
    ps.t = 1000.0 + 0.01 * i;
    ps.p_IV_I = {0.01 * i, 0.0, 1.0};
    const double now = ps.t;
    EXPECT_EQ(p.offer_state(genuine(ps), now), PoseVerdict::kOk) << i;
    // Between every genuine state, a forged one of each kind.
    auto fut = genuine(ps);
    fut.header().stamp().sec(fut.header().stamp().sec() + 365 * 86400);
    EXPECT_EQ(p.offer_state(fut, now), PoseVerdict::kFuture);
    auto nan = genuine(ps);
    nan.pose_IV().position().y(std::numeric_limits<double>::quiet_NaN());
    EXPECT_EQ(p.offer_state(nan, now), PoseVerdict::kInvalid);
    auto huge = genuine(ps);
    huge.pose_covariance()[0] = 1e12;
    EXPECT_EQ(p.offer_state(huge, now), PoseVerdict::kCovariance);
    auto lost = genuine(ps);
    lost.localization_status(C::LOC_FAILED);
    lost.pose_IV().position().x(500.0);
    EXPECT_EQ(p.offer_state(lost, now), PoseVerdict::kNotLocalized);
  }
  ASSERT_TRUE(p.history().newest_t());
  EXPECT_NEAR(*p.history().newest_t(), 1002.99, 1e-9);
  const auto s = p.history().at(1002.5);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->p_IV_I.x(), 2.5, 1e-9) << "a forged pose got into the history";
  EXPECT_NEAR(s->p_IV_I.y(), 0.0, 1e-12);
  const auto& n = p.counters().states;
  EXPECT_EQ(n[static_cast<std::size_t>(PoseVerdict::kOk)], 300U);
  EXPECT_EQ(n[static_cast<std::size_t>(PoseVerdict::kFuture)], 300U);
  EXPECT_EQ(n[static_cast<std::size_t>(PoseVerdict::kInvalid)], 300U);
  EXPECT_EQ(n[static_cast<std::size_t>(PoseVerdict::kCovariance)], 300U);
  EXPECT_EQ(n[static_cast<std::size_t>(PoseVerdict::kNotLocalized)], 300U);
  // A genuine state repeated (best-effort duplicates) is out of order, not fatal.
  EXPECT_EQ(p.offer_state(genuine(ps), ps.t), PoseVerdict::kOutOfOrder);
}

TEST(PoseGate, AClockSteppedBackDoesNotFreezeTheHistory) {
  const MappingParams params = test::shipped_params();
  MappingPipeline p(params, FilterBackend::kFast);
  sim::PlantState ps;
  for (int i = 0; i < 100; ++i) {
    ps.t = 1000.0 + 0.01 * i;
    ASSERT_EQ(p.offer_state(genuine(ps), ps.t), PoseVerdict::kOk);
  }
  // Both clocks step back 10 s (an NTP step): the states are genuine, the history's newest
  // (1000.99) now lies 10 s in the future.
  for (int i = 0; i < 10; ++i) {
    ps.t = 991.0 + 0.01 * i;
    EXPECT_EQ(p.offer_state(genuine(ps), ps.t), PoseVerdict::kOk) << i;
  }
  EXPECT_EQ(p.counters().history_resets, 1U);
  EXPECT_NEAR(*p.history().newest_t(), 991.09, 1e-9);
  EXPECT_NEAR(*p.history().oldest_t(), 991.0, 1e-9);
}

TEST(PoseGate, NothingBuiltBeforeLocalizationConvergedIsPersisted) {
  const fs::path dir = fs::temp_directory_path() / ("dozer_pipeline_gate_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const MappingParams params = test::shipped_params();
  test::SimRig rig(2);
  FileTileStore store(dir, params.grid.resolution);
  MappingPipeline p(params, FilterBackend::kFast, &store);
  p.start(0.0);
  namespace C = dozer_msgs::msg::VehicleState_Constants;
  CloudBuffer cloud;
  auto drive_with = [&](double until, std::uint8_t loc) {
    while (rig.plant.state().t < until) {
      const bool frame = rig.step([&](const sim::PlantState& s) {
        auto m = genuine(s);
        m.localization_status(loc);
        p.offer_state(m, s.t);
      });
      if (!frame) continue;
      test::to_buffer(rig.frame, cloud);
      p.integrate(cloud);
    }
  };
  drive_with(3.0, C::LOC_CONVERGING);
  EXPECT_EQ(p.counters().frames, 0U) << "frames fused against a converging localization";
  EXPECT_EQ(p.map().counters().tiles_created, 0U);
  EXPECT_EQ(p.persist(), 0U);
  EXPECT_TRUE(store.keys().empty());
  drive_with(6.0, C::LOC_OK);
  EXPECT_GT(p.counters().frames, 0U);
  EXPECT_GT(p.persist(), 0U);
  EXPECT_FALSE(store.keys().empty());
  fs::remove_all(dir);
}

// A finite pose far off any worksite (a forged or corrupt state: the fuzzer's was 1e32 m) was
// taken, and its frames placed points whose cell index overflowed int (undefined behaviour in
// the integrator's floor). The gate refuses it as invalid: no frame fuses, no tile is made;
// the blade edge is bounded alike. A pose 15 km out is still a worksite's.
TEST(PoseGate, AStateFarOffTheWorksiteIsRefusedAndPlacesNoPoint) {
  const MappingParams params = test::shipped_params();
  EXPECT_DOUBLE_EQ(params.pose.max_position, 20000.0);
  test::SimRig rig(2);
  MappingPipeline p(params, FilterBackend::kFast);
  CloudBuffer cloud;
  std::uint64_t offered = 0;
  while (rig.plant.state().t < 3.0) {
    const bool frame = rig.step([&](const sim::PlantState& s) {
      auto m = genuine(s);
      auto far = m;
      far.pose_IV().position().x(m.pose_IV().position().x() + 2.5e32);
      EXPECT_EQ(p.offer_state(far, s.t), PoseVerdict::kInvalid);
      auto edge = m;
      edge.pose_IE().position().y(-3e4);
      EXPECT_EQ(p.offer_state(edge, s.t), PoseVerdict::kInvalid);
      ++offered;
    });
    if (!frame) continue;
    test::to_buffer(rig.frame, cloud);
    p.integrate(cloud);
  }
  ASSERT_GT(offered, 100U);
  EXPECT_EQ(p.counters().states[static_cast<std::size_t>(PoseVerdict::kInvalid)], 2 * offered);
  EXPECT_EQ(p.counters().frames, 0U);
  EXPECT_EQ(p.map().counters().tiles_created, 0U);
  sim::PlantState ps;
  ps.p_IV_I = {15000.0, -15000.0, 300.0};
  ps.p_IE_I = ps.p_IV_I + Eigen::Vector3d(3.4, 0.0, -1.6);
  EXPECT_EQ(gate_pose(genuine(ps), params.pose, ps.t), PoseVerdict::kOk);
  // A blade 50 m from the machine, or one without a rotation, is no machine's.
  EXPECT_DOUBLE_EQ(params.pose.max_edge_distance, 10.0);
  auto m = genuine(ps);
  m.pose_IE().position().x(ps.p_IV_I.x() + 50.0);
  EXPECT_EQ(gate_pose(m, params.pose, ps.t), PoseVerdict::kInvalid);
  m = genuine(ps);
  m.pose_IE().orientation().w(3.0);
  EXPECT_EQ(gate_pose(m, params.pose, ps.t), PoseVerdict::kInvalid);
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
