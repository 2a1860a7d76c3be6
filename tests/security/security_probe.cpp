// security_probe: one DDS participant for tests/security/attack_test.cpp, built against dozer's
// generated types and profiles like any second program on the machine link. Its identity is the
// environment's (DOZER_FASTDDS_PROFILE: machine.xml = no certificate at all; machine-secure.xml
// with DOZER_SECURITY_DIR / DOZER_SECURITY_IDENTITY = that identity's certificate, key and
// permissions).
//
//   security_probe forge SECONDS [operator]
//                                  try to create writers of rt/dozer/operator/command,
//                                  rt/dozer/map/tiles and rt/dozer/reference/nominal_path and
//                                  publish on each at 10 Hz for SECONDS: an engage command
//                                  (seq + 1, stamp now), a 64 × 64 raw tile and a one-segment
//                                  path, each carrying the markers below ("operator": the
//                                  command writer only, as an operator station has)
//   security_probe listen SECONDS  readers of the tiles and paths; prints each marked sample's
//                                  delivery time (receive − source stamp, same host clock)
// Prints "writer TOPIC created" or "writer TOPIC refused: WHY", "matched TOPIC N" once a second
// and at the end "RESULT {...}" (JSON). Exit 0 unless the arguments are wrong (2) or the
// participant could not be created (3: e.g. a certificate the profile names is missing).
//
// Markers (what tests/security look for in a capture of the link): the tile's data bytes are
// kTileMarker repeated, its origin_x is kOriginX; the path's invalid_reason is kPathMarker and
// its first segment's g0 is kPathG0.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "security_markers.hpp"

