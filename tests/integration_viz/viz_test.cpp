// dozer-viz as a process on the loopback profile (a DDS domain of this test's own): fed dozer's
// own messages by Fast DDS writers here, it publishes the standard types, read back here with the
// values the messages implied.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer_itest.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "foxglove_msgs/msg/GridPubSubTypes.h"
#include "geometry_msgs/msg/PolygonStampedPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace dozer::itest {
namespace {

using namespace std::chrono_literals;

const std::string kLoopback = source_path("deploy/fastdds/loopback.xml");

template <class R, class M>
bool wait_take(R& reader, M& m, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (reader.take(m)) {
      while (reader.take(m)) {
      }
      return true;
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(DozerViz, PublishesTfPathGridBladeAndDiagnosticsFromDozersTopics) {
  dds::Participant p(dds::testing::loopback_options("viz-test", kLoopback));
  dds::Writer<dozer_msgs::msg::VehicleStatePubSubType> state(p, "rt/dozer/state/vehicle", "vehicle_state");
  dds::Writer<dozer_msgs::msg::NominalPathPubSubType> path(p, "rt/dozer/reference/nominal_path", "nominal_path");
  dds::Writer<dozer_msgs::msg::MapTilePubSubType> tiles(p, "rt/dozer/map/tiles", "map_tiles");
  dds::Reader<tf2_msgs::msg::TFMessagePubSubType> tf(p, "rt/tf", "viz");
  dds::Reader<nav_msgs::msg::PathPubSubType> viz_path(p, "rt/dozer/viz/path", "viz");
  dds::Reader<foxglove_msgs::msg::GridPubSubType> grid(p, "rt/dozer/viz/elevation", "viz");
  dds::Reader<geometry_msgs::msg::PolygonStampedPubSubType> blade(p, "rt/dozer/viz/blade", "viz");
  dds::Reader<diagnostic_msgs::msg::DiagnosticArrayPubSubType> diag(p, "rt/diagnostics", "viz");

  Process viz("dozer-viz",
              {binary("dozer-viz"), "--config", source_path("config/viz.yaml"), "--profile-file", kLoopback,
               "--domain", std::to_string(dds::testing::test_domain())},
              [] {
                SpawnOptions o;
                o.env = minimal_environment();
                o.working_directory = DOZER_SOURCE_DIR;
                return o;
              }());
  ASSERT_TRUE(viz.wait_for_line(std::regex("started"), 10000ms)) << viz.text();

  // A tile under the machine at 1.25 m, a path rising 10 %, the machine at (1, 1) facing east.
  maptile::TileLayers l;
  l.resize(8, 8);
  for (std::size_t i = 0; i < l.cells(); ++i) {
    l.z[i] = 1.25F;
    l.variance[i] = 0.01F;
    l.age[i] = 0.0F;
  }
  dozer_msgs::msg::MapTile t;
  ASSERT_TRUE(maptile::to_msg(l, {0, 0, 0.0, 0.0, 0.2F}, t));
  t.revision(1);
  t.map_epoch(1);
  t.stamp(dds::to_msg(dds::now_ns()));
  dozer_msgs::msg::NominalPath np;
  np.header().stamp(dds::to_msg(dds::now_ns()));
  np.header().frame_id("I");
  np.valid(true);
  np.start().x(4.0);
  np.start().y(1.0);
  dozer_msgs::msg::PathSegment seg;
  seg.g0(1.0);
  seg.g1(0.1);
  np.segments().push_back(seg);
  np.s_end(5.0);
  dozer_msgs::msg::VehicleState v;
  v.header().frame_id("I");
  v.pose_IV().position().x(1.0);
  v.pose_IV().position().y(1.0);
  v.pose_IV().position().z(2.0);
  v.pose_IV().orientation().w(1.0);
  v.pose_IE().position().x(4.0);
  v.pose_IE().position().y(1.0);
  v.pose_IE().position().z(1.25);
  v.pose_IE().orientation().w(1.0);
  v.localization_status(2);

  bool got_tf = false, got_path = false, got_grid = false, got_blade = false, got_diag = false;
  tf2_msgs::msg::TFMessage tf_msg;
  nav_msgs::msg::Path path_msg;
  foxglove_msgs::msg::Grid grid_msg;
  geometry_msgs::msg::PolygonStamped blade_msg;
  diagnostic_msgs::msg::DiagnosticArray diag_msg;
  const auto end = Clock::now() + 15s;
  int k = 0;
  while (Clock::now() < end && !(got_tf && got_path && got_grid && got_blade && got_diag)) {
    v.header().stamp(dds::to_msg(dds::now_ns()));
    state.write(v);
    if (k++ % 10 == 0) {
      tiles.write(t);
      path.write(np);
    }
    got_tf = got_tf || wait_take(tf, tf_msg, 1ms);
    got_path = got_path || wait_take(viz_path, path_msg, 1ms);
    got_grid = got_grid || wait_take(grid, grid_msg, 1ms);
    got_blade = got_blade || wait_take(blade, blade_msg, 1ms);
    got_diag = got_diag || (wait_take(diag, diag_msg, 1ms) && !diag_msg.status().empty());
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(got_tf && got_path && got_grid && got_blade && got_diag)
      << "tf " << got_tf << " path " << got_path << " grid " << got_grid << " blade " << got_blade << " diag " << got_diag;
  ASSERT_TRUE(got_tf);
  ASSERT_EQ(tf_msg.transforms().size(), 4U);
  EXPECT_EQ(tf_msg.transforms()[1].child_frame_id(), "base_link");
  EXPECT_DOUBLE_EQ(tf_msg.transforms()[1].transform().translation().z(), 2.0);
  EXPECT_EQ(tf_msg.transforms()[2].child_frame_id(), "s");  // viz.lidar_frame: the clouds' frame
  EXPECT_NEAR(tf_msg.transforms()[3].transform().translation().x(), 3.0, 1e-9);  // edge 3 m ahead of V
  ASSERT_TRUE(got_path);
  ASSERT_EQ(path_msg.poses().size(), 21U);  // 0 … 5 m every 0.25 m
  EXPECT_NEAR(path_msg.poses().back().pose().position().x(), 9.0, 1e-9);
  EXPECT_NEAR(path_msg.poses().back().pose().position().z(), 1.5, 1e-9);
  ASSERT_TRUE(got_blade);
  EXPECT_EQ(blade_msg.polygon().points().size(), 4U);
  EXPECT_NEAR(blade_msg.polygon().points()[0].z(), 1.25F, 1e-4F);
  ASSERT_TRUE(got_grid);
  EXPECT_EQ(grid_msg.frame_id(), "map");
  EXPECT_EQ(grid_msg.column_count(), 200U);  // ±20 m at 0.2 m
  // The machine's own cell (1, 1) lies in the tile: 1.25 m.
  const double col = (1.0 - grid_msg.pose().position().x()) / 0.2, row = (1.0 - grid_msg.pose().position().y()) / 0.2;
  float z;
  std::memcpy(&z, grid_msg.data().data() + static_cast<std::size_t>(row) * grid_msg.row_stride() +
                      static_cast<std::size_t>(col) * grid_msg.cell_stride(), 4);
  EXPECT_NEAR(z, 1.25F, 1e-3F);
  ASSERT_TRUE(got_diag);
  bool viz_itself = false;
  for (const auto& s : diag_msg.status()) viz_itself = viz_itself || s.name() == "dozer-viz";
  EXPECT_TRUE(viz_itself) << "dozer-viz reports its own Health among the services";
}

}  // namespace
}  // namespace dozer::itest
