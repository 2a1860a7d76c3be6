// Worksite-scale figures of an in-process run (issue 17 item 5, docs/performance.md "Worksite
// scale"): what each part holds in memory over a long run, the tiles evicted to and restored
// from dozer-mapping's store, and the map-tile traffic on the machine link. Plain data, filled
// by the in-process loop, written as summary.json's "worksite" object. Units in the names.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace dozer::closedloop {

// Bytes of MapTile samples per whole second of plant time (the machine link's tile topic).
class TrafficMeter {
 public:
  void add(double t, std::uint64_t bytes) {
    bins_[static_cast<std::int64_t>(t)] += bytes;
    total_ += bytes;
    ++samples_;
  }
  std::uint64_t total_bytes() const { return total_; }
  std::uint64_t samples() const { return samples_; }
  double mean_kBps(double duration_s) const {
    return duration_s > 0.0 ? static_cast<double>(total_) / duration_s / 1000.0 : 0.0;
  }
  double peak_kBps() const {
    std::uint64_t m = 0;
    for (const auto& [s, b] : bins_) m = b > m ? b : m;
    return static_cast<double>(m) / 1000.0;
  }

 private:
  std::map<std::int64_t, std::uint64_t> bins_;  // [s] → bytes
  std::uint64_t total_ = 0, samples_ = 0;
};

struct WorksiteFigures {
  // Run.
  double sim_time_s = 0.0, wall_time_s = 0.0;
  double route_m = 0.0;                // distance driven
  double extent_x_m = 0.0, extent_y_m = 0.0;  // the blade's bounding box
  std::uint64_t engagements = 0;       // AUTO entered (engage edges the controller took)
  // dozer-mapping's elevation map (resident tiles, the bound grid.max_tiles) and obstacle layer.
  std::uint64_t map_tiles_max = 0, map_tiles_end = 0, map_tiles_bound = 0;
  std::uint64_t map_tile_bytes = 0;    // [bytes] one resident tile
  std::uint64_t obstacle_bytes_max = 0, obstacle_bytes_end = 0;
  std::uint64_t tiles_created = 0, tiles_evicted = 0, tiles_restored = 0;
  std::uint64_t store_written = 0, store_files = 0;
  // Restore audit (FileTileStore::Audit): restored tiles compared with the evicted ones.
  std::uint64_t restore_compared = 0, restore_equal = 0;
  double restore_max_dz_m = 0.0, restore_max_dvar_rel = 0.0;
  std::uint64_t audit_bytes_max = 0;
  // dozer-control's map mirror (tiles, the bound map_check.max_tiles).
  std::uint64_t mirror_tiles_max = 0, mirror_tiles_end = 0, mirror_tiles_bound = 0;
  std::uint64_t mirror_tile_bytes = 0;  // [bytes] one mirrored tile's elevation layer
  // The tile topic (MapTile samples as serialized CDR).
  std::uint64_t tile_samples = 0, tile_bytes = 0, tiles_unregistered = 0;
  double tile_kBps_mean = 0.0, tile_kBps_peak = 0.0;
  // The simulator's terrain (window and the changed nodes it keeps outside).
  std::uint64_t sim_window_nodes = 0, sim_window_moves = 0, sim_nodes_outside = 0;
  std::uint64_t sim_terrain_bytes = 0, sim_outside_bytes = 0;
  // The process (all parts in one in-process run): peak and final resident set.
  double rss_peak_mb = 0.0, rss_end_mb = 0.0;
};

// The "worksite" object of summary.json, with each figure's bound or goal beside it.
std::string to_json(const WorksiteFigures& w);

// Resident set of this process now and at its peak [MB] (Linux: /proc/self/statm, getrusage).
double rss_now_mb();
double rss_peak_mb();

}  // namespace dozer::closedloop
