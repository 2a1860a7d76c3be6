// MCAP recording and replay over the real system (issue 14 items 2 and 3, label integration).
// In a private network namespace: dozer-mapping, dozer-control and dozer-sim (gentle pass, real
// time) run while two `dozer-spy record` processes record every topic; one ends by itself
// (--duration), the other is killed with SIGKILL mid-run. Then:
//  * the finished file is read by node with @mcap/core (indexed: summary, CRCs, chunk and
//    message indexes), its schemas parsed by @foxglove/ros2idl-parser and one PointCloud2 and one
//    ControlStatus decoded by @foxglove/rosmsg2-serialization, compared field by field with what
//    the generated Fast DDS types decode from the same bytes; topics and counts must be the
//    recorder's own;
//  * the killed file is read by node's streaming reader (no summary) and by dozer::mcap: the same
//    messages, every channel's sequence without a gap (its chunks are lz4, the other file's zstd);
//  * dozer-remap runs the in-process mapper on the recording offline: the same map again;
//  * in a second namespace a fresh dozer-mapping is fed the recorded lidar clouds and vehicle
//    states by `dozer-spy play`; its tiles (recorded by a third recorder, stopped with SIGTERM)
//    are compared with the original run's tiles (tolerance: see ReplayedMapMatchesTheOriginal).
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "dozer/maptile/msg.hpp"
#include "dozer/mcap/mcap.hpp"
#include "dozer_itest.hpp"
#include "dozer_msgs/msg/ControlStatusPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "json.hpp"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;
namespace fs = std::filesystem;

const std::string kNodeModules = std::string(DOZER_BINARY_DIR) + "/node-mcap";
const std::string kChecker = source_path("tests/integration_record/node/check_mcap.mjs");

template <typename PubSubType>
bool deserialize(std::span<const uint8_t> bytes, typename PubSubType::type& out) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<uint32_t>(bytes.size());
  PubSubType type;
  return type.deserialize(&payload, &out);
}

// The recorder's closing JSON line.
std::optional<JsonValue> recorder_summary(const Process& p) {
  for (const auto& line : p.lines()) {
    if (line.stream == Stream::kStdout && line.text.rfind("{\"files\"", 0) == 0) return parse_json(line.text);
  }
  return std::nullopt;
}

struct Tiles {
  std::map<std::pair<int, int>, dozer_msgs::msg::MapTile> last;  // newest revision per key
};

Tiles read_tiles(const std::string& file) {
  Tiles t;
  std::map<uint16_t, std::string> topics;
  mcap::ReadVisitor v;
  v.channel = [&](const mcap::Channel& c) { topics[c.id] = c.topic; };
  v.message = [&](const mcap::Message& m) {
    if (topics[m.channel_id] != "/dozer/map/tiles") return;
    dozer_msgs::msg::MapTile tile;
    ASSERT_TRUE(deserialize<dozer_msgs::msg::MapTilePubSubType>(m.data, tile));
    auto& slot = t.last[{tile.tile_ix(), tile.tile_iy()}];
    if (tile.revision() >= slot.revision()) slot = tile;
  };
  const auto r = mcap::read_file(file, v);
  EXPECT_TRUE(r.ok) << file << ": " << r.error;
  return t;
}

std::string json_number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

class McapRecording : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dozer_record_itest_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // npm packages (the independent reader): installed once into the build tree.
    const auto setup = run_command({"/bin/sh", source_path("tests/integration_record/node/setup.sh"), kNodeModules},
                                   milliseconds(300000));
    npm_ok_ = setup.ok();
    if (!npm_ok_) std::cerr << "npm setup failed:\n" << setup.out << setup.err << "\n";
    record_run();
  }

  // The original run: services, two recorders, the sim; one recorder killed at ~10 s.
  static void record_run() {
    NetNamespace ns("rec");
    const std::string store = (dir_ / "store_original").string();
    Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=" + store}), in_namespace(ns));
    ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(10000)));
    Process control("dozer-control", service_command(kControl), in_namespace(ns));
    ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(10000)));
    Process recorder("record", {binary("dozer-spy"), "record", "--out", (dir_ / "run.mcap").string(),
                                "--duration", "22", "--chunk-duration", "0.5"},
                     in_namespace(ns));
    Process killed("record-killed", {binary("dozer-spy"), "record", "--out", (dir_ / "killed.mcap").string(),
                                     "--chunk-duration", "0.5", "--compression", "lz4"},
                   in_namespace(ns));
    std::this_thread::sleep_for(milliseconds(2500));  // the recorders have the services' topics
    Process sim("dozer-sim",
                {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
                 source_path("config/scenarios/gentle.yaml"), "--duration", "40"},
                in_namespace(ns));
    std::this_thread::sleep_for(milliseconds(9000));
    killed.kill_hard();
    const auto end = recorder.wait_exit(milliseconds(30000));
    ASSERT_TRUE(end.has_value() && end->exited && end->exit_code == 0)
        << (end ? end->describe() : "recorder still running") << recorder.text();
    recorder.wait_drained(milliseconds(1000));
    summary_ = recorder_summary(recorder);
    ASSERT_TRUE(summary_.has_value()) << recorder.text();
    std::cout << "recorder: " << recorder.text(Stream::kStdout) << "\n";
  }

  static inline fs::path dir_;
  static inline bool npm_ok_ = false;
  static inline std::optional<JsonValue> summary_;
};

