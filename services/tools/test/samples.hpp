#pragma once
// Known, non-trivial content for every dozer DDS type, shared by the spy's decoder tests and the
// test publisher. The expected JSON in the tests is written by hand from these values.

#include <cstdint>
#include <vector>

#include "dozer_msgs/msg/ControlStatus.h"
#include "dozer_msgs/msg/Health.h"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"
#include "dozer_msgs/msg/OperatorCommand.h"
#include "dozer_msgs/msg/VehicleState.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace dozer::spy::test {

inline dozer_msgs::msg::Health make_health() {
  dozer_msgs::msg::Health h;
  h.stamp().sec(1700000000);
  h.stamp().nanosec(250000000);
  h.service("dozer-control");
  h.host("rt-box");
  h.pid(4242);
  h.version("0.1.0");
  h.state(2);
  h.uptime_s(12.5);
  h.faults({"no nominal path", "gnss \"float\""});
  dozer_msgs::msg::Counter c1;
  c1.name("can_frames");
  c1.value(-7);
  dozer_msgs::msg::Counter c2;
  c2.name("overruns");
  c2.value(9000000000);
  h.counters({c1, c2});
  dozer_msgs::msg::Gauge g;
  g.name("path_age_s");
  g.value(0.75);
  h.gauges({g});
  dozer_msgs::msg::PeerSeen peer;
  peer.service("dozer-mapping");
  peer.state(1);
  peer.age_s(0.5);
  peer.alive(true);
  h.peers({peer});
  return h;
}

inline dozer_msgs::msg::VehicleState make_vehicle_state() {
  dozer_msgs::msg::VehicleState v;
  v.header().stamp().sec(5);
  v.header().stamp().nanosec(6);
  v.header().frame_id("I");
  v.seq(77);
  v.pose_IV().position().x(1.5);
  v.pose_IV().position().y(-2.25);
  v.pose_IV().position().z(3.0);
  v.pose_IV().orientation().x(0.0);
  v.pose_IV().orientation().y(0.0);
  v.pose_IV().orientation().z(0.6);
  v.pose_IV().orientation().w(0.8);
  v.v_IV_I().x(1.25);
  v.w_IV_V().z(-0.125);
  v.a_IV_V().y(9.5);
  for (int i = 0; i < 36; ++i) v.pose_covariance()[static_cast<std::size_t>(i)] = i * 0.5;
  v.pose_IE().position().x(4.5);
  v.pose_IE().orientation().w(1.0);
  v.speed_V(1.125);
  v.gnss_quality(4);
  v.localization_status(2);
  return v;
}

// 300 bytes: more than the 256 bytes shown inline, so the JSON carries length + CRC-32C.
inline std::vector<uint8_t> map_tile_bytes() {
  std::vector<uint8_t> data(300);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(i * 7);
  return data;
}

inline dozer_msgs::msg::MapTile make_map_tile() {
  dozer_msgs::msg::MapTile t;
  t.tile_ix(-3);
  t.tile_iy(12);
  t.stamp().sec(100);
  t.stamp().nanosec(1);
  t.map_epoch(2);
  t.revision(123456789012ull);
  t.resolution(0.25f);
  t.cells_x(64);
  t.cells_y(32);
  t.origin_x(-48.0);
  t.origin_y(192.0);
  t.encoding(1);
  t.data(map_tile_bytes());
  t.checksum(0xDEADBEEF);
  return t;
}

