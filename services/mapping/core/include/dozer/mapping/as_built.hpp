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
#include <vector>

#include <Eigen/Core>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/grid.hpp"
#include "dozer/mapping/integrator.hpp"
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
  // The blade's heap (on_points): lidar points above the terrain in the cells the pile has been
  // pushed through are soil, not an obstacle (the map leaves them out: height_above_ground).
  bool heap = true;             // take the heap's points
  double heap_reach = 2.5;      // [m] the pile reaches this far ahead of the edge (3.5 m³ at 35°: 1.8 m)
  double heap_side = 0.4;       // [m] and this far beside the blade ends (the windrows)
  double heap_blade_down = 0.15;  // [m] the pile is pushed while the edge is at most this far above the ground
  // The blade heaps soil no higher than its top: a point in a heap cell more than heap_over above
  // the highest blade top (edge + blade_height) that marked the cell is not soil (the dust box
  // reaches 2.5 m above the edge; the heaps of the simulated passes stand ≤ 1.06 m above it).
  double blade_height = 1.1;    // [m] the blade's height above its cutting edge (machine file blade.height)
  double heap_over = 0.3;       // [m]
  // A frame's above-ground points in a heap cell count as soil only when at least this many
  // fell in it: the airborne dust in front of the blade returns single points scattered through
  // the same region (a few per frame over ~400 cells), the pile's face and crest many per cell.
  int heap_min_points = 1;
  // A frame's height of a heap cell is taken only when it is within heap_confirm of the cell's
  // height (the same surface seen again) or of the frame height before it, no older than
  // heap_confirm_time (a new surface seen twice); otherwise it waits for that confirmation.
  // Soil stays where it lies and is seen again frame after frame; the airborne dust's points are
  // scattered at random heights up to 2.5 m and seldom repeat in one cell (0: take every frame).
  double heap_confirm = 0.1;       // [m]
  double heap_confirm_time = 0.5;  // [s]
  // A confirmed heap cell's height is the mean of its confirmed frames' heights, over the last
  // heap_mean_frames of them (an exponential mean with weight 1/min(frames, heap_mean_frames));
  // a new surface (a pending height confirmed) restarts it. On a face the frames' footprints
  // slide across the 0.2 m cell as the machine moves (its height spans ±7.6 cm on a 37° face),
  // so the newest frame alone reads the cell's near edge: 9.5 cm low on multipass's pile faces
  // after backing away (docs/mapping.md "As-built surface"). 1: the newest frame.
  int heap_mean_frames = 10;
};

// Empty when valid, else "<key> = <value>: <what>".
std::string validate(const AsBuiltParams& p);

class AsBuiltLayer {
 public:
  AsBuiltLayer(double resolution, const AsBuiltParams& params);

  // One vehicle state (its X_IE, stamp t [s] on the map's clock base: map.map_time(t)). Each
  // cell under the edge line whose as-built height is known and above the edge by more than
  // blade_margin when the edge reaches it takes the mean edge height of that crossing; a cell a
  // blade end crosses, only over the share of it under the edge (the rest keeps its height).
  void on_state(const ElevationMap& map, const VehicleSample& s);

  // One lidar frame's obstacle-layer points (the integrator's list, frame I) with the newest
  // vehicle state: first the cells ahead of the edge within heap_reach, across the blade plus
  // heap_side, are marked as the heap's while the blade is down (edge within heap_blade_down of
  // the ground under it); then the above-ground points in marked cells give each such cell the
  // mean height of this frame's points in it (the heap as the lidar sees it now), once that
  // height is confirmed (heap_confirm).
  void on_points(const ElevationMap& map, const std::vector<ObstaclePoint>& points, const VehicleSample& s);

  // As-built elevation of a cell [m]: the newest of the lidar map's cell, the edge's
  // measurement and the heap's points; nullopt when none is known or the map cell is dust (see
  // dust_height).
  // source, when given, tells which of the three it is.
  enum class Source : std::uint8_t { kMap, kEdge, kHeap };
  std::optional<float> height(const ElevationMap& map, const CellIndex& c, Source* source = nullptr) const;
  // The lidar map's cell is dust: observed at most dust_max_count times and more than
  // dust_height above the median of its observed 8 neighbours (at least 3 of them).
  bool is_dust(const ElevationMap& map, const CellIndex& c) const;

  std::size_t blade_cells() const { return cells_.size(); }
  std::size_t heap_cells() const { return heap_.size(); }
  const AsBuiltParams& params() const { return p_; }

 private:
  struct Measure {
    float z = 0.0F;       // [m] mean edge height of the crossing
    float z_ref = 0.0F;   // [m] as-built height when the crossing began
    float t = 0.0F;       // [s] map time of the newest sample
    std::uint32_t n = 0;  // edge samples in the crossing
    float cover = 1.0F;   // [1] share of the cell across the edge that lies under it (blade ends < 1)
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
  struct Heap {
    float z = 0.0F;         // [m] the confirmed frames' mean height (heap_mean_frames)
    std::uint32_t frames = 0;  // confirmed frames in that mean (since the surface was new)
    float t = -1e30F;       // [s] map time of that frame (none yet: never)
    float z_cap = -1e30F;       // [m] highest blade top that marked the cell + heap_over
    float z_pending = 0.0F;     // [m] a frame's height not yet confirmed (heap_confirm)
    float t_pending = -1e30F;   // [s] its map time (none: never)
    double sum = 0.0;       // this frame's points
    std::uint32_t n = 0;
  };
  std::unordered_map<std::uint64_t, Heap> heap_;  // cells the pile was pushed through
  std::vector<std::uint64_t> touched_;            // on_points' scratch
};

}  // namespace dozer::mapping