void check_finished_file(const fs::path& dir, bool npm_ok, const std::optional<JsonValue>& summary) {
  ASSERT_TRUE(npm_ok) << "npm install of tests/integration_record/node/package.json failed";
  ASSERT_TRUE(summary.has_value());
  const std::string file = (dir / "run.mcap").string();
  const JsonValue* topics = summary->find("topics");
  ASSERT_NE(topics, nullptr);
  for (const char* t : {"/dozer/lidar/points", "/dozer/map/tiles", "/dozer/state/vehicle",
                        "/dozer/control/status", "/dozer/health", "/dozer/reference/nominal_path"}) {
    ASSERT_NE(topics->find(t), nullptr) << t << " not recorded";
    EXPECT_GT(topics->find(t)->find("messages")->number, 0.0) << t;
  }

  // What the generated types decode from the recorded bytes: the first cloud, a status in AUTO.
  std::map<uint16_t, std::string> channel_topic;
  std::optional<sensor_msgs::msg::PointCloud2> cloud;
  uint32_t cloud_seq = 0;
  std::optional<dozer_msgs::msg::ControlStatus> status;
  uint32_t status_seq = 0;
  mcap::ReadVisitor v;
  v.channel = [&](const mcap::Channel& c) { channel_topic[c.id] = c.topic; };
  v.message = [&](const mcap::Message& m) {
    const std::string& topic = channel_topic[m.channel_id];
    if (topic == "/dozer/lidar/points" && !cloud) {
      // The bytes as Fast DDS 2.9 wrote them: CDR_LE (00 01), options 0, then the Header; no
      // DHEADER (PointCloud2 is @final-less plain, and @appendable dozer types look the same).
      ASSERT_GE(m.data.size(), 8u);
      EXPECT_EQ(m.data[0], 0x00);
      EXPECT_EQ(m.data[1], 0x01) << "encapsulation CDR_LE (XCDR1)";
      sensor_msgs::msg::PointCloud2 c;
      ASSERT_TRUE(deserialize<sensor_msgs::msg::PointCloud2PubSubType>(m.data, c));
      cloud = c;
      cloud_seq = m.sequence;
    }
    // The first status in AUTO (the operator engages ≈ 6 s into the pass): non-zero c_L, z_d.
    if (topic == "/dozer/control/status" && (!status || status->mode() < 2)) {
      EXPECT_EQ(m.data[1], 0x01) << "ControlStatus (@appendable) is CDR_LE too, not a D_CDR2 kind";
      dozer_msgs::msg::ControlStatus s;
      ASSERT_TRUE(deserialize<dozer_msgs::msg::ControlStatusPubSubType>(m.data, s));
      if (!status || s.mode() == 2 || s.mode() == 3) {
        status = s;
        status_seq = m.sequence;
      }
    }
  };
  const auto own = mcap::read_file(file, v);
  ASSERT_TRUE(own.ok && own.has_summary && own.summary_crc_ok && own.data_crc_ok) << own.error;
  ASSERT_TRUE(cloud.has_value());
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(status->mode() == 2 || status->mode() == 3) << "no ControlStatus in AUTO was recorded";
  ASSERT_FALSE(cloud->data().empty());

  std::string expect = "{\"topics\":{";
  std::string schemas = "\"schemas\":{";
  bool first = true;
  for (const auto& [name, t] : topics->object) {
    expect += std::string(first ? "" : ",") + "\"" + name + "\":" + json_number(t.find("messages")->number);
    schemas += std::string(first ? "" : ",") + "\"" + name + "\":\"" + t.find("schema")->string + "\"";
    first = false;
  }
  std::string fields;
  for (const auto& f : cloud->fields()) fields += (fields.empty() ? "" : ",") + f.name();
  float x0 = 0;
  for (const auto& f : cloud->fields()) {
    if (f.name() == "x") std::memcpy(&x0, cloud->data().data() + f.offset(), sizeof x0);
  }
  expect += "}," + schemas + "},\"cloud\":{\"topic\":\"/dozer/lidar/points\",\"sequence\":" +
            std::to_string(cloud_seq) + ",\"width\":" + std::to_string(cloud->width()) +
            ",\"height\":" + std::to_string(cloud->height()) + ",\"point_step\":" + std::to_string(cloud->point_step()) +
            ",\"row_step\":" + std::to_string(cloud->row_step()) + ",\"is_bigendian\":" +
            (cloud->is_bigendian() ? "true" : "false") + ",\"is_dense\":" + (cloud->is_dense() ? "true" : "false") +
            ",\"frame_id\":\"" + cloud->header().frame_id() + "\",\"data_length\":" +
            std::to_string(cloud->data().size()) + ",\"fields\":\"" + fields + "\",\"first_x\":" + json_number(static_cast<double>(x0)) +
            "},\"status\":{\"topic\":\"/dozer/control/status\",\"sequence\":" + std::to_string(status_seq) +
            ",\"cycle\":" + std::to_string(status->cycle()) + ",\"mode\":" + std::to_string(status->mode()) +
            ",\"subtask\":" + std::to_string(status->subtask()) + ",\"fault_flags\":" +
            std::to_string(status->fault_flags()) + ",\"feedforward_enabled\":" +
            (status->feedforward_enabled() ? "true" : "false") + ",\"c_L_raw\":" + json_number(static_cast<double>(status->c_L_raw())) +
            ",\"z_d\":" + json_number(status->z_d()) + ",\"distance\":" + json_number(status->distance()) +
            ",\"valve_command\":" + json_number(static_cast<double>(status->valve_command())) + "}}";
  const std::string expect_file = (dir / "expect.json").string();
  std::ofstream(expect_file) << expect;

  const auto node = run_command({"node", kChecker, kNodeModules, file, expect_file}, milliseconds(60000));
  std::cout << node.out << node.err;
  EXPECT_TRUE(node.ok()) << node.status.describe();
  EXPECT_EQ(node.out.find("FAIL"), std::string::npos);
  EXPECT_NE(node.out.find("PointCloud2 #"), std::string::npos);
  EXPECT_NE(node.out.find("ControlStatus #"), std::string::npos);
  std::cout << "file " << fs::file_size(file) << " B, " << own.messages << " messages, " << own.chunks << " chunks\n";
}

