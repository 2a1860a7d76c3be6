// Issue 17 item 5, the bounded version of the worksite hour (docs/performance.md "Worksite
// scale"): config/scenarios/worksite_1km2.yaml with two 70 m passes instead of three of 520 m, dozer-mapping's store in the run folder and grid.evict_distance 45 m (the lidar
// reaches 35 m: a tile it can hit has its centre within 44 m), so that the first pass evicts the
// tiles at its start and the second pass, driving back 10 m beside it, restores them. Asserts
// that the memory of each part stays bounded (resident map tiles ≤ grid.max_tiles, mirrored
// tiles ≤ map_check.max_tiles, the obstacle layer shrinks after evictions, the simulator's
// window stays its size), that tiles were evicted and restored and that every restored tile
// equals the evicted one within the store's precision, and that the tile traffic is reported.
// Run folder: <build>/acceptance/worksite_short/ (summary.json with "worksite").
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "dozer/closedloop/closed_loop.hpp"
#include "shipped_options.hpp"

namespace dozer::closedloop {
namespace {

constexpr int kMaxTiles = 96;  // grid.max_tiles of this run (the shipped config: 256)

const RunResult& run() {
  static const RunResult r = [] {
    ClosedLoopOptions o = shipped_options("worksite_1km2", "worksite_short");
    std::filesystem::remove_all(o.out);
    o.scenario_set = {"route.passes=2", "route.length=70", "duration=900"};
    o.mapping_set = {"mapping.grid.evict_distance=45",
                     "mapping.grid.max_tiles=" + std::to_string(kMaxTiles),
                     "store.directory=" + (o.out / "store").string()};
    RunResult res = run_closed_loop(o);
    std::printf("%s", to_json(res.summary).c_str());
    return res;
  }();
  return r;
}

// One test case, one run (ctest runs every case as its own process): the four parts below.
TEST(WorksiteAcceptance, BoundedMemoryEvictionRestoreAndTileTrafficOnAShortRoute) {
  const RunResult& r = run();
  ASSERT_TRUE(r.has_worksite);
  const WorksiteFigures& w = r.worksite;
  // the route: AUTO in each pass.
  // Pass 1 to its stop 5 m short of 70 m, 8 m backed up, the turn (π·5 m), pass 2 from where the
  // turn lands (57 m) to its stop at 5 m.
  EXPECT_GE(w.route_m, 65.0 + 8.0 + 3.14 * 5.0 + 52.0 - 1.0) << "both passes and the turn";
  EXPECT_EQ(w.engagements, 2u) << "AUTO once in each pass, re-engaged after the turn";
  EXPECT_NEAR(w.extent_y_m, 10.0, 2.0) << "the second pass 10 m beside the first";
  EXPECT_EQ(r.summary.faults, 0u);

  // memory of each part bounded.
  EXPECT_LE(w.map_tiles_max, static_cast<std::uint64_t>(kMaxTiles));
  EXPECT_EQ(w.map_tiles_bound, static_cast<std::uint64_t>(kMaxTiles));
  EXPECT_LT(w.map_tiles_end, w.tiles_created) << "tiles left memory";
  EXPECT_LE(w.mirror_tiles_max, w.mirror_tiles_bound);
  EXPECT_LT(w.obstacle_bytes_end, w.obstacle_bytes_max) << "the obstacle layer evicts with the map";
  EXPECT_EQ(w.sim_window_nodes, 1201u * 1201u) << "the simulator's window keeps its size";
  EXPECT_GT(w.sim_window_moves, 3u);

  // evicted tiles restored as they were saved.
  EXPECT_GT(w.tiles_evicted, 10u);
  EXPECT_EQ(w.store_written, w.tiles_evicted) << "each eviction one file write";
  EXPECT_GT(w.tiles_restored, 3u) << "the second pass drove back past evicted tiles";
  EXPECT_EQ(w.restore_compared, w.tiles_restored);
  EXPECT_EQ(w.restore_equal, w.restore_compared) << "max |dz| " << w.restore_max_dz_m
                                                 << " m, max dvar " << w.restore_max_dvar_rel;
  EXPECT_LE(w.restore_max_dz_m, 0.0005 + 1e-5) << "elevation kept to 1 mm (plus float ulps)";
  EXPECT_EQ(w.tiles_unregistered, w.tiles_evicted) << "every evicted tile left the DDS writer";

  // tile traffic on the link reported.
  EXPECT_GT(w.tile_samples, w.tiles_created);
  EXPECT_GT(w.tile_kBps_mean, 0.0);
  EXPECT_GE(w.tile_kBps_peak, w.tile_kBps_mean);
  // Each sample is bounded by MapTile.data (≤ 256 KiB): the peak second holds at most the
  // samples of two publish cycles of every resident tile.
  EXPECT_LT(w.tile_kBps_peak, 2.0 * kMaxTiles * 262.144 + 1.0);
  EXPECT_GT(w.sim_time_s, 0.0);
  EXPECT_GT(w.wall_time_s, 0.0);
}

}  // namespace
}  // namespace dozer::closedloop
