// ros2idl schemas of dozer's own types, made from the TypeObjects fastddsgen generated (as the
// recorder makes them from the ones writers announce). Foxglove's parser reading them is checked
// by tests/integration/record_test (node, @foxglove/ros2idl-parser).
#include "dozer/spy/ros2idl.hpp"

#include <fastrtps/types/TypeObjectFactory.h>
#include <gtest/gtest.h>

#include "dozer/idl/register_types.hpp"
#include "dozer/spy/type_object.hpp"
#include "dozer_msgs/msg/ControlStatusTypeObject.h"
#include "dozer_msgs/msg/DesignSurfaceTypeObject.h"
#include "dozer_msgs/msg/HealthTypeObject.h"
#include "dozer_msgs/msg/MapTileTypeObject.h"
#include "dozer_msgs/msg/NominalPathTypeObject.h"
#include "dozer_msgs/msg/OperatorCommandTypeObject.h"
#include "dozer_msgs/msg/VehicleStateTypeObject.h"
#include "sensor_msgs/msg/PointCloud2TypeObject.h"

namespace dozer::spy {
namespace {

namespace types = eprosima::fastrtps::types;

std::string schema_of(const types::TypeIdentifier* root, const std::string& name) {
  BuildResult built = build_type_graph(*root, [](const types::TypeIdentifier& id) {
    return types::TypeObjectFactory::get_instance()->get_type_object(&id);
  });
  EXPECT_TRUE(built.graph) << built.error;
  return built.graph ? ros2idl_schema(*built.graph->root(), name) : std::string();
}

// The generated Get*Identifier functions need the factory filled first.
class Ros2Idl : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { idl::register_all_type_objects(); }
};

TEST_F(Ros2Idl, NamesMapBothWays) {
  EXPECT_EQ(ros2_name("dozer_msgs::msg::dds_::Health_"), "dozer_msgs/msg/Health");
  EXPECT_EQ(ros2_name("dozer_msgs::msg::Health"), "dozer_msgs/msg/Health");
  EXPECT_EQ(ros2_name("sensor_msgs::msg::dds_::PointCloud2_"), "sensor_msgs/msg/PointCloud2");
  EXPECT_EQ(dds_type_name("sensor_msgs/msg/PointCloud2"), "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(dds_type_name(ros2_name("dozer_msgs::msg::dds_::MapTile_")), "dozer_msgs::msg::dds_::MapTile_");
}

TEST_F(Ros2Idl, TopicNamesAndOfferedQos) {
  EXPECT_EQ(ros2_topic("rt/dozer/lidar/points"), "/dozer/lidar/points");
  EXPECT_EQ(dds_topic("/dozer/lidar/points"), "rt/dozer/lidar/points");
  EXPECT_EQ(ros2_topic("DCPSFoo"), "DCPSFoo");
  EXPECT_EQ(dds_topic("DCPSFoo"), "DCPSFoo");
  const std::string q = offered_qos_yaml(true, true);
  EXPECT_NE(q.find("reliability: 1\n  durability: 1\n"), std::string::npos) << q;
  EXPECT_NE(offered_qos_yaml(false, false).find("reliability: 2\n  durability: 2\n"), std::string::npos);
}

TEST_F(Ros2Idl, PointCloud2RootFirstThenDependencies) {
  const std::string s = schema_of(sensor_msgs::msg::GetPointCloud2Identifier(true), "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(s.rfind("module sensor_msgs {\n  module msg {\n    struct PointCloud2 {\n", 0), 0u) << s;
  EXPECT_NE(s.find("      std_msgs::msg::Header header;\n"), std::string::npos) << s;
  EXPECT_NE(s.find("      sequence<sensor_msgs::msg::PointField> fields;\n"), std::string::npos) << s;
  EXPECT_NE(s.find("      sequence<uint8> data;\n"), std::string::npos) << s;
  const std::string sep = std::string(80, '=') + "\n";
  EXPECT_NE(s.find(sep + "IDL: std_msgs/msg/Header\n"), std::string::npos);
  EXPECT_NE(s.find(sep + "IDL: builtin_interfaces/msg/Time\n"), std::string::npos);
  EXPECT_NE(s.find(sep + "IDL: sensor_msgs/msg/PointField\n"), std::string::npos);
  EXPECT_EQ(s.find("dds_"), std::string::npos) << "ROS 2 names only";
}

TEST_F(Ros2Idl, EveryDozerTypeHasASchemaWithItsMemberNames) {
  const std::string status = schema_of(dozer_msgs::msg::GetControlStatusIdentifier(true), "dozer_msgs::msg::dds_::ControlStatus_");
  EXPECT_NE(status.find("float c_L_raw;"), std::string::npos) << status;
  EXPECT_NE(status.find("uint8 mode;"), std::string::npos) << status;
  EXPECT_NE(status.find("boolean feedforward_enabled;"), std::string::npos) << status;
  const std::string state = schema_of(dozer_msgs::msg::GetVehicleStateIdentifier(true), "dozer_msgs::msg::dds_::VehicleState_");
  EXPECT_NE(state.find("double pose_covariance[36];"), std::string::npos) << state;
  EXPECT_NE(state.find("IDL: geometry_msgs/msg/Pose\n"), std::string::npos) << state;
  // Nested structs of the root's own package, qualified from the IDL table.
  const std::string health = schema_of(dozer_msgs::msg::GetHealthIdentifier(true), "dozer_msgs::msg::dds_::Health_");
  EXPECT_NE(health.find("IDL: dozer_msgs/msg/Counter\n"), std::string::npos) << health;
  EXPECT_NE(health.find("sequence<dozer_msgs::msg::Counter, "), std::string::npos) << health;
  const std::pair<const types::TypeIdentifier*, std::string> others[] = {
      {dozer_msgs::msg::GetMapTileIdentifier(true), "MapTile"},
      {dozer_msgs::msg::GetNominalPathIdentifier(true), "NominalPath"},
      {dozer_msgs::msg::GetOperatorCommandIdentifier(true), "OperatorCommand"},
      {dozer_msgs::msg::GetDesignSurfaceIdentifier(true), "DesignSurface"}};
  for (const auto& [id, name] : others) {
    const std::string s = schema_of(id, "dozer_msgs::msg::dds_::" + name + "_");
    EXPECT_EQ(s.rfind("module dozer_msgs {\n  module msg {\n    struct " + name + " {\n", 0), 0u) << s;
    EXPECT_EQ(s.find("IDL: Time"), std::string::npos) << "nested names are qualified: " << s;
  }
}

}  // namespace
}  // namespace dozer::spy