void check_killed_file(const fs::path& dir, bool npm_ok) {
  ASSERT_TRUE(npm_ok);
  const std::string file = (dir / "killed.mcap").string();
  ASSERT_TRUE(fs::exists(file));
  std::map<uint16_t, std::string> channel_topic;
  std::map<std::string, uint64_t> counts;
  mcap::ReadVisitor v;
  v.channel = [&](const mcap::Channel& c) { channel_topic[c.id] = c.topic; counts[c.topic] += 0; };
  v.message = [&](const mcap::Message& m) { ++counts[channel_topic[m.channel_id]]; };
  const auto own = mcap::read_file(file, v);
  ASSERT_TRUE(own.ok) << own.error;
  EXPECT_TRUE(own.truncated);
  EXPECT_FALSE(own.has_summary);
  EXPECT_GE(own.chunks, 5u) << "chunks are written every 0.5 s";
  ASSERT_GT(counts["/dozer/lidar/points"], 0u);

  const auto node = run_command({"node", kChecker, kNodeModules, file, "--lenient"}, milliseconds(60000));
  std::cout << node.out << node.err;
  ASSERT_TRUE(node.ok()) << node.status.describe();
  const auto last = node.out.rfind("{\"topics\"");
  ASSERT_NE(last, std::string::npos);
  const auto parsed = parse_json(node.out.substr(last));
  ASSERT_TRUE(parsed.has_value());
  for (const auto& [topic, n] : counts) {
    const JsonValue* got = parsed->find("topics")->find(topic);
    ASSERT_NE(got, nullptr) << topic;
    EXPECT_EQ(static_cast<uint64_t>(got->number), n) << topic << ": the streaming reader and ours disagree";
  }
}