inline dozer_msgs::msg::NominalPath make_nominal_path() {
  dozer_msgs::msg::NominalPath p;
  p.header().stamp().sec(9);
  p.header().frame_id("I");
  p.seq(3);
  p.start().x(10.0);
  p.start().y(20.0);
  p.start().z(0.5);
  p.heading(1.5);
  dozer_msgs::msg::PathSegment s1;
  s1.s0(0.0);
  s1.g0(0.5);
  s1.g1(-0.25);
  s1.g2(0.125);
  s1.g3(-0.0625);
  dozer_msgs::msg::PathSegment s2;
  s2.s0(2.0);
  s2.g0(0.25);
  s2.g1(0.0);
  s2.g2(0.0);
  s2.g3(1e-3);
  p.segments({s1, s2});
  p.s_end(4.0);
  p.start_constraint(1);
  p.start_z(0.5);
  p.start_dzds(-0.25);
  p.confidence(0.875f);
  p.valid(true);
  p.invalid_reason("");
  p.newest_lidar_stamp().sec(8);
  p.newest_lidar_stamp().nanosec(999999999);
  p.obstacle(true);
  p.obstacle_s(2.5);
  return p;
}

inline dozer_msgs::msg::ControlStatus make_control_status() {
  dozer_msgs::msg::ControlStatus c;
  c.header().stamp().sec(11);
  c.header().frame_id("V");
  c.cycle(1000);
  c.mode(3);
  c.subtask(2);
  c.c_L_raw(0.5f);
  c.c_L_filtered(0.25f);
  c.alpha(0.125f);
  c.c_Ld(0.5f);
  c.slip_left(0.0625f);
  c.slip_right(0.03125f);
  c.distance(7.5);
  c.z_d(-0.5);
  c.zdot_d(0.01);
  c.z_G(-0.25);
  c.dzG_ds(0.05);
  c.z_edge(-0.375);
  c.valve_command(-0.5f);
  c.feedforward_enabled(true);
  c.feedforward_active(false);
  c.fault_flags(40);
  c.loop_jitter_us(12.5f);
  c.loop_compute_us(250.0f);
  c.loop_overruns(1);
  c.obstacle_distance(3.25f);
  c.path_lidar_stamp().sec(10);
  c.path_lidar_stamp().nanosec(950000000);
  c.path_taken_stamp().sec(11);
  c.path_taken_stamp().nanosec(5000000);
  return c;
}

inline dozer_msgs::msg::OperatorCommand make_operator_command() {
  dozer_msgs::msg::OperatorCommand o;
  o.stamp().sec(12);
  o.stamp().nanosec(13);
  o.seq(14);
  o.engage(true);
  o.target_c_Ld(0.55f);
  o.feedforward(false);
  return o;
}

inline sensor_msgs::msg::PointCloud2 make_point_cloud() {
  sensor_msgs::msg::PointCloud2 pc;
  pc.header().stamp().sec(15);
  pc.header().frame_id("s");
  pc.height(1);
  pc.width(2);
  const char* names[] = {"x", "y", "z", "intensity", "t"};
  for (uint32_t i = 0; i < 5; ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(7);
    f.count(1);
    pc.fields().push_back(f);
  }
  pc.is_bigendian(false);
  pc.point_step(20);
  pc.row_step(40);
  pc.data(std::vector<uint8_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18,
                               19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35,
                               36, 37, 38, 39});
  pc.is_dense(true);
  return pc;
}


// Expected `data` JSON of each sample above (hand-written from the values; byte runs: base64,
// or length + CRC-32C above 256 bytes — crc32c of map_tile_bytes() is 0xd8ab6f7a).
inline constexpr const char* kJson_health =
    R"json({"stamp":{"sec":1700000000,"nanosec":250000000},"service":"dozer-control","host":"rt-box","pid":4242,"version":"0.1.0","state":2,"uptime_s":12.5,"faults":["no nominal path","gnss \"float\""],"counters":[{"name":"can_frames","value":-7},{"name":"overruns","value":9000000000}],"gauges":[{"name":"path_age_s","value":0.75}],"peers":[{"service":"dozer-mapping","state":1,"age_s":0.5,"alive":true}]})json";
