// dozer-remap: the in-process mapper (dozer::mapping::MappingPipeline, the code dozer-mapping
// runs) on an MCAP recording, offline and as fast as it computes — to re-tune mapping on
// recorded data (docs/spy.md "Remap"). Reads /dozer/state/vehicle and /dozer/lidar/points
// in file order, integrates each frame once the vehicle states cover it (as the service's
// pose_wait does, without the wait), and writes the resulting tiles (one message per tile, last
// revision) to an MCAP file with the recording's MapTile schema; prints one JSON line of counts.
// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's
// detail::split; this file only wires CLI11.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <iostream>
#include <map>

#include "dozer/config/config.hpp"
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/pipeline.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer/mcap/mcap.hpp"
#include "dozer/service/machine.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

template <typename PubSubType>
bool deserialize(std::span<const uint8_t> bytes, typename PubSubType::type& out) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<uint32_t>(bytes.size());
  PubSubType type;
  return type.deserialize(&payload, &out);
}

std::vector<uint8_t> serialize(dozer_msgs::msg::MapTile& tile) {
  dozer_msgs::msg::MapTilePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&tile)());
  if (!type.serialize(&tile, &payload)) return {};
  return {payload.data, payload.data + payload.length};
}

double stamp_s(const builtin_interfaces::msg::Time& t) { return t.sec() + t.nanosec() * 1e-9; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dozer-remap: the mapper on an MCAP recording, offline; writes its tiles as MCAP"};
  app.set_version_flag("--version", std::string("dozer-remap ") + DOZER_VERSION);
  std::string in, out = "remap.mcap", config_file = "config/mapping.yaml";
  std::vector<std::string> sets;
  app.add_option("recording", in, "MCAP file from dozer-spy record")->required();
  app.add_option("--out", out, "MCAP file for the tiles")->capture_default_str();
  app.add_option("--config", config_file, "dozer-mapping config")->capture_default_str();
  app.add_option("--set", sets, "config override KEY=VALUE (as the services' --set)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "dozer-remap: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    namespace mapping = dozer::mapping;
    auto cfg = dozer::config::load_file<mapping::ServiceConfig>(config_file, dozer::config::Overrides{{}, sets});
    mapping::apply(dozer::service::load_machine(cfg.machine, cfg.machine_override, config_file), cfg.mapping);
    const auto backend = cfg.intake.filter == "fast" ? mapping::FilterBackend::kFast : mapping::FilterBackend::kPcl;
    dozer::maptile::EncodeOptions encode;
    encode.var_codes_per_octave = static_cast<std::uint8_t>(cfg.publish.variance_codes_per_octave);
    mapping::MappingPipeline pipeline(cfg.mapping, backend, nullptr);

    std::map<uint16_t, std::string> topics;
    std::map<uint16_t, dozer::mcap::Schema> schemas;
    dozer::mcap::Schema tile_schema;
    std::deque<sensor_msgs::msg::PointCloud2> waiting;
    bool started = false;
    uint64_t states = 0, frames = 0, integrated = 0, refused = 0, bad = 0;
    auto integrate_front = [&] {
      const std::string why = pipeline.integrate(waiting.front());
      if (why.empty()) ++integrated; else ++refused;
      waiting.pop_front();
    };
    dozer::mcap::ReadVisitor v;
    v.schema = [&](const dozer::mcap::Schema& s) {
      schemas[s.id] = s;
      if (s.name == "dozer_msgs/msg/MapTile") tile_schema = s;
    };
    v.channel = [&](const dozer::mcap::Channel& c) { topics[c.id] = c.topic; };
    v.message = [&](const dozer::mcap::Message& m) {
      const std::string& topic = topics[m.channel_id];
      // Channel names are ROS 2's ("/dozer/…"); files of other writers may use the DDS names.
      if (topic == "/dozer/state/vehicle" || topic == "rt/dozer/state/vehicle") {
        dozer_msgs::msg::VehicleState s;
        if (!deserialize<dozer_msgs::msg::VehicleStatePubSubType>(m.data, s)) return void(++bad);
        if (!started) {
          pipeline.start(stamp_s(s.header().stamp()));  // the map clock: the recording's time line
          started = true;
        }
        pipeline.offer_state(s, std::nan(""));
        ++states;
        while (!waiting.empty() && pipeline.covers(stamp_s(waiting.front().header().stamp()))) integrate_front();
      } else if (topic == "/dozer/lidar/points" || topic == "rt/dozer/lidar/points") {
        sensor_msgs::msg::PointCloud2 c;
        if (!deserialize<sensor_msgs::msg::PointCloud2PubSubType>(m.data, c)) return void(++bad);
        ++frames;
        if (!started) return;  // no state yet: the service would refuse it too
        waiting.push_back(std::move(c));
        // As the service's bounded queue: a frame not covered within a few frames goes anyway.
        while (waiting.size() > static_cast<std::size_t>(std::max(1, cfg.intake.queue_depth))) integrate_front();
        while (!waiting.empty() && pipeline.covers(stamp_s(waiting.front().header().stamp()))) integrate_front();
      }
    };
    const auto r = dozer::mcap::read_file(in, v);
    if (!r.ok) {
      std::cerr << "dozer-remap: " << in << ": " << r.error << "\n";
      return 1;
    }
    while (!waiting.empty()) integrate_front();

    std::vector<dozer_msgs::msg::MapTile> tiles;
    pipeline.take_tiles(tiles, encode);
    dozer::mcap::WriterOptions wo;
    wo.library = std::string("dozer-remap ") + DOZER_VERSION;
    dozer::mcap::Writer w(out, wo);
    const uint16_t schema = tile_schema.name.empty() ? 0 : w.add_schema(tile_schema.name, tile_schema.encoding, tile_schema.data);
    const uint16_t channel =
        w.add_channel(schema, "/dozer/map/tiles", "cdr",
                      {{"dds_type", "dozer_msgs::msg::dds_::MapTile_"}, {"dds_topic", "rt/dozer/map/tiles"}, {"keyed", "true"}});
    uint32_t seq = 0;
    for (auto& t : tiles) {
      const auto bytes = serialize(t);
      const uint64_t ns = static_cast<uint64_t>(std::llround(stamp_s(t.stamp()) * 1e9));
      w.write({channel, seq++, ns, ns, bytes});
    }
    w.close();
    std::cout << "{\"recording\":\"" << in << "\",\"out\":\"" << out << "\",\"states\":" << states
              << ",\"frames\":" << frames << ",\"integrated\":" << integrated << ",\"refused\":" << refused
              << ",\"undecodable\":" << bad << ",\"tiles\":" << tiles.size() << "}\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "dozer-remap: " << e.what() << "\n";
    return 2;
  }
}
