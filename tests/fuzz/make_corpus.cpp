// Writes the seed corpora of the DDS, tile, store and config fuzz targets into
// tests/fuzz/corpus/<target>/ (the committed seeds are its output):
//   build/test-bin/fuzz_make_corpus tests/fuzz/corpus
// Each seed is a well-formed input the service accepts (so the fuzzer starts deep inside the
// decoders) or one of its near misses. The nmea, tunnel and can seeds are hand-written.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cdr.hpp"
#include "dozer/mapping/file_store.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/OperatorCommandPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "tiles.hpp"

namespace {

namespace fs = std::filesystem;
using dozer::fuzz::append_record;
using dozer::fuzz::kNow;
using dozer::fuzz::to_cdr;

fs::path root;

void write(const std::string& target, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(root / target);
  std::ofstream out(root / target / name, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::printf("%s/%s: %zu bytes\n", target.c_str(), name.c_str(), bytes.size());
}

std::vector<std::uint8_t> with_kind(std::uint8_t kind, const std::vector<std::uint8_t>& cdr) {
  std::vector<std::uint8_t> r{kind};
  r.insert(r.end(), cdr.begin(), cdr.end());
  return r;
}

builtin_interfaces::msg::Time stamp_at(double t) {
  builtin_interfaces::msg::Time s;
  s.sec(static_cast<std::int32_t>(std::floor(t)));
  s.nanosec(static_cast<std::uint32_t>((t - std::floor(t)) * 1e9));
  return s;
}

// Driving along +x at 1 m/s, localized, at time t [s Unix].
dozer_msgs::msg::VehicleState state_at(double t) {
  dozer_msgs::msg::VehicleState s;
  s.header().stamp(stamp_at(t));
  s.header().frame_id("I");
  s.seq(static_cast<std::uint64_t>(t * 100.0));
  s.pose_IV().position().x(t - 1.7e9);
  s.pose_IV().position().z(1.5);
  s.pose_IV().orientation().w(1.0);
  s.v_IV_I().x(1.0);
  for (int i = 0; i < 6; ++i) s.pose_covariance()[static_cast<std::size_t>(7 * i)] = 1e-4;
  s.pose_IE().orientation().w(1.0);
  s.speed_V(1.0);
  s.gnss_quality(dozer_msgs::msg::VehicleState_Constants::GNSS_RTK_FIXED);
  s.localization_status(dozer_msgs::msg::VehicleState_Constants::LOC_OK);
  return s;
}

// An unorganized cloud of n points on the ground ahead (sensor frame), fields x y z t (FLOAT32)
// or with a UINT32 `t` or an absolute FLOAT64 `timestamp`.
sensor_msgs::msg::PointCloud2 cloud_at(double t, std::uint32_t n, std::uint8_t time_type,
                                       const char* time_name) {
  using sensor_msgs::msg::PointField_Constants::FLOAT32;
  using sensor_msgs::msg::PointField_Constants::FLOAT64;
  sensor_msgs::msg::PointCloud2 m;
  m.header().stamp(stamp_at(t));
  m.header().frame_id("lidar");
  const std::uint32_t time_size = time_type == FLOAT64 ? 8 : 4;
  const char* names[4] = {"x", "y", "z", time_name};
  m.fields().resize(4);
  for (std::uint32_t i = 0; i < 4; ++i) {
    m.fields()[i].name(names[i]);
    m.fields()[i].offset(4 * i);
    m.fields()[i].datatype(i < 3 ? FLOAT32 : time_type);
    m.fields()[i].count(1);
  }
  m.height(1);
  m.width(n);
  m.point_step(12 + time_size);
  m.row_step(n * m.point_step());
  m.data().resize(static_cast<std::size_t>(m.row_step()));
  for (std::uint32_t k = 0; k < n; ++k) {
    std::uint8_t* p = m.data().data() + static_cast<std::size_t>(k) * m.point_step();
    const float xyz[3] = {4.0F + 0.25F * static_cast<float>(k % 16),
                          -2.0F + 0.25F * static_cast<float>(k / 16), -1.4F};
    std::memcpy(p, xyz, 12);
    const double dt = 0.05 * k / n;
    if (time_type == FLOAT32) {
      const float f = static_cast<float>(dt);
      std::memcpy(p + 12, &f, 4);
    } else if (time_type == FLOAT64) {
      const double d = t + dt;
      std::memcpy(p + 12, &d, 8);
    } else {
      const auto ns = static_cast<std::uint32_t>(dt * 1e9);
      std::memcpy(p + 12, &ns, 4);
    }
  }
  m.is_dense(true);
  return m;
}

dozer_msgs::msg::OperatorCommand command(std::uint64_t seq, double t, bool engage) {
  dozer_msgs::msg::OperatorCommand c;
  c.stamp(stamp_at(t));
  c.seq(seq);
  c.engage(engage);
  c.target_c_Ld(0.5F);
  c.feedforward(true);
  return c;
}

std::vector<std::uint8_t> read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus folder, e.g. tests/fuzz/corpus>\n", argv[0]);
    return 2;
  }
  root = argv[1];
  using dozer::fuzz::plane_tile;
  using sensor_msgs::msg::PointField_Constants::FLOAT32;
  using sensor_msgs::msg::PointField_Constants::FLOAT64;
  using sensor_msgs::msg::PointField_Constants::UINT32;

