#pragma once
// MCAP schemas for recorded DDS topics: the "ros2idl" schema text of a type graph (what
// Foxglove and the ROS 2 MCAP readers parse for message_encoding "cdr"), and the mapping between
// DDS type names and ROS 2 names ("dozer_msgs::msg::dds_::Health_" <-> "dozer_msgs/msg/Health").
//
// Why ros2idl and not ros2msg: dozer's members have upper-case letters (c_L_raw, z_G), which
// the .msg grammar refuses; IDL takes them. The bytes are Fast CDR 1.x plain CDR (XCDR1, no
// DHEADER even for @appendable: docs/spy.md "Schema choice"), which is what a ROS 2 CDR decoder
// reads, so the schema carries no extensibility annotations.
//
// Layout of the text (as rosbag2 writes it): the root type's IDL first, then for each nested
// struct or enum a separator line of 80 '=' and "IDL: pkg/msg/Name" followed by its IDL.
// Multi-dimensional arrays are written flattened (same bytes on the wire).

#include <string>

#include "dozer/spy/type_model.hpp"

namespace dozer::spy {

// "dozer_msgs::msg::dds_::Health_" or "dozer_msgs::msg::Health" -> "dozer_msgs/msg/Health".
std::string ros2_name(const std::string& dds_type_name);
// "dozer_msgs/msg/Health" -> "dozer_msgs::msg::dds_::Health_" (the -typeros2 registered name).
std::string dds_type_name(const std::string& ros2_name);

// ROS 2 topic names: "rt/dozer/lidar/points" <-> "/dozer/lidar/points" (the rt prefix is how
// ROS 2 maps its topics onto DDS); a DDS topic without the prefix keeps its name both ways.
std::string ros2_topic(const std::string& dds_topic);
std::string dds_topic(const std::string& ros2_topic);

// The rosbag2 offered_qos_profiles YAML of one writer QoS (channel metadata, so that rosbag2's
// player offers the recorded reliability and durability).
std::string offered_qos_yaml(bool reliable, bool transient_local);

// The ros2idl schema text of `root` (a struct) registered as `dds_type_name`. Announced
// TypeObjects name structs without modules ("Time"): nested structs get theirs from the
// project's IDL files (compiled in), else the root's. Throws std::invalid_argument for kinds
// IDL text cannot express here (none of dozer's types).
std::string ros2idl_schema(const TypeNode& root, const std::string& dds_type_name);

}  // namespace dozer::spy