inline constexpr const char* kJson_vehicle_state =
    R"json({"header":{"stamp":{"sec":5,"nanosec":6},"frame_id":"I"},"seq":77,"pose_IV":{"position":{"x":1.5,"y":-2.25,"z":3},"orientation":{"x":0,"y":0,"z":0.6,"w":0.8}},"v_IV_I":{"x":1.25,"y":0,"z":0},"w_IV_V":{"x":0,"y":0,"z":-0.125},"a_IV_V":{"x":0,"y":9.5,"z":0},"pose_covariance":[0,0.5,1,1.5,2,2.5,3,3.5,4,4.5,5,5.5,6,6.5,7,7.5,8,8.5,9,9.5,10,10.5,11,11.5,12,12.5,13,13.5,14,14.5,15,15.5,16,16.5,17,17.5],"pose_IE":{"position":{"x":4.5,"y":0,"z":0},"orientation":{"x":0,"y":0,"z":0,"w":1}},"speed_V":1.125,"gnss_quality":4,"localization_status":2})json";
inline constexpr const char* kJson_map_tile =
    R"json({"tile_ix":-3,"tile_iy":12,"stamp":{"sec":100,"nanosec":1},"map_epoch":2,"revision":123456789012,"resolution":0.25,"cells_x":64,"cells_y":32,"origin_x":-48,"origin_y":192,"encoding":1,"data":{"len":300,"crc32c":"d8ab6f7a"},"checksum":3735928559})json";
inline constexpr const char* kJson_nominal_path =
    R"json({"header":{"stamp":{"sec":9,"nanosec":0},"frame_id":"I"},"seq":3,"start":{"x":10,"y":20,"z":0.5},"heading":1.5,"segments":[{"s0":0,"g0":0.5,"g1":-0.25,"g2":0.125,"g3":-0.0625},{"s0":2,"g0":0.25,"g1":0,"g2":0,"g3":0.001}],"s_end":4,"start_constraint":1,"start_z":0.5,"start_dzds":-0.25,"confidence":0.875,"valid":true,"invalid_reason":"","newest_lidar_stamp":{"sec":8,"nanosec":999999999},"obstacle":true,"obstacle_s":2.5})json";
inline constexpr const char* kJson_control_status =
    R"json({"header":{"stamp":{"sec":11,"nanosec":0},"frame_id":"V"},"cycle":1000,"mode":3,"subtask":2,"c_L_raw":0.5,"c_L_filtered":0.25,"alpha":0.125,"c_Ld":0.5,"slip_left":0.0625,"slip_right":0.03125,"distance":7.5,"z_d":-0.5,"zdot_d":0.01,"z_G":-0.25,"dzG_ds":0.05,"z_edge":-0.375,"valve_command":-0.5,"feedforward_enabled":true,"feedforward_active":false,"fault_flags":40,"loop_jitter_us":12.5,"loop_compute_us":250,"loop_overruns":1,"obstacle_distance":3.25,"design_state":0,"z_design":0,"design_clearance":0,"design_lift":0,"path_lidar_stamp":{"sec":10,"nanosec":950000000},"path_taken_stamp":{"sec":11,"nanosec":5000000}})json";
inline constexpr const char* kJson_operator_command =
    R"json({"stamp":{"sec":12,"nanosec":13},"seq":14,"engage":true,"target_c_Ld":0.55,"feedforward":false})json";
inline constexpr const char* kJson_point_cloud =
    R"json({"header":{"stamp":{"sec":15,"nanosec":0},"frame_id":"s"},"height":1,"width":2,"fields":[{"name":"x","offset":0,"datatype":7,"count":1},{"name":"y","offset":4,"datatype":7,"count":1},{"name":"z","offset":8,"datatype":7,"count":1},{"name":"intensity","offset":12,"datatype":7,"count":1},{"name":"t","offset":16,"datatype":7,"count":1}],"is_bigendian":false,"point_step":20,"row_step":40,"data":"AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8gISIjJCUmJw==","is_dense":true})json";

}  // namespace dozer::spy::test
