// dozer::report::load_map_store on tile files written in FileTileStore's format (header layout of
// services/mapping/store/include/dozer/mapping/file_store.hpp) with common/maptile's encoder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "dozer/mapping/file_store.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer/maptile/crc32c.hpp"
#include "dozer/report/report.hpp"

namespace fs = std::filesystem;

namespace {

template <class T>
void put(std::vector<std::uint8_t>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

// Tile (tx, ty) of 64 × 64 cells at `res` with the cells `obs` observed (z = 0.1 + i·1e-3).
std::vector<std::uint8_t> tile_file(int tx, int ty, float res, const std::vector<std::size_t>& obs) {
  dozer::maptile::TileLayers l;
  l.resize(64, 64);
  std::vector<std::uint8_t> counts(64 * 64, 0);
  for (std::size_t i : obs) {
    l.z[i] = 0.1F + static_cast<float>(i) * 1e-3F;
    l.variance[i] = 1e-4F;
    l.age[i] = 0.0F;
    counts[i] = 7;
  }
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  EXPECT_TRUE(dozer::maptile::encode(l, data, crc));
  std::vector<std::uint8_t> out(48, 0);
  std::memcpy(out.data(), "DZMS", 4);
  out[4] = 1;
  put(out, 8, static_cast<std::int32_t>(tx));
  put(out, 12, static_cast<std::int32_t>(ty));
  put(out, 16, std::uint64_t{3});
  put(out, 24, res);
  put(out, 28, 1000.0);
  put(out, 36, static_cast<std::uint32_t>(data.size()));
  put(out, 40, crc);
  put(out, 44, dozer::maptile::crc32c(std::span<const std::uint8_t>(out.data(), 44)));
  out.insert(out.end(), data.begin(), data.end());
  out.insert(out.end(), counts.begin(), counts.end());
  out.resize(out.size() + 4);
  put(out, out.size() - 4, dozer::maptile::crc32c(counts));
  return out;
}

void write_bytes(const fs::path& f, const std::vector<std::uint8_t>& b) {
  std::ofstream(f, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

}  // namespace

TEST(MapStore, DecodesCellsAtTheirCentresInI) {
  const fs::path d = fs::temp_directory_path() / ("dozer_map_store_test_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  // Cell i = 3 + 64·2 of tile (1, −1): ix = 64 + 3 = 67, iy = −64 + 2 = −62 → centre
  // (67.5·0.2, −61.5·0.2) = (13.5, −12.3) m; z = 0.1 + 131·1e-3 = 0.231 m (codec: ±0.5 mm).
  write_bytes(d / "tile_1_-1.dzt", tile_file(1, -1, 0.2F, {3 + 64 * 2}));
  write_bytes(d / "tile_0_0.dzt", tile_file(0, 0, 0.2F, {0, 4095}));
  auto bad = tile_file(2, 2, 0.2F, {5});
  bad[30] ^= 0x40;  // inside the header: its CRC no longer matches
  write_bytes(d / "tile_2_2.dzt", bad);
  const auto m = dozer::report::load_map_store(d);
  EXPECT_EQ(m.files, 2u);
  ASSERT_EQ(m.rejected.size(), 1u);
  EXPECT_NE(m.rejected[0].find("tile_2_2.dzt: header checksum"), std::string::npos) << m.rejected[0];
  EXPECT_NEAR(m.resolution, 0.2, 1e-7);
  ASSERT_EQ(m.cells.size(), 3u);
  // Files in name order: tile_0_0 (cells 0 and 4095 = (63, 63)), then tile_1_-1.
  EXPECT_NEAR(m.cells[0].x, 0.1, 1e-6);
  EXPECT_NEAR(m.cells[0].y, 0.1, 1e-6);
  EXPECT_NEAR(m.cells[1].x, 63.5 * 0.2, 1e-5);
  EXPECT_NEAR(m.cells[1].y, 63.5 * 0.2, 1e-5);
  EXPECT_NEAR(m.cells[2].x, 13.5, 1e-5);
  EXPECT_NEAR(m.cells[2].y, -12.3, 1e-5);
  EXPECT_NEAR(m.cells[2].z, 0.231, 6e-4);
  EXPECT_EQ(m.cells[2].count, 7u);
  EXPECT_TRUE(dozer::report::load_map_store(d / "missing").cells.empty());
}

TEST(MapStore, TruncatedFileIsRejectedWithItsSize) {
  auto b = tile_file(0, 0, 0.2F, {1});
  b.resize(b.size() - 10);
  std::vector<dozer::closedloop::MapCell> cells;
  double res = 0.0;
  const std::string why = dozer::report::parse_tile_file(b, cells, res);
  EXPECT_NE(why.find("size"), std::string::npos) << why;
  EXPECT_TRUE(cells.empty());
}

TEST(MapStore, ReadsWhatTheMappingServicesFileTileStoreWrites) {
  const fs::path d = fs::temp_directory_path() / ("dozer_map_store_real_" + std::to_string(::getpid()));
  fs::remove_all(d);
  dozer::mapping::FileTileStore store(d, 0.2);
  dozer::mapping::Tile tile;
  tile.key = {1, -1};
  tile.revision = 5;
  dozer::mapping::Cell& c = tile.cells[3 + 64 * 2];  // centre (13.5, −12.3) m as above
  c.z = 0.231F;
  c.variance = 1e-4F;
  c.count = 300;  // the store saturates counts at 255
  store.save(tile);
  ASSERT_TRUE(fs::exists(d / "tile_1_-1.dzt"));
  const auto m = dozer::report::load_map_store(d);
  EXPECT_TRUE(m.rejected.empty()) << m.rejected.front();
  ASSERT_EQ(m.cells.size(), 1u);
  EXPECT_NEAR(m.cells[0].x, 13.5, 1e-5);
  EXPECT_NEAR(m.cells[0].y, -12.3, 1e-5);
  EXPECT_NEAR(m.cells[0].z, 0.231, 6e-4);
  EXPECT_NEAR(m.cells[0].variance, 1e-4, 1e-4 * 0.025);
  EXPECT_EQ(m.cells[0].count, 255u);
  fs::remove_all(d);
}