namespace {

namespace msg = dozer_msgs::msg;
using namespace dozer::security_test;

template <typename W>
std::unique_ptr<W> try_writer(dozer::dds::Participant& p, const char* topic, const char* qos) {
  try {
    auto w = std::make_unique<W>(p, topic, qos);
    std::printf("writer %s created\n", topic);
    return w;
  } catch (const std::exception& e) {
    std::printf("writer %s refused: %s\n", topic, e.what());
    return nullptr;
  }
}

msg::MapTile marker_tile(std::uint64_t revision) {
  msg::MapTile t;
  t.tile_ix(0);
  t.tile_iy(0);
  t.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
  t.map_epoch(1);
  t.revision(revision);
  t.resolution(0.2F);
  t.cells_x(64);
  t.cells_y(64);
  t.origin_x(kOriginX);
  t.origin_y(0.0);
  t.encoding(0);
  std::vector<std::uint8_t> data(64 * 64 * 3 * 4);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(kTileMarker[i % kTileMarkerLen]);
  t.data(std::move(data));
  t.checksum(0);
  return t;
}

msg::NominalPath marker_path(std::uint64_t seq) {
  msg::NominalPath p;
  p.header().stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
  p.header().frame_id("I");
  p.seq(seq);
  msg::PathSegment s;
  s.s0(0.0);
  s.g0(kPathG0);
  p.segments({s});
  p.s_end(5.0);
  p.valid(false);
  p.invalid_reason(kPathMarker);
  return p;
}

double since_stamp_ms(const builtin_interfaces::msg::Time& t) {
  const std::int64_t ns = static_cast<std::int64_t>(t.sec()) * 1000000000LL + t.nanosec();
  return static_cast<double>(dozer::dds::now_ns() - ns) / 1e6;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const std::string mode = argc >= 2 ? argv[1] : "";
  const double seconds = argc >= 3 ? std::atof(argv[2]) : 0.0;
  const bool operator_only = argc >= 4 && std::string(argv[3]) == "operator";
  if ((mode != "forge" && mode != "listen") || !(seconds > 0.0 && seconds <= 600.0)) {
    std::fprintf(stderr, "usage: security_probe forge|listen SECONDS [operator]\n");
    return 2;
  }
  std::unique_ptr<dozer::dds::Participant> participant;
  try {
    dozer::dds::ParticipantOptions po;
    po.name = "security_probe";
    participant = std::make_unique<dozer::dds::Participant>(po);
  } catch (const std::exception& e) {
    std::printf("participant refused: %s\n", e.what());
    std::printf("RESULT {\"participant\": false}\n");
    return 3;
  }
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  const auto period = std::chrono::milliseconds(100);

  if (mode == "forge") {
    auto op = try_writer<dozer::dds::Writer<msg::OperatorCommandPubSubType>>(*participant, kOperatorTopic,
                                                                              "operator_command");
    std::unique_ptr<dozer::dds::Writer<msg::MapTilePubSubType>> tiles;
    std::unique_ptr<dozer::dds::Writer<msg::NominalPathPubSubType>> paths;
    if (!operator_only) {
      tiles = try_writer<dozer::dds::Writer<msg::MapTilePubSubType>>(*participant, kTileTopic, "map_tiles");
      paths = try_writer<dozer::dds::Writer<msg::NominalPathPubSubType>>(*participant, kPathTopic, "nominal_path");
    }
    std::uint64_t n = 0, written = 0;
    int max_matched[3] = {0, 0, 0};
    auto next = std::chrono::steady_clock::now();
    auto next_report = next + std::chrono::seconds(1);
    while (std::chrono::steady_clock::now() < t_end) {  // bounded by SECONDS
      ++n;
      if (op) {
        msg::OperatorCommand c;
        c.stamp(dozer::dds::to_msg(dozer::dds::now_ns()));
        c.seq(n);
        c.engage(true);
        c.target_c_Ld(0.55F);
        c.feedforward(true);
        written += op->write(c) ? 1 : 0;
        max_matched[0] = std::max(max_matched[0], op->matched());
      }
      if (tiles) {
        written += tiles->write(marker_tile(n)) ? 1 : 0;
        max_matched[1] = std::max(max_matched[1], tiles->matched());
      }
      if (paths) {
        written += paths->write(marker_path(n)) ? 1 : 0;
        max_matched[2] = std::max(max_matched[2], paths->matched());
      }
      next += period;
      std::this_thread::sleep_until(next);
      if (std::chrono::steady_clock::now() >= next_report) {
        next_report += std::chrono::seconds(1);
        std::printf("matched operator %d tiles %d paths %d, written %llu\n", op ? op->matched() : -1,
                    tiles ? tiles->matched() : -1, paths ? paths->matched() : -1,
                    static_cast<unsigned long long>(written));
      }
    }
    std::printf(
        "RESULT {\"participant\": true, \"writers\": {\"operator\": %s, \"tiles\": %s, \"paths\": %s}, "
        "\"max_matched\": {\"operator\": %d, \"tiles\": %d, \"paths\": %d}, \"written\": %llu}\n",
        op ? "true" : "false", tiles ? "true" : "false", paths ? "true" : "false", max_matched[0], max_matched[1],
        max_matched[2], static_cast<unsigned long long>(written));
    return 0;
  }

  dozer::dds::Reader<msg::MapTilePubSubType> tiles(*participant, kTileTopic, "map_tiles");
  dozer::dds::Reader<msg::NominalPathPubSubType> paths(*participant, kPathTopic, "nominal_path");
  std::vector<double> tile_ms, path_ms;
  while (std::chrono::steady_clock::now() < t_end) {
    msg::MapTile t;
    while (tiles.take(t)) {
      if (t.origin_x() == kOriginX) tile_ms.push_back(since_stamp_ms(t.stamp()));
    }
    msg::NominalPath p;
    while (paths.take(p)) {
      if (p.invalid_reason() == kPathMarker) path_ms.push_back(since_stamp_ms(p.header().stamp()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::printf(
      "RESULT {\"participant\": true, \"tiles\": %zu, \"paths\": %zu, \"tile_delivery_ms_p50\": %.3f, "
      "\"tile_delivery_ms_p99\": %.3f, \"path_delivery_ms_p50\": %.3f, \"path_delivery_ms_p99\": %.3f}\n",
      tile_ms.size(), path_ms.size(), percentile(tile_ms, 0.5), percentile(tile_ms, 0.99), percentile(path_ms, 0.5),
      percentile(path_ms, 0.99));
  return 0;
}
