// The Bayesian elevation map (paper §III.B): world-fixed tiles of kTileCells² cells in I,
// created on first observation, evicted to a TileStore when far from the machine and
// reloaded from it on return, so the worksite is unbounded and memory bounded by max_tiles.
//
// Cell update (Kalman fusion of a measurement h [m] with variance σ² [m²] at map time t [s]):
//   forgetting   P⁻ = min(P + q·(t − t_c), max(P, P_cap))      (never lowers P, bounded)
//   gain         K  = P⁻ / (P⁻ + σ²)
//   update       z ← z + K (h − z),  P ← (1 − K) P⁻,  t_c ← t,  n ← n + 1
// A never-observed cell takes z = h, P = σ². q = ForgetParams::rate, P_cap = variance_cap.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "dozer/mapping/grid.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/mapping/tile.hpp"

namespace dozer::mapping {

struct MapCounters {
  std::uint64_t tiles_created = 0;
  std::uint64_t tiles_loaded = 0;   // from the store
  std::uint64_t tiles_evicted = 0;  // to the store
  std::uint64_t evict_failed = 0;   // evictions refused because the store could not save the tile
  std::uint64_t tile_pool_full = 0; // points dropped: no tile could be made resident
};

class ElevationMap {
 public:
  // `store` may be null (evicted tiles are then lost). It must outlive the map.
  ElevationMap(const GridParams& grid, const ForgetParams& forget, TileStore* store = nullptr);

  double resolution() const { return res_; }          // [m/cell]
  double inv_resolution() const { return inv_res_; }  // [cell/m]
  const ForgetParams& forget() const { return forget_; }

  // Map clock: cells store float seconds since time_origin() [s] (set by the first call of
  // set_time_origin, e.g. the first lidar frame's stamp), so ages keep ms resolution for days.
  void set_time_origin(double t) {
    if (!origin_set_) {
      t_origin_ = t;
      origin_set_ = true;
    }
  }
  bool has_time_origin() const { return origin_set_; }
  double time_origin() const { return t_origin_; }
  float map_time(double t) const { return static_cast<float>(t - t_origin_); }

  // Resident tile of `key`: from memory, else loaded from the store, else created empty.
  // Null when max_tiles are resident (counted). Allocates only when a tile is created.
  Tile* tile_for_update(const TileKey& key) {
    CacheEntry& e = cache_[cache_slot(key)];
    if (e.tile != nullptr && e.key == key) return e.tile;
    return tile_slow(key);
  }
  // Resident tile or null; never loads or creates.
  const Tile* find_tile(const TileKey& key) const;
  // The cell, if its tile is resident (otherwise nothing, even if the store has it).
  const Cell* find_cell(const CellIndex& c) const {
    const Tile* t = find_tile(tile_of(c));
    return t ? &t->cells[static_cast<std::size_t>(offset_in_tile(c))] : nullptr;
  }

  // ForgetParams as the per-point code uses them (float, converted once per frame).
  struct ForgetF {
    explicit ForgetF(const ForgetParams& f)
        : rate(static_cast<float>(f.rate)),
          variance_cap(static_cast<float>(f.variance_cap)),
          gate_sigma(static_cast<float>(f.gate_sigma)),
          reject_inflation(static_cast<float>(f.reject_inflation)),
          gate_min_count(static_cast<std::uint32_t>(f.gate_min_count)),
          gate(f.gate_sigma > 0.0) {}
    float rate, variance_cap, gate_sigma, reject_inflation;
    std::uint32_t gate_min_count;
    bool gate;
  };

  // Fuses one measurement into a cell (equations above). `t` is map time.
  static void fuse(Cell& cell, float h, float var, float t, const ForgetParams& f) { fuse(cell, h, var, t, ForgetF(f)); }
  static void fuse(Cell& cell, float h, float var, float t, const ForgetF& f) {
    if (cell.count == 0) {
      cell.z = h;
      cell.variance = var;
    } else {
      const float dt = t > cell.t ? t - cell.t : 0.0F;
      const float grown = cell.variance + f.rate * dt;
      const float bound = cell.variance > f.variance_cap ? cell.variance : f.variance_cap;
      const float prior = grown < bound ? grown : bound;
      const float k = prior / (prior + var);
      cell.z += k * (h - cell.z);
      cell.variance = (1.0F - k) * prior;
    }
    cell.t = t;
    ++cell.count;
  }

  // fuse() behind the outlier gate of ForgetParams (gate_sigma, gate_min_count,
  // reject_inflation). Returns false when the point was gated (not fused).
  static bool fuse_gated(Cell& cell, float h, float var, float t, const ForgetParams& f) {
    return fuse_gated(cell, h, var, t, ForgetF(f));
  }
  static bool fuse_gated(Cell& cell, float h, float var, float t, const ForgetF& f) {
    if (f.gate && cell.count >= f.gate_min_count && h > cell.z) {
      const float d = h - cell.z;
      const float g = f.gate_sigma;
      if (d * d > g * g * (cell.variance + var)) {
        cell.variance += f.reject_inflation * d * d;
        return false;
      }
    }
    fuse(cell, h, var, t, f);
    return true;
  }

  // A cell's variance after forgetting up to map time t (what a fusion at t would start
  // from); for readers that weigh cells, like the nominal path.
  static float variance_at(const Cell& cell, float t, const ForgetParams& f);

  // Saves to the store and drops every resident tile whose centre is farther than
  // evict_distance from p_I. A tile the store could not save stays resident (counted in
  // evict_failed; the next call tries again), so a full disk never loses map data. Returns how
  // many were evicted.
  std::size_t evict_far(const Position& p_I);
  // Saves every resident tile to the store (shutdown, periodic persistence).
  void save_all();

  std::size_t resident_tiles() const { return tiles_.size(); }
  // Keys of resident tiles changed since the last call, and clears their dirty flags.
  std::vector<TileKey> take_dirty();
  // Marks a tile changed (bumps its revision once per take_dirty cycle).
  static void mark_dirty(Tile& t, float time) {
    if (!t.dirty) {
      t.dirty = true;
      ++t.revision;
    }
    if (time > t.newest_t) t.newest_t = time;
  }
  template <class F>
  void for_each_tile(F&& f) const {
    for (const auto& [key, tile] : tiles_) f(*tile);
  }
  const MapCounters& counters() const { return counters_; }
  MapCounters& counters() { return counters_; }

 private:
  struct CacheEntry {
    TileKey key;
    Tile* tile = nullptr;
  };
  static std::size_t cache_slot(const TileKey& k) {
    return static_cast<std::size_t>(((k.ty & 3) << 2) | (k.tx & 3));
  }
  Tile* tile_slow(const TileKey& key);

  double res_;
  double inv_res_;
  GridParams grid_;
  ForgetParams forget_;
  TileStore* store_;
  double t_origin_ = 0.0;
  bool origin_set_ = false;
  std::unordered_map<TileKey, std::unique_ptr<Tile>, TileKeyHash> tiles_;
  std::array<CacheEntry, 16> cache_{};  // direct-mapped by the tile key's low bits
  MapCounters counters_;
};

}  // namespace dozer::mapping
