// The as-built surface (issue 16 item 3): the lidar elevation map overlaid with what the
// machine measures itself — the path of the blade's cutting edge while it cuts below the
// surface (behind a cutting edge the ground is the edge's height, the rule commercial
// machine-control systems build their as-built from) — with the cells that look like dust
// (few hits, far above their neighbours) left out. The lidar looks ahead and never sees the cut
// behind the machine; the edge does. A separate layer: the elevation map, and with it the
// nominal path and control, is unchanged by it.
//
// Frame I (worksite ENU), metres; times are the elevation map's (ElevationMap::map_time).
// Not real-time code: it allocates (one hash entry per cell the edge crossed).
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>

#include <Eigen/Core>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/grid.hpp"
#include "dozer/mapping/pose_history.hpp"

namespace dozer::mapping {

struct AsBuiltParams {
  bool blade = true;            // take the edge's path where it cuts
  double blade_width = 3.2;     // [m] cutting edge length (machine blade.width)
  double blade_sigma = 0.02;    // [m] 1σ of the edge height (localization + linkage)
  double blade_margin = 0.01;   // [m] the edge this far below the surface is cutting
  double traversal_gap = 0.5;   // [s] edge samples of one cell further apart start a new crossing
  double blade_override = 0.05; // [m] a newer lidar height replaces the edge's only when it
                                // differs by more (soil placed or cut there since)
  double dust_height = 0.10;    // [m] a few-hit cell this far above its neighbours' median is dust
  int dust_max_count = 3;       // [1] "few hits": observed at most this often
};

// Empty when valid, else "<key> = <value>: <what>".
std::string validate(const AsBuiltParams& p);

class AsBuiltLayer {
 public:
  AsBuiltLayer(double resolution, const AsBuiltParams& params);

  // One vehicle state (its X_IE, stamp t [s] on the map's clock base: map.map_time(t)). Each
  // cell under the edge line whose as-built height is known and above the edge by more than
  // blade_margin when the edge reaches it takes the mean edge height of that crossing.
  void on_state(const ElevationMap& map, const VehicleSample& s);

  // As-built elevation of a cell [m]: the newer of the lidar map's cell and the edge's
  // measurement; nullopt when neither is known or the map cell is dust (see dust_height).
  std::optional<float> height(const ElevationMap& map, const CellIndex& c) const;
  // The lidar map's cell is dust: observed at most dust_max_count times and more than
  // dust_height above the median of its observed 8 neighbours (at least 3 of them).
  bool is_dust(const ElevationMap& map, const CellIndex& c) const;

  std::size_t blade_cells() const { return cells_.size(); }
  const AsBuiltParams& params() const { return p_; }

 private:
  struct Measure {
    float z = 0.0F;       // [m] mean edge height of the crossing
    float z_ref = 0.0F;   // [m] as-built height when the crossing began
    float t = 0.0F;       // [s] map time of the newest sample
    std::uint32_t n = 0;  // edge samples in the crossing
  };
  static std::uint64_t key(const CellIndex& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.ix)) << 32) |
           static_cast<std::uint32_t>(c.iy);
  }
  std::optional<float> height_before(const ElevationMap& map, const CellIndex& c) const;

  double res_;
  AsBuiltParams p_;
  std::unordered_map<std::uint64_t, Measure> cells_;
  std::uint64_t stamp_ = 0;  // on_state calls (dedups a cell hit twice by one state)
  std::unordered_map<std::uint64_t, std::uint64_t> seen_;  // cell → last on_state that hit it
};

}  // namespace dozer::mapping
