// Every DDS type round-trips through CDR with non-trivial content, and registers under the
// ROS 2 type name that -typeros2 promises.
#include <gtest/gtest.h>

#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>
#include <fastrtps/types/TypeObjectFactory.h>

#include "dozer/idl/register_types.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <typename PubSub, typename T>
T round_trip(const T& in) {
  PubSub type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&in))());
  EXPECT_TRUE(type.serialize(const_cast<T*>(&in), &payload));
  EXPECT_GT(payload.length, 0u);
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

builtin_interfaces::msg::Time stamp(int32_t sec, uint32_t nsec) {
  builtin_interfaces::msg::Time t;
  t.sec(sec);
  t.nanosec(nsec);
  return t;
}

TEST(IdlTypeNames, AreTheRos2Names) {
  EXPECT_EQ(dozer_msgs::msg::HealthPubSubType().getName(), std::string("dozer_msgs::msg::dds_::Health_"));
  EXPECT_EQ(dozer_msgs::msg::VehicleStatePubSubType().getName(),
            std::string("dozer_msgs::msg::dds_::VehicleState_"));
  EXPECT_EQ(dozer_msgs::msg::MapTilePubSubType().getName(), std::string("dozer_msgs::msg::dds_::MapTile_"));
  EXPECT_EQ(dozer_msgs::msg::NominalPathPubSubType().getName(),
            std::string("dozer_msgs::msg::dds_::NominalPath_"));
  EXPECT_EQ(dozer_msgs::msg::ControlStatusPubSubType().getName(),
            std::string("dozer_msgs::msg::dds_::ControlStatus_"));
  EXPECT_EQ(dozer_msgs::msg::OperatorCommandPubSubType().getName(),
            std::string("dozer_msgs::msg::dds_::OperatorCommand_"));
  EXPECT_EQ(sensor_msgs::msg::PointCloud2PubSubType().getName(),
            std::string("sensor_msgs::msg::dds_::PointCloud2_"));
}

TEST(IdlTypeObjects, AreRegisteredForEveryType) {
  dozer::idl::register_all_type_objects();
  auto* factory = eprosima::fastrtps::types::TypeObjectFactory::get_instance();
  for (const char* name : {"dozer_msgs::msg::Health", "dozer_msgs::msg::VehicleState",
                           "dozer_msgs::msg::MapTile", "dozer_msgs::msg::NominalPath",
                           "dozer_msgs::msg::ControlStatus", "dozer_msgs::msg::OperatorCommand",
                           "sensor_msgs::msg::PointCloud2", "std_msgs::msg::Header"}) {
    EXPECT_NE(factory->get_type_identifier(name, true), nullptr) << name;
  }
}

TEST(IdlRoundTrip, Health) {
  dozer_msgs::msg::Health h;
  h.stamp(stamp(1765000000, 123456789));
  h.service("dozer-mapping");
  h.host("perception-1");
  h.pid(4242);
  h.version("0.1.0");
  h.state(dozer_msgs::msg::Health_Constants::DEGRADED);
  h.uptime_s(12.5);
  h.faults({"no nominal path", "lidar stale"});
  dozer_msgs::msg::Counter c;
  c.name("points_in");
  c.value(1234567890123);
  h.counters({c, c});
  dozer_msgs::msg::Gauge g;
  g.name("path_age_s");
  g.value(0.75);
  h.gauges({g});
  dozer_msgs::msg::PeerSeen p;
  p.service("dozer-control");
  p.state(1);
  p.age_s(0.4);
  p.alive(true);
  h.peers({p});
  const auto out = round_trip<dozer_msgs::msg::HealthPubSubType>(h);
  EXPECT_EQ(out, h);
  EXPECT_EQ(out.counters().at(1).value(), 1234567890123);
  EXPECT_EQ(out.peers().at(0).service(), "dozer-control");
}

TEST(IdlRoundTrip, VehicleState) {
  dozer_msgs::msg::VehicleState v;
  v.header().stamp(stamp(10, 20));
  v.header().frame_id("I");
  v.seq(99);
  v.pose_IV().position().x(1.5);
  v.pose_IV().position().y(-2.25);
  v.pose_IV().position().z(100.125);
  v.pose_IV().orientation().z(0.3826834323650898);
  v.pose_IV().orientation().w(0.9238795325112867);
  v.v_IV_I().x(0.42);
  v.w_IV_V().z(0.01);
  for (size_t i = 0; i < 36; ++i) v.pose_covariance()[i] = 0.001 * static_cast<double>(i);
  v.pose_IE().position().z(99.5);
  v.speed_V(0.41);
  v.gnss_quality(dozer_msgs::msg::VehicleState_Constants::GNSS_RTK_FIXED);
  v.localization_status(dozer_msgs::msg::VehicleState_Constants::LOC_OK);
  const auto out = round_trip<dozer_msgs::msg::VehicleStatePubSubType>(v);
  EXPECT_EQ(out, v);
  EXPECT_DOUBLE_EQ(out.pose_covariance()[35], 0.035);
}

