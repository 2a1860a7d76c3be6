// Interop with Cyclone DDS (issue 14 item 1, label interop). Two Cyclone DDS 0.10 programs built
// from the project's IDL with Debian's idlc (cyclone_listen.c, cyclone_cloud.c) and a real
// dozer-mapping share one private network namespace; Cyclone is confined to its loopback with
// multicast off (cyclone.xml below), dozer uses deploy/fastdds/loopback.xml.
//
// Asserted:
//  * Cyclone discovers dozer-mapping's endpoints and logs no invalid discovery data (the
//    `pid 75 (TYPE_INFORMATION) invalid` of Fast DDS 2.9's type information before the fix);
//  * Cyclone writers of a foreign cloud (best effort and reliable, point_step 16 and 32, NaN
//    points, frame "s") and of VehicleStates fill dozer-mapping's map at the height sent: the
//    tiles Cyclone receives, decoded with common/maptile, have that height where the cloud fell;
//  * every tile Cyclone receives has a correct CRC-32C (computed on the Cyclone side) and the
//    revisions of each tile increase; the nominal paths arrive with increasing seq in frame I,
//    valid and at the height of each case's ground;
//  * dozer-mapping's Health (decoded by dozer-spy from its compiled-in types) counts the frames
//    integrated, the NaN points dropped and no frame refused for its frame_id.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "dozer/maptile/codec.hpp"
#include "dozer_itest.hpp"
#include "json.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;
namespace fs = std::filesystem;

// Cyclone DDS on the namespace's loopback only, no multicast: discovery unicast to 127.0.0.1,
// where dozer's participants (participant ids 0..31, as loopback.xml probes) listen; Cyclone
// probes the same range. Warnings (e.g. invalid discovery data) go to stderr.
constexpr const char* kCycloneConfig = R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
    <Tracing><Verbosity>warning</Verbosity><OutputFile>stderr</OutputFile></Tracing>
  </Domain>
</CycloneDDS>
)";

struct Case {
  const char* reliability;
  int point_step;
  double height;  // [m] of the ground in I
  double y0;      // [m] V's y in I: each case maps its own strip
};
constexpr Case kCases[] = {
    {"best_effort", 16, 0.30, 0.0},
    {"reliable", 16, 0.55, 15.0},
    {"best_effort", 32, 0.80, 30.0},
    {"reliable", 32, 1.05, 45.0},
};

struct TileLine {
  int ix = 0, iy = 0;
  unsigned long epoch = 0;
  unsigned long long revision = 0;
  unsigned encoding = 0, bytes = 0;
  std::uint32_t checksum = 0;
  int crc_ok = 0;
  double origin_x = 0, origin_y = 0, resolution = 0;
  unsigned cells_x = 0, cells_y = 0;
};

struct PathLine {
  unsigned long long seq = 0;
  int valid = 0;
  unsigned segments = 0;
  double start_z = 0, g0 = 0;
  std::string frame_id;
  std::string invalid_reason;  // "-" when valid
};

std::vector<std::uint8_t> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// dozer-mapping's newest Health counters, decoded by dozer-spy (compiled-in type).
std::map<std::string, double> mapping_counters(const NetNamespace& ns) {
  Process spy("health-spy", {binary("dozer-spy"), "echo", "rt/dozer/health", "--count", "6", "--timeout", "6"},
              in_namespace(ns));
  EXPECT_TRUE(spy.wait_exit(milliseconds(12000)).has_value());
  spy.wait_drained(milliseconds(1000));
  std::map<std::string, double> out;
  double uptime = -1;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout) continue;
    const auto v = parse_json(line.text);
    const JsonValue* data = v ? v->find("data") : nullptr;
    if (data == nullptr || data->find("service") == nullptr || data->find("service")->string != "dozer-mapping") {
      continue;
    }
    if (data->find("uptime_s")->number < uptime) continue;
    uptime = data->find("uptime_s")->number;
    out.clear();
    for (const auto& c : data->find("counters")->array) out[c.find("name")->string] = c.find("value")->number;
  }
  return out;
}

