// The decoder against Fast CDR itself: each dozer type is serialized by its generated PubSubType
// and decoded from the TypeObjects fastddsgen generated, field by field (expected JSON in
// samples.hpp). In this process the TypeObjects come from the local factory; spy_echo_test
// gets them over the wire from another process.
#include <fastrtps/types/TypeObjectFactory.h>
#include <gtest/gtest.h>

#include "dozer/idl/register_types.hpp"
#include "dozer/spy/cdr_json.hpp"
#include "dozer/spy/type_object.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/ControlStatusTypeObject.h"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/HealthTypeObject.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/MapTileTypeObject.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/NominalPathTypeObject.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandTypeObject.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "dozer_msgs/msg/VehicleStateTypeObject.h"
#include "samples.hpp"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2TypeObject.h"

namespace dozer::spy {
namespace {

namespace types = eprosima::fastrtps::types;

const types::TypeObject* local_lookup(const types::TypeIdentifier& id) {
  return types::TypeObjectFactory::get_instance()->get_type_object(&id);
}

template <typename PubSubType>
std::vector<uint8_t> serialize(typename PubSubType::type sample) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize + 1024 * 1024);
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return {payload.data, payload.data + payload.length};
}

std::string decode(const types::TypeIdentifier* root, const std::vector<uint8_t>& bytes) {
  BuildResult built = build_type_graph(*root, local_lookup);
  EXPECT_TRUE(built.graph) << built.error << " missing " << built.missing.size();
  if (!built.graph) return {};
  const DecodeResult r = decode_to_json(*built.graph->root(), bytes);
  EXPECT_TRUE(r.ok) << r.error;
  return r.json;
}

class TypeObjectDecode : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { idl::register_all_type_objects(); }
};

TEST_F(TypeObjectDecode, HealthWithBoundedSequencesOfStructsAndStrings) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetHealthIdentifier(true),
                   serialize<dozer_msgs::msg::HealthPubSubType>(test::make_health())),
            test::kJson_health);
}

TEST_F(TypeObjectDecode, VehicleStateWithNestedStructsAndDoubleArray36) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetVehicleStateIdentifier(true),
                   serialize<dozer_msgs::msg::VehicleStatePubSubType>(test::make_vehicle_state())),
            test::kJson_vehicle_state);
}

TEST_F(TypeObjectDecode, MapTileBytesAbbreviatedAsLengthAndCrc) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetMapTileIdentifier(true),
                   serialize<dozer_msgs::msg::MapTilePubSubType>(test::make_map_tile())),
            test::kJson_map_tile);
}

TEST_F(TypeObjectDecode, NominalPathSegments) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetNominalPathIdentifier(true),
                   serialize<dozer_msgs::msg::NominalPathPubSubType>(test::make_nominal_path())),
            test::kJson_nominal_path);
}

TEST_F(TypeObjectDecode, ControlStatusFloatsAndBooleans) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetControlStatusIdentifier(true),
                   serialize<dozer_msgs::msg::ControlStatusPubSubType>(test::make_control_status())),
            test::kJson_control_status);
}

TEST_F(TypeObjectDecode, OperatorCommand) {
  EXPECT_EQ(decode(dozer_msgs::msg::GetOperatorCommandIdentifier(true),
                   serialize<dozer_msgs::msg::OperatorCommandPubSubType>(test::make_operator_command())),
            test::kJson_operator_command);
}

TEST_F(TypeObjectDecode, PointCloud2UnboundedSequencesAndBase64Data) {
  EXPECT_EQ(decode(sensor_msgs::msg::GetPointCloud2Identifier(true),
                   serialize<sensor_msgs::msg::PointCloud2PubSubType>(test::make_point_cloud())),
            test::kJson_point_cloud);
}

TEST_F(TypeObjectDecode, TruncatedSamplesAreRejectedNeverOverread) {
  const auto bytes = serialize<dozer_msgs::msg::HealthPubSubType>(test::make_health());
  BuildResult built = build_type_graph(*dozer_msgs::msg::GetHealthIdentifier(true), local_lookup);
  ASSERT_TRUE(built.graph);
  // Every strict prefix of a valid sample is an error (ASan builds check nothing is over-read).
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_FALSE(decode_to_json(*built.graph->root(), prefix).ok) << "prefix of " << n << " bytes";
  }
}

TEST_F(TypeObjectDecode, MissingNestedObjectsAreReportedForLookup) {
  // With only the root object known, the builder names what to fetch instead of failing.
  const types::TypeIdentifier* root = dozer_msgs::msg::GetHealthIdentifier(true);
  const std::string root_key = identifier_key(*root);
  BuildResult built = build_type_graph(*root, [&](const types::TypeIdentifier& id) {
    return identifier_key(id) == root_key ? local_lookup(id) : nullptr;
  });
  EXPECT_FALSE(built.graph);
  EXPECT_TRUE(built.error.empty()) << built.error;
  // stamp (Time), Counter, Gauge, PeerSeen.
  EXPECT_EQ(built.missing.size(), 4u);
}

// dozer's writers announce no type information (docs/interop.md): the spy finds the compiled-in
// type by the ROS 2 type name a writer registers, and decodes Fast CDR's bytes with it.
TEST_F(TypeObjectDecode, CompiledInTypesAreFoundByTheirRos2TypeName) {
  const auto health = compiled_in_type("dozer_msgs::msg::dds_::Health_");
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(identifier_key(*health), identifier_key(*dozer_msgs::msg::GetHealthIdentifier(true)));
  BuildResult built = build_type_graph(*health, compiled_in_lookup());
  ASSERT_TRUE(built.graph) << built.error;
  const auto bytes = serialize<dozer_msgs::msg::HealthPubSubType>(test::make_health());
  const DecodeResult r = decode_to_json(*built.graph->root(), bytes);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.json, decode(dozer_msgs::msg::GetHealthIdentifier(true), bytes));
  for (const char* name : {"sensor_msgs::msg::dds_::PointCloud2_", "dozer_msgs::msg::dds_::MapTile_",
                           "dozer_msgs::msg::dds_::VehicleState_", "dozer_msgs::msg::dds_::NominalPath_",
                           "dozer_msgs::msg::dds_::ControlStatus_", "dozer_msgs::msg::dds_::OperatorCommand_"}) {
    const auto id = compiled_in_type(name);
    ASSERT_TRUE(id.has_value()) << name;
    EXPECT_TRUE(build_type_graph(*id, compiled_in_lookup()).graph) << name;
  }
  EXPECT_FALSE(compiled_in_type("other_msgs::msg::dds_::Unknown_").has_value());
}

}  // namespace
}  // namespace dozer::spy