TEST(IdlRoundTrip, MapTile) {
  dozer_msgs::msg::MapTile t;
  t.tile_ix(-3);
  t.tile_iy(7);
  t.stamp(stamp(5, 6));
  t.map_epoch(2);
  t.revision(1ull << 40);
  t.resolution(0.2f);
  t.cells_x(64);
  t.cells_y(64);
  t.origin_x(-38.4);
  t.origin_y(89.6);
  t.encoding(dozer_msgs::msg::MapTile_Constants::ENCODING_Q_DELTA_ZSTD);
  std::vector<uint8_t> data(40000);
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(i * 31u);
  t.data(data);
  t.checksum(0xdeadbeef);
  const auto out = round_trip<dozer_msgs::msg::MapTilePubSubType>(t);
  EXPECT_EQ(out, t);
  dozer_msgs::msg::MapTilePubSubType type;
  EXPECT_TRUE(type.m_isGetKeyDefined) << "tile_ix/tile_iy must be the instance key";
}

TEST(IdlRoundTrip, NominalPath) {
  dozer_msgs::msg::NominalPath p;
  p.header().frame_id("I");
  p.seq(17);
  p.start().x(3.0);
  p.heading(1.2);
  for (int i = 0; i < 20; ++i) {
    dozer_msgs::msg::PathSegment s;
    s.s0(0.2 * i);
    s.g0(100.0 - 0.01 * i);
    s.g1(-0.05);
    s.g2(0.001 * i);
    s.g3(-0.0001 * i);
    p.segments().push_back(s);
  }
  p.s_end(4.0);
  p.start_constraint(dozer_msgs::msg::NominalPath_Constants::START_CLAMPED);
  p.start_z(100.0);
  p.start_dzds(-0.05);
  p.confidence(0.9f);
  p.valid(false);
  p.invalid_reason("only 3 of 20 cells ahead observed");
  p.newest_lidar_stamp(stamp(7, 8));
  const auto out = round_trip<dozer_msgs::msg::NominalPathPubSubType>(p);
  EXPECT_EQ(out, p);
  EXPECT_EQ(out.segments().size(), 20u);
}

TEST(IdlRoundTrip, ControlStatus) {
  dozer_msgs::msg::ControlStatus s;
  s.cycle(123456);
  s.mode(dozer_msgs::msg::ControlStatus_Constants::MODE_AUTO_CARRYING);
  s.subtask(dozer_msgs::msg::ControlStatus_Constants::SUBTASK_CARRYING);
  s.c_L_raw(0.61f);
  s.c_L_filtered(0.55f);
  s.alpha(0.02f);
  s.c_Ld(0.55f);
  s.slip_left(0.08f);
  s.slip_right(0.09f);
  s.z_d(99.8);
  s.zdot_d(-0.01);
  s.valve_command(-0.3f);
  s.feedforward_enabled(true);
  s.feedforward_active(true);
  s.fault_flags(dozer_msgs::msg::ControlStatus_Constants::FAULT_STALE_PATH);
  s.loop_overruns(2);
  const auto out = round_trip<dozer_msgs::msg::ControlStatusPubSubType>(s);
  EXPECT_EQ(out, s);
}

TEST(IdlRoundTrip, OperatorCommand) {
  dozer_msgs::msg::OperatorCommand c;
  c.stamp(stamp(1, 2));
  c.seq(3);
  c.engage(true);
  c.target_c_Ld(0.55f);
  c.feedforward(true);
  EXPECT_EQ(round_trip<dozer_msgs::msg::OperatorCommandPubSubType>(c), c);
}

TEST(IdlRoundTrip, PointCloud2) {
  sensor_msgs::msg::PointCloud2 pc;
  pc.header().stamp(stamp(100, 200));
  pc.header().frame_id("s");
  pc.height(1);
  pc.width(2590);
  for (const char* n : {"x", "y", "z", "intensity", "t"}) {
    sensor_msgs::msg::PointField f;
    f.name(n);
    f.offset(static_cast<uint32_t>(4 * pc.fields().size()));
    f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    f.count(1);
    pc.fields().push_back(f);
  }
  pc.point_step(20);
  pc.row_step(20 * 2590);
  pc.data().resize(20 * 2590);
  for (size_t i = 0; i < pc.data().size(); ++i) pc.data()[i] = static_cast<uint8_t>(i ^ (i >> 8));
  pc.is_dense(true);
  const auto out = round_trip<sensor_msgs::msg::PointCloud2PubSubType>(pc);
  EXPECT_EQ(out, pc);
  EXPECT_EQ(out.fields().at(4).name(), "t");
}

}  // namespace