TEST(Interop, CycloneReadsTilesAndPathsAndItsCloudsFillTheMap) {
  NetNamespace ns("interop");
  const fs::path dir = fs::temp_directory_path() / ("dozer_interop_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "tiles");
  std::ofstream(dir / "cyclone.xml") << kCycloneConfig;
  const auto cyclone_env = in_namespace(ns, {"CYCLONEDDS_URI=file://" + (dir / "cyclone.xml").string()});

  Process mapping("dozer-mapping", service_command(kMapping), in_namespace(ns));
  ASSERT_TRUE(mapping.wait_for_line(std::regex("started"), milliseconds(10000)));
  Process listen("cyclone-listen", {CYCLONE_LISTEN, "90", (dir / "tiles").string()}, cyclone_env);
  ASSERT_TRUE(listen.wait_for_line(std::regex("^listening"), milliseconds(5000)));

  for (const Case& c : kCases) {
    const std::string label = std::string("cyclone-cloud ") + c.reliability + " " + std::to_string(c.point_step);
    std::ostringstream height, y0;
    height << c.height;
    y0 << c.y0;
    Process cloud(label, {CYCLONE_CLOUD, c.reliability, std::to_string(c.point_step), height.str(), "0", y0.str(), "3"},
                  cyclone_env);
    const auto end = cloud.wait_exit(milliseconds(20000));
    ASSERT_TRUE(end.has_value()) << label << " did not end";
    EXPECT_TRUE(end->exited && end->exit_code == 0) << label << ": " << end->describe();
    cloud.wait_drained(milliseconds(1000));
    EXPECT_EQ(cloud.text(Stream::kStderr).find("invalid"), std::string::npos) << cloud.text(Stream::kStderr);
    std::cout << label << ": " << cloud.text(Stream::kStdout) << "\n";
  }
  // Tiles are published every 0.5 s, paths every 1 s: 3 s for the last ones to arrive.
  std::this_thread::sleep_for(milliseconds(3000));
  const auto counters = mapping_counters(ns);
  listen.stop(milliseconds(2000));
  listen.wait_drained(milliseconds(1000));
  EXPECT_EQ(listen.text(Stream::kStderr).find("invalid"), std::string::npos) << listen.text(Stream::kStderr);

  // Tiles: CRC, revisions, and the newest revision of each.
  std::map<std::pair<int, int>, TileLine> newest;
  std::vector<PathLine> paths;
  std::size_t tile_samples = 0;
  for (const auto& line : listen.lines()) {
    if (line.stream != Stream::kStdout) continue;
    std::istringstream in(line.text);
    std::string kind;
    in >> kind;
    if (kind == "tile") {
      TileLine t;
      in >> t.ix >> t.iy >> t.epoch >> t.revision >> t.encoding >> t.bytes >> t.checksum >> t.crc_ok >> t.origin_x >>
          t.origin_y >> t.resolution >> t.cells_x >> t.cells_y;
      ASSERT_FALSE(in.fail()) << line.text;
      ++tile_samples;
      EXPECT_EQ(t.crc_ok, 1) << "CRC-32C of tile (" << t.ix << ", " << t.iy << ") revision " << t.revision;
      auto [it, fresh] = newest.try_emplace({t.ix, t.iy}, t);
      if (!fresh) {
        EXPECT_GT(t.revision, it->second.revision) << "tile (" << t.ix << ", " << t.iy << ") revisions increase";
        EXPECT_EQ(t.epoch, it->second.epoch);
        it->second = t;
      }
    } else if (kind == "path") {
      PathLine p;
      in >> p.seq >> p.valid >> p.segments >> p.start_z >> p.g0 >> p.frame_id;
      ASSERT_FALSE(in.fail()) << line.text;
      std::getline(in >> std::ws, p.invalid_reason);
      if (!paths.empty()) {
        EXPECT_GT(p.seq, paths.back().seq) << "path seq increases";
      }
      EXPECT_EQ(p.frame_id, "I");
      paths.push_back(p);
    }
  }
  std::cout << "Cyclone received " << tile_samples << " tile samples of " << newest.size() << " tiles, "
            << paths.size() << " paths\n";
  for (const auto& p : paths) {
    std::cout << "  path seq " << p.seq << (p.valid ? " valid" : " invalid") << " segments " << p.segments
              << " start_z " << p.start_z << " (" << p.invalid_reason << ")\n";
  }
  ASSERT_FALSE(newest.empty()) << "Cyclone received no tile";
  EXPECT_GE(paths.size(), 5U) << "nominal paths at 1 Hz over the run";

  // Decode the newest revision of every tile; each case's strip must be at its height.
  struct Strip {
    std::vector<float> z;
  };
  std::vector<Strip> strips(std::size(kCases));
  for (const auto& [key, t] : newest) {
    const auto data = read_file(dir / "tiles" /
                                ("tile_" + std::to_string(t.ix) + "_" + std::to_string(t.iy) + "_" +
                                 std::to_string(t.revision) + ".bin"));
    ASSERT_EQ(data.size(), t.bytes);
    maptile::TileLayers layers;
    const auto r = maptile::decode(data, t.checksum, layers, static_cast<std::uint16_t>(t.cells_x),
                                   static_cast<std::uint16_t>(t.cells_y));
    ASSERT_TRUE(r) << "tile (" << t.ix << ", " << t.iy << "): " << r.detail;
    for (unsigned iy = 0; iy < t.cells_y; ++iy) {
      for (unsigned ix = 0; ix < t.cells_x; ++ix) {
        const float z = layers.z[iy * t.cells_x + ix];
        if (std::isnan(z)) continue;
        const double x = t.origin_x + (ix + 0.5) * t.resolution, y = t.origin_y + (iy + 0.5) * t.resolution;
        for (std::size_t k = 0; k < std::size(kCases); ++k) {
          // Inside the strip the cloud covers (x 3..12 m, y0 ± 2 m), away from its edges.
          if (x > 3.5 && x < 11.5 && std::abs(y - kCases[k].y0) < 1.5) strips[k].z.push_back(z);
        }
      }
    }
  }
  for (std::size_t k = 0; k < std::size(kCases); ++k) {
    auto& z = strips[k].z;
    const Case& c = kCases[k];
    // The strip has 40 × 15 cells of 0.2 m; most are observed from 0.1 m point spacing.
    EXPECT_GE(z.size(), 400U) << c.reliability << " " << c.point_step << ": cells observed";
    if (z.empty()) continue;
    std::sort(z.begin(), z.end());
    const double median = static_cast<double>(z[z.size() / 2]);
    std::cout << c.reliability << " point_step " << c.point_step << ": " << z.size() << " cells, median z "
              << median << " m (sent " << c.height << "), range [" << z.front() << ", " << z.back() << "]\n";
    EXPECT_NEAR(median, c.height, 0.02) << c.reliability << " " << c.point_step;
    EXPECT_NEAR(z.front(), c.height, 0.05);
    EXPECT_NEAR(z.back(), c.height, 0.05);
  }

  // Nominal paths fitted on Cyclone's clouds: while each case runs, a valid path at its height
  // (e is 2.5 m ahead of V, the cloud covers 3..12 m ahead, d_L is 8 m).
  for (const Case& c : kCases) {
    const bool seen = std::any_of(paths.begin(), paths.end(), [&](const PathLine& p) {
      return p.valid != 0 && p.segments > 0 && std::abs(p.g0 - c.height) < 0.03;
    });
    EXPECT_TRUE(seen) << "no valid nominal path at " << c.height << " m (" << c.reliability << " " << c.point_step << ")";
  }

  // dozer-mapping's own account (Health over DDS, decoded by dozer-spy).
  ASSERT_FALSE(counters.empty()) << "dozer-mapping's Health not decoded by dozer-spy";
  for (const auto& [name, value] : counters) std::cout << "  " << name << " " << value << "\n";
  EXPECT_GE(counters.at("frames_integrated"), 4 * 20.0) << "4 clouds × 3 s at 10 Hz, most of them integrated";
  EXPECT_EQ(counters.at("frames_refused_frame_id"), 0.0);
  EXPECT_GT(counters.at("rejected_not_finite"), 0.0) << "the NaN points are counted and dropped";
  EXPECT_GT(counters.at("cells_updated"), 0.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::itest
