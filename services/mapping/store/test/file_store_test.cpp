#include "dozer/mapping/file_store.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <random>

#include <unistd.h>

namespace dozer::mapping {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dozer_file_store_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// A map with one tile of undulating cells, 3/4 observed, updated between map times 0 and 10 s.
struct Fixture {
  GridParams grid;
  ForgetParams forget;
  ElevationMap map{grid, forget};
  Tile* tile = nullptr;
  explicit Fixture(double origin) {
    map.set_time_origin(origin);
    tile = map.tile_for_update({2, -3});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> var(1e-5F, 1e-2F);
    for (int i = 0; i < kCellsPerTile; ++i) {
      if (i % 4 == 3) continue;
      Cell& c = tile->cells[static_cast<std::size_t>(i)];
      c.z = 101.0F + 0.3F * std::sin(0.1F * static_cast<float>(i % 64)) + 0.001F * static_cast<float>(i / 64);
      c.variance = var(rng);
      c.t = 10.0F * static_cast<float>(i) / kCellsPerTile;
      c.count = static_cast<std::uint32_t>(1 + i % 300);
      ElevationMap::mark_dirty(*tile, c.t);
    }
  }
};

TEST(FileTileStore, SavedTileReloadsEqualWithinQuantization) {
  const fs::path dir = fresh_dir("roundtrip");
  Fixture a(1000.0);
  FileTileStore store_a(dir, 0.2);
  store_a.set_clock(&a.map);
  EXPECT_EQ(store_a.flush(a.map), 1U);
  EXPECT_EQ(store_a.flush(a.map), 0U) << "unchanged tile written again";
  EXPECT_TRUE(fs::exists(dir / "tile_2_-3.dzt"));
  EXPECT_FALSE(fs::exists(dir / "tile_2_-3.dzt.tmp"));

  // A new process whose map clock starts 500 s later, on a copy of the folder (store_a keeps
  // the original locked).
  const fs::path dir_b = fresh_dir("roundtrip_b");
  fs::copy(dir, dir_b);
  GridParams grid;
  ElevationMap b(grid, ForgetParams{});
  b.set_time_origin(1500.0);
  FileTileStore store_b(dir_b, 0.2);
  store_b.set_clock(&b);
  ASSERT_EQ(store_b.keys(), (std::vector<TileKey>{{2, -3}}));
  Tile t;
  ASSERT_TRUE(store_b.load({2, -3}, t)) << store_b.last_rejection();
  EXPECT_EQ(t.revision, a.tile->revision);
  for (std::size_t i = 0; i < kCellsPerTile; ++i) {
    const Cell& x = a.tile->cells[i];
    const Cell& y = t.cells[i];
    ASSERT_EQ(x.observed(), y.observed()) << i;
    if (!x.observed()) continue;
    EXPECT_NEAR(y.z, x.z, 0.0005F + 1e-5F) << i;                   // 1 mm steps
    EXPECT_NEAR(y.variance / x.variance, 1.0F, 0.022F) << i;       // 16 codes per octave
    EXPECT_NEAR(y.t, x.t - 500.0F, 0.05F + 1e-3F) << i;            // 0.1 s age steps, same instant
    EXPECT_EQ(y.count, std::min<std::uint32_t>(x.count, 255)) << i;
  }
  // Changing the tile makes the next flush write it.
  ElevationMap::fuse(a.tile->cells[0], 101.5F, 1e-4F, 11.0F, a.map.forget());
  ElevationMap::mark_dirty(*a.tile, 11.0F);
  EXPECT_EQ(store_a.flush(a.map), 1U);
  fs::remove_all(dir);
  fs::remove_all(dir_b);
}

TEST(FileTileStore, TornOrCorruptFilesAreRejectedWithAReasonAndSetAside) {
  const fs::path dir = fresh_dir("corrupt");
  Fixture a(0.0);
  FileTileStore store(dir, 0.2);
  store.set_clock(&a.map);
  store.save(*a.tile);
  const std::vector<std::uint8_t> good = store.serialize(*a.tile);
  ASSERT_GT(good.size(), 48U + kCellsPerTile);
  Tile t;
  ASSERT_EQ(store.parse(good, nullptr, t), "");

  struct Case {
    std::string what;
    std::vector<std::uint8_t> bytes;
    std::string reason;  // a substring of the rejection
  };
  std::vector<Case> cases;
  cases.push_back({"torn", std::vector<std::uint8_t>(good.begin(), good.begin() + static_cast<long>(good.size() / 2)), "torn"});
  cases.push_back({"header only", std::vector<std::uint8_t>(good.begin(), good.begin() + 20), "shorter than the header"});
  auto flip = [&](std::size_t at) {
    auto b = good;
    b[at] ^= 0x10;
    return b;
  };
  cases.push_back({"header bit", flip(20), "header checksum"});
  cases.push_back({"data bit", flip(48 + 30), "tile data"});
  cases.push_back({"count bit", flip(good.size() - 10), "count checksum"});
  cases.push_back({"magic", flip(0), "magic"});
  for (const Case& c : cases) EXPECT_NE(store.parse(c.bytes, nullptr, t).find(c.reason), std::string::npos) << c.what << ": " << store.parse(c.bytes, nullptr, t);

  // Resolution of another map.
  const fs::path other_dir = fresh_dir("corrupt_other");
  FileTileStore other(other_dir, 0.25);
  EXPECT_NE(other.parse(good, nullptr, t).find("resolution"), std::string::npos);
  fs::remove_all(other_dir);

  // A torn file on disk: load() refuses it, counts it, renames it, and the tile starts empty.
  {
    std::ofstream f(dir / "tile_2_-3.dzt", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(cases[0].bytes.data()), static_cast<std::streamsize>(cases[0].bytes.size()));
  }
  Tile loaded;
  EXPECT_FALSE(store.load({2, -3}, loaded));
  EXPECT_EQ(store.counters().rejected, 1U);
  EXPECT_NE(store.last_rejection().find("tile_2_-3.dzt: size"), std::string::npos) << store.last_rejection();
  EXPECT_TRUE(fs::exists(dir / "tile_2_-3.dzt.rejected"));
  EXPECT_FALSE(loaded.cells[0].observed());
  EXPECT_TRUE(store.keys().empty());
  // A file whose name and content disagree.
  {
    std::ofstream f(dir / "tile_5_5.dzt", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(good.data()), static_cast<std::streamsize>(good.size()));
  }
  EXPECT_FALSE(store.load({5, 5}, loaded));
  EXPECT_NE(store.last_rejection().find("not the one its name says"), std::string::npos);
  fs::remove_all(dir);
}

TEST(FileTileStore, EvictedTilesComeBackThroughTheMap) {
  const fs::path dir = fresh_dir("evict");
  GridParams grid;
  grid.evict_distance = 30.0;
  FileTileStore store(dir, grid.resolution);
  ElevationMap map(grid, ForgetParams{}, &store);
  store.set_clock(&map);
  map.set_time_origin(0.0);
  Tile* t = map.tile_for_update({0, 0});
  ElevationMap::fuse(t->cells[5], 2.345F, 1e-4F, 1.0F, map.forget());
  ElevationMap::mark_dirty(*t, 1.0F);
  EXPECT_EQ(map.evict_far(Position(1000.0, 0.0)), 1U);
  EXPECT_EQ(map.find_tile({0, 0}), nullptr);
  Tile* back = map.tile_for_update({0, 0});
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(back->cells[5].z, 2.345F, 0.0005F);
  EXPECT_EQ(map.counters().tiles_loaded, 1U);
  fs::remove_all(dir);
}

TEST(FileTileStore, ASecondWriterOnTheSameFolderIsRefused) {
  const fs::path dir = fresh_dir("lock");
  {
    FileTileStore first(dir, 0.2);
    try {
      FileTileStore second(dir, 0.2);
      ADD_FAILURE() << "a second store on " << dir << " was opened";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("in use by another process (pid " + std::to_string(::getpid()) + ")"), std::string::npos)
          << what;
    }
  }
  // The lock goes with its holder.
  EXPECT_NO_THROW(FileTileStore(dir, 0.2));
  fs::remove_all(dir);
}

