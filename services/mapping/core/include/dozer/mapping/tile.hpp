// One tile of the elevation map (kTileCells² cells) and the store that holds tiles evicted
// from memory. Cell values are in I: elevation [m], variance [m²] of the elevation, time of the
// last update [s] on the map's clock (ElevationMap::time_origin() + t).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>

#include "dozer/mapping/grid.hpp"

namespace dozer::mapping {

// 16 bytes: one cache line holds four; a point's update touches one.
struct Cell {
  float z = std::numeric_limits<float>::quiet_NaN();  // [m] NaN while never observed
  float variance = 0.0F;                              // [m²]
  float t = 0.0F;                                     // [s] map time of the last update
  std::uint32_t count = 0;                            // observations fused
  bool observed() const { return count != 0; }
};

struct Tile {
  TileKey key;
  std::array<Cell, kCellsPerTile> cells{};
  std::uint64_t revision = 0;  // increases with every change (published tiles carry it)
  bool dirty = false;          // changed since the last take_dirty()
  float newest_t = 0.0F;       // [s] map time of the newest update in the tile
};

// Where tiles go when evicted and come back from. The service implements it with files;
// tests use InMemoryTileStore. Called from the processing thread only.
class TileStore {
 public:
  virtual ~TileStore() = default;
  // Fills `out` (key included) and returns true if the store has the tile.
  virtual bool load(const TileKey& key, Tile& out) = 0;
  // Writes the tile; false when it could not (the map then keeps it resident and retries).
  virtual bool save(const Tile& tile) = 0;
};

class InMemoryTileStore final : public TileStore {
 public:
  bool load(const TileKey& key, Tile& out) override {
    const auto it = tiles_.find(key);
    if (it == tiles_.end()) return false;
    out = *it->second;
    return true;
  }
  bool save(const Tile& tile) override {
    tiles_[tile.key] = std::make_unique<Tile>(tile);
    return true;
  }
  std::size_t size() const { return tiles_.size(); }

 private:
  std::map<TileKey, std::unique_ptr<Tile>> tiles_;
};

}  // namespace dozer::mapping