// Compared per cell over the tiles' last revisions. A replay is the same input in the same
// order, but not bit-identical: best-effort clouds can be lost on either run, the recorders
// start ~1 s after the first frames may have been mapped (all while parked, of ground the later
// frames see again) and the pose interpolation pairs each frame with the states that arrived
// within pose_wait. Hence: ≥ 95 % of the originally observed cells observed again, and the
// elevations of cells observed in both agree within 2 cm for ≥ 95 % of them and 1 cm median.
void expect_same_map(const Tiles& original, const Tiles& replayed, const std::string& label) {
  ASSERT_GT(original.last.size(), 3u);
  uint64_t observed = 0, again = 0;
  std::vector<double> dz;
  for (const auto& [key, tile] : original.last) {
    maptile::TileLayers a, b;
    ASSERT_EQ(maptile::from_msg(tile, a).error, maptile::Error::kNone);
    const auto it = replayed.last.find(key);
    const bool have = it != replayed.last.end() && maptile::from_msg(it->second, b).error == maptile::Error::kNone;
    for (std::size_t i = 0; i < a.cells(); ++i) {
      if (std::isnan(a.z[i])) continue;
      ++observed;
      if (!have || std::isnan(b.z[i])) continue;
      ++again;
      dz.push_back(std::abs(static_cast<double>(a.z[i]) - static_cast<double>(b.z[i])));
    }
  }
  ASSERT_GT(observed, 100u);
  std::sort(dz.begin(), dz.end());
  const double coverage = static_cast<double>(again) / static_cast<double>(observed);
  const double median = dz.empty() ? 1.0 : dz[dz.size() / 2];
  const double p95 = dz.empty() ? 1.0 : dz[dz.size() * 95 / 100];
  std::cout << label << ": " << original.last.size() << " tiles originally, " << replayed.last.size()
            << " now; cells observed " << observed << ", again " << again << " (" << coverage * 100
            << " %), |dz| median " << median << " m, p95 " << p95 << " m\n";
  EXPECT_GE(coverage, 0.95) << label;
  EXPECT_LE(median, 0.01) << label;
  EXPECT_LE(p95, 0.02) << label;
}

void check_replay(const fs::path& dir) {
  const std::string file = (dir / "run.mcap").string();
  const std::string replay_tiles = (dir / "replay_tiles.mcap").string();
  {
    NetNamespace ns("play");
    const std::string store = (dir / "store_replay").string();
    Process mapping("dozer-mapping", service_command(kMapping, {"--set", "store.directory=" + store}), in_namespace(ns));
    ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(10000)));
    Process tiles("record-tiles", {binary("dozer-spy"), "record", "/dozer/map/tiles", "--out", replay_tiles},
                  in_namespace(ns));
    std::this_thread::sleep_for(milliseconds(2000));
    Process play("play", {binary("dozer-spy"), "play", file, "--topics", "/dozer/lidar/points",
                          "/dozer/state/vehicle"},
                 in_namespace(ns));
    const auto played = play.wait_exit(milliseconds(40000));
    ASSERT_TRUE(played && played->exited && played->exit_code == 0) << (played ? played->describe() : "running");
    play.wait_drained(milliseconds(1000));
    std::cout << "play: " << play.text() << "\n";
    std::this_thread::sleep_for(milliseconds(2000));  // the last changed tiles (0.5 s timer)
    const auto stopped = tiles.stop(milliseconds(5000));  // SIGTERM: the recorder closes its file
    EXPECT_TRUE(stopped.exited && stopped.exit_code == 0) << stopped.describe();
  }
  const auto summary = mcap::read_file(replay_tiles, {});
  ASSERT_TRUE(summary.ok && summary.has_summary) << "SIGTERM must leave a finished file: " << summary.error;

  expect_same_map(read_tiles(file), read_tiles(replay_tiles), "replay");
}

// The in-process mapper on the recording, offline (dozer-remap): the same map.
void check_remap(const fs::path& dir) {
  const std::string out = (dir / "remap.mcap").string();
  const auto r = run_command({binary("dozer-remap"), (dir / "run.mcap").string(), "--out", out, "--config",
                              source_path("config/mapping.yaml")},
                             milliseconds(60000), SpawnOptions{"", minimal_environment(), DOZER_SOURCE_DIR});
  std::cout << "remap: " << r.out << r.err;
  ASSERT_TRUE(r.ok()) << r.status.describe();
  const auto v = parse_json(r.out);
  ASSERT_TRUE(v.has_value()) << r.out;
  EXPECT_GT(v->find("integrated")->number, 100.0);
  EXPECT_EQ(v->find("undecodable")->number, 0.0);
  expect_same_map(read_tiles((dir / "run.mcap").string()), read_tiles(out), "remap");
}

// One test: the recording is made once (≈ 35 s) and read three ways.
TEST_F(McapRecording, RecordKillReadWithFoxglovesReaderAndReplayIntoMapping) {
  ASSERT_TRUE(summary_.has_value()) << "the original run was not recorded";
  {
    SCOPED_TRACE("finished file, indexed reader");
    check_finished_file(dir_, npm_ok_, summary_);
  }
  {
    SCOPED_TRACE("killed recorder, streaming reader");
    check_killed_file(dir_, npm_ok_);
  }
  {
    SCOPED_TRACE("replay into a fresh dozer-mapping");
    check_replay(dir_);
  }
  {
    SCOPED_TRACE("the in-process mapper on the recording (dozer-remap)");
    check_remap(dir_);
  }
  if (!HasFailure()) fs::remove_all(dir_);  // kept for a look when something failed
}

}  // namespace
}  // namespace dozer::itest