TEST(FileTileStore, StaleTmpFilesArePrunedAndRejectedOnesBounded) {
  const fs::path dir = fresh_dir("prune");
  fs::create_directories(dir);
  const auto now = fs::file_time_type::clock::now();
  std::ofstream(dir / "tile_1_1.dzt.tmp") << "torn";
  std::ofstream(dir / "tile_1_2.dzt.tmp") << "torn";
  for (int i = 0; i < 20; ++i) {
    const fs::path f = dir / ("tile_" + std::to_string(i) + "_0.dzt.rejected");
    std::ofstream(f) << "bad";
    fs::last_write_time(f, now - std::chrono::hours(20 - i));  // i = 19 is the newest
  }
  std::ofstream(dir / "tile_0_0.dzt") << "kept: not housekeeping's to judge";
  FileTileStore store(dir, 0.2, 16);
  EXPECT_EQ(store.counters().pruned, 2U + 4U);
  EXPECT_FALSE(fs::exists(dir / "tile_1_1.dzt.tmp"));
  EXPECT_FALSE(fs::exists(dir / "tile_1_2.dzt.tmp"));
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(fs::exists(dir / ("tile_" + std::to_string(i) + "_0.dzt.rejected")), i >= 4) << i;
  }
  EXPECT_TRUE(fs::exists(dir / "tile_0_0.dzt"));
  EXPECT_EQ(store.prune(), 0U);
  fs::remove_all(dir);
}