  // maptile: the codec data of tiles in versions 2 and 3 (v1 is read only; no encoder left).
  for (const std::uint8_t v : {2, 3}) {
    const auto t = plane_tile(0, 0, v);
    write("maptile", "plane_v" + std::to_string(v) + ".bin", {t.data().begin(), t.data().end()});
  }

  // cloud: three time-field kinds.
  const double t0 = 1.7e9;
  write("cloud", "xyzt_f32.cdr", to_cdr<sensor_msgs::msg::PointCloud2PubSubType>(cloud_at(t0, 32, FLOAT32, "t")));
  write("cloud", "xyzt_u32.cdr", to_cdr<sensor_msgs::msg::PointCloud2PubSubType>(cloud_at(t0, 8, UINT32, "t")));
  write("cloud", "xyz_timestamp_f64.cdr",
        to_cdr<sensor_msgs::msg::PointCloud2PubSubType>(cloud_at(t0, 8, FLOAT64, "timestamp")));

  // mapping_intake: states at 100 Hz around a cloud at t0 + 0.1 (the target's clock starts at t0).
  {
    std::vector<std::uint8_t> in;
    for (int k = 0; k <= 20; ++k) {
      append_record(in, with_kind(0, to_cdr<dozer_msgs::msg::VehicleStatePubSubType>(state_at(t0 + 0.01 * k))));
      if (k == 16) {
        append_record(in, with_kind(1, to_cdr<sensor_msgs::msg::PointCloud2PubSubType>(
                                           cloud_at(t0 + 0.1, 48, FLOAT32, "t"))));
      }
    }
    write("mapping_intake", "states_and_cloud.bin", in);
    std::vector<std::uint8_t> one;
    append_record(one, with_kind(0, to_cdr<dozer_msgs::msg::VehicleStatePubSubType>(state_at(t0 + 0.01))));
    write("mapping_intake", "one_state.bin", one);
  }

  // control_tiles: tiles of the pinned writer (first byte 0x80: checksum recomputed), then one
  // from a second writer and a second epoch.
  {
    std::vector<std::uint8_t> in;
    append_record(in, with_kind(0x80, to_cdr<dozer_msgs::msg::MapTilePubSubType>(plane_tile(0, 0))));
    append_record(in, with_kind(0x80, to_cdr<dozer_msgs::msg::MapTilePubSubType>(plane_tile(-1, 0, 2))));
    auto other = plane_tile(0, -1);
    other.map_epoch(2);
    append_record(in, with_kind(0x81, to_cdr<dozer_msgs::msg::MapTilePubSubType>(other)));
    write("control_tiles", "three_tiles.bin", in);
  }

  // control_path: a valid path over the mirrored plane, and an invalid (curve-less) one.
  {
    auto p = dozer::fuzz::line_path();
    write("control_path", "line.cdr", to_cdr<dozer_msgs::msg::NominalPathPubSubType>(p));
    p.valid(false);
    p.segments().clear();
    write("control_path", "invalid.cdr", to_cdr<dozer_msgs::msg::NominalPathPubSubType>(p));
  }

  // operator: a station's heartbeats (20 ms apart), an engage edge, a second writer.
  {
    std::vector<std::uint8_t> in;
    const double start = 1.7e9 + 1.0;
    for (std::uint64_t k = 1; k <= 8; ++k) {
      auto r = with_kind(0, to_cdr<dozer_msgs::msg::OperatorCommandPubSubType>(command(k, start + 0.02 * k, k >= 5)));
      r.insert(r.begin() + 1, 20);  // arrival gap [ms]
      append_record(in, r);
    }
    auto r = with_kind(1, to_cdr<dozer_msgs::msg::OperatorCommandPubSubType>(command(1, start + 0.2, false)));
    r.insert(r.begin() + 1, 20);
    append_record(in, r);
    write("operator", "heartbeats_engage_foreign.bin", in);
  }

  // store: a tile file as the store writes it.
  {
    const fs::path dir = fs::temp_directory_path() / ("dozer_make_corpus_" + std::to_string(getpid()));
    fs::remove_all(dir);
    {
      dozer::mapping::FileTileStore store(dir, 0.2);
      dozer::mapping::Tile t;
      t.key = {0, 0};
      t.revision = 3;
      t.newest_t = 12.5F;
      for (std::size_t i = 0; i < t.cells.size(); ++i) {
        if (i % 3 == 0) continue;
        t.cells[i].z = 1.0F + 0.001F * static_cast<float>(i % 64);
        t.cells[i].variance = 1e-4F;
        t.cells[i].t = 10.0F;
        t.cells[i].count = static_cast<std::uint32_t>(1 + i % 7);
      }
      if (!store.save(t)) return 1;
      write("store", "tile_0_0.bin", read_file(store.path_of(t.key)));
    }
    fs::remove_all(dir);
  }
  return 0;
}
