// Test helper: a real Fast DDS participant (loopback profile) publishing every dozer type with
// the known content of samples.hpp at 10 Hz, until SIGTERM/SIGINT or argv[1] seconds.
// argv[2]: DDS domain (default 42). argv[3] "tiles": only rt/dozer/map/tiles, as dozer-mapping
// publishes it: 16 tiles (keys ix 0..3, iy 0..3) first, then batches of 4 changed tiles (the
// next keys in turn, revision + 1) every 100 ms (40 tiles/s).
//
// It announces type information the way docs/spy.md asks a foreign writer to (dozer's own
// writers announce none since issue 14, docs/interop.md):
//  1. the TypeObjects are registered under the ROS 2 type names as well (fastddsgen 2.3 registers
//     them as "dozer_msgs::msg::Health" but the topic type is "dozer_msgs::msg::dds_::Health_", so
//     without the alias Fast DDS announces no type information at all);
//  2. writers announce TypeInformation only (auto_fill_type_object off): a complete TypeObject in
//     discovery data makes Fast DDS 2.9 build a DynamicType on the receiving side, which crashes
//     it for types with sequences of nested structs that it does not know;
//  3. the participant runs the TypeLookup server, which answers the spy's getTypes requests.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/types/TypeObjectFactory.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "dozer/dds/profile.hpp"
#include "dozer/idl/register_types.hpp"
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

using namespace eprosima::fastdds::dds;
namespace types = eprosima::fastrtps::types;

namespace {

std::atomic<bool> g_stop{false};

void alias(const char* ros_name, const types::TypeIdentifier* (*id)(bool),
           const types::TypeObject* (*object)(bool)) {
  auto* factory = types::TypeObjectFactory::get_instance();
  factory->add_type_object(ros_name, id(true), object(true));
  factory->add_type_object(ros_name, id(false), object(false));
}

struct AnyWriter {
  DataWriter* writer;
  void* sample;
};

template <typename PubSubType>
AnyWriter make_writer(DomainParticipant* p, Publisher* pub, const std::string& topic,
                      const std::string& profile, typename PubSubType::type* sample) {
  TypeSupport type(new PubSubType());
  type->auto_fill_type_object(false);
  type->auto_fill_type_information(true);
  type.register_type(p);
  Topic* t = p->create_topic(topic, type.get_type_name(), TOPIC_QOS_DEFAULT);
  DataWriter* w = pub->create_datawriter_with_profile(t, profile);
  if (w == nullptr) {
    std::fprintf(stderr, "spy_test_publisher: no writer for %s\n", topic.c_str());
    std::exit(2);
  }
  return {w, sample};
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 60.0;
  const int domain = argc > 2 ? std::atoi(argv[2]) : 42;
  const bool tiles_only = argc > 3 && std::string(argv[3]) == "tiles";
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });

  dozer::idl::register_all_type_objects();
  alias("dozer_msgs::msg::dds_::Health_", dozer_msgs::msg::GetHealthIdentifier,
        dozer_msgs::msg::GetHealthObject);
  alias("dozer_msgs::msg::dds_::VehicleState_", dozer_msgs::msg::GetVehicleStateIdentifier,
        dozer_msgs::msg::GetVehicleStateObject);
  alias("dozer_msgs::msg::dds_::MapTile_", dozer_msgs::msg::GetMapTileIdentifier,
        dozer_msgs::msg::GetMapTileObject);
  alias("dozer_msgs::msg::dds_::NominalPath_", dozer_msgs::msg::GetNominalPathIdentifier,
        dozer_msgs::msg::GetNominalPathObject);
  alias("dozer_msgs::msg::dds_::ControlStatus_", dozer_msgs::msg::GetControlStatusIdentifier,
        dozer_msgs::msg::GetControlStatusObject);
  alias("dozer_msgs::msg::dds_::OperatorCommand_", dozer_msgs::msg::GetOperatorCommandIdentifier,
        dozer_msgs::msg::GetOperatorCommandObject);
  alias("sensor_msgs::msg::dds_::PointCloud2_", sensor_msgs::msg::GetPointCloud2Identifier,
        sensor_msgs::msg::GetPointCloud2Object);

  dozer::dds::load_profiles(dozer::dds::resolve_profile_file(""));
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile("dozer_participant", qos) != ReturnCode_t::RETCODE_OK) {
    return 2;
  }
  qos.name("spy-test-publisher");
  qos.wire_protocol().builtin.typelookup_config.use_server = true;
  DomainParticipant* p = factory->create_participant(domain, qos);
  if (p == nullptr) return 2;
  Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);

  auto health = dozer::spy::test::make_health();
  auto vehicle = dozer::spy::test::make_vehicle_state();
  auto tile = dozer::spy::test::make_map_tile();
  auto path = dozer::spy::test::make_nominal_path();
  auto status = dozer::spy::test::make_control_status();
  auto command = dozer::spy::test::make_operator_command();
  auto cloud = dozer::spy::test::make_point_cloud();
  if (tiles_only) {
    AnyWriter w = make_writer<dozer_msgs::msg::MapTilePubSubType>(p, pub, "rt/dozer/map/tiles",
                                                                  "map_tiles", &tile);
    constexpr int kTiles = 16;
    std::vector<uint64_t> revision(kTiles, 0);
    auto publish = [&](int k) {
      tile.tile_ix(k % 4);
      tile.tile_iy(k / 4);
      tile.revision(++revision[static_cast<std::size_t>(k)]);
      w.writer->write(&tile);
    };
    for (int k = 0; k < kTiles; ++k) publish(k);
    std::printf("ready\n");
    std::fflush(stdout);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (int next = 0; !g_stop && std::chrono::steady_clock::now() < end;) {
      for (int i = 0; i < 4; ++i, next = (next + 1) % kTiles) publish(next);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    p->delete_contained_entities();
    factory->delete_participant(p);
    return 0;
  }
  std::vector<AnyWriter> writers{
      make_writer<dozer_msgs::msg::HealthPubSubType>(p, pub, "rt/dozer/health", "health", &health),
      make_writer<dozer_msgs::msg::VehicleStatePubSubType>(p, pub, "rt/dozer/state/vehicle",
                                                           "vehicle_state", &vehicle),
      make_writer<dozer_msgs::msg::MapTilePubSubType>(p, pub, "rt/dozer/map/tiles", "map_tiles", &tile),
      make_writer<dozer_msgs::msg::NominalPathPubSubType>(p, pub, "rt/dozer/reference/nominal_path",
                                                          "nominal_path", &path),
      make_writer<dozer_msgs::msg::ControlStatusPubSubType>(p, pub, "rt/dozer/control/status",
                                                            "control_status", &status),
      make_writer<dozer_msgs::msg::OperatorCommandPubSubType>(p, pub, "rt/dozer/operator/command",
                                                              "operator_command", &command),
      make_writer<sensor_msgs::msg::PointCloud2PubSubType>(p, pub, "rt/dozer/lidar/points",
                                                           "lidar_points", &cloud),
  };
  std::printf("ready\n");
  std::fflush(stdout);

  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!g_stop && std::chrono::steady_clock::now() < end) {
    for (AnyWriter& w : writers) w.writer->write(w.sample);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  p->delete_contained_entities();
  factory->delete_participant(p);
  return 0;
}