TEST(FileTileStore, ATileWhoseSaveFailedStaysInMemoryUntilAWriteSucceeds) {
  const fs::path dir = fresh_dir("save_failed");
  GridParams grid;
  grid.evict_distance = 30.0;
  FileTileStore store(dir, grid.resolution);
  ElevationMap map(grid, ForgetParams{}, &store);
  store.set_clock(&map);
  map.set_time_origin(0.0);
  Tile* t = map.tile_for_update({0, 0});
  ElevationMap::fuse(t->cells[5], 2.345F, 1e-4F, 1.0F, map.forget());
  ElevationMap::mark_dirty(*t, 1.0F);
  // The folder disappears (as good as a full or read-only disk for the writer, and root-proof).
  fs::remove_all(dir);
  EXPECT_EQ(map.evict_far(Position(1000.0, 0.0)), 0U);
  ASSERT_NE(map.find_tile({0, 0}), nullptr) << "the tile was dropped although its save failed";
  EXPECT_NEAR(map.find_tile({0, 0})->cells[5].z, 2.345F, 1e-6F);
  EXPECT_EQ(map.counters().evict_failed, 1U);
  EXPECT_EQ(store.counters().write_failed, 1U);
  EXPECT_TRUE(store.failing());
  EXPECT_NE(store.last_write_error().find("tile_0_0.dzt: open: No such file"), std::string::npos)
      << store.last_write_error();
  EXPECT_EQ(store.flush(map), 0U);
  EXPECT_EQ(store.counters().write_failed, 2U);
  // Space is back: the next eviction writes and drops it, and it reloads intact.
  fs::create_directories(dir);
  EXPECT_EQ(map.evict_far(Position(1000.0, 0.0)), 1U);
  EXPECT_FALSE(store.failing());
  EXPECT_EQ(map.find_tile({0, 0}), nullptr);
  Tile* back = map.tile_for_update({0, 0});
  ASSERT_NE(back, nullptr);
  EXPECT_NEAR(back->cells[5].z, 2.345F, 0.0005F);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::mapping

namespace dozer::mapping {
namespace {

// The restore audit (the worksite run's "restored tiles equal what was saved"): a tile evicted
// (save) and loaded back compares equal; a file changed in between (another tile's cells
// written under its name) does not.
TEST(FileTileStore, AuditComparesEachRestoredTileWithTheEvictedOne) {
  const fs::path dir = fresh_dir("audit");
  Fixture a(1000.0);
  FileTileStore store(dir, 0.2);
  store.set_clock(&a.map);
  store.set_audit(true);
  ASSERT_TRUE(store.save(*a.tile));
  EXPECT_EQ(store.audit().kept, 1U);
  EXPECT_EQ(store.audit().kept_bytes, static_cast<std::size_t>(kCellsPerTile) * 9U);
  Tile back;
  ASSERT_TRUE(store.load({2, -3}, back));
  EXPECT_EQ(store.audit().compared, 1U);
  EXPECT_EQ(store.audit().equal, 1U);
  EXPECT_LE(store.audit().max_dz, 0.0005 + 1e-6 + 4e-7 * 101.3);  // z ≈ 101 m: float ulps too
  EXPECT_EQ(store.audit().kept, 0U);
  // Evicted again, then the file replaced by one whose cells are 2 mm higher.
  ASSERT_TRUE(store.save(*a.tile));
  Tile other = *a.tile;
  for (Cell& c : other.cells) c.z += 0.002F;
  const std::vector<std::uint8_t> bytes = store.serialize(other);
  {
    std::ofstream f(dir / "tile_2_-3.dzt", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  ASSERT_TRUE(store.load({2, -3}, back));
  EXPECT_EQ(store.audit().compared, 2U);
  EXPECT_EQ(store.audit().equal, 1U) << "the changed file is not what was saved";
  EXPECT_NEAR(store.audit().max_dz, 0.002, 0.0006);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dozer::mapping
