// World-fixed grid of the elevation map in frame I (worksite ENU), after grid_map: an integer
// cell `CellIndex` and a metric `Position` are different types with one bridge each way.
//
// Cell (ix, iy) covers [ix·res, (ix+1)·res) × [iy·res, (iy+1)·res) [m]; its centre is at
// ((ix + ½)·res, (iy + ½)·res). Tiles group kTileCells × kTileCells cells: tile (tx, ty) =
// (floor(ix / kTileCells), floor(iy / kTileCells)), its lower-left corner at tx·kTileCells·res
// (the MapTile IDL's tile_ix/tile_iy and origin_x/origin_y).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <functional>

namespace dozer::mapping {

inline constexpr int kTileShift = 6;
inline constexpr int kTileCells = 1 << kTileShift;  // 64 cells per tile side
inline constexpr int kTileMask = kTileCells - 1;
inline constexpr int kCellsPerTile = kTileCells * kTileCells;

using Position = Eigen::Vector2d;  // [m] x, y in I

struct CellIndex {
  std::int32_t ix = 0;
  std::int32_t iy = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

struct TileKey {
  std::int32_t tx = 0;
  std::int32_t ty = 0;
  friend bool operator==(const TileKey&, const TileKey&) = default;
  friend bool operator<(const TileKey& a, const TileKey& b) {
    return a.tx != b.tx ? a.tx < b.tx : a.ty < b.ty;
  }
};

struct TileKeyHash {
  std::size_t operator()(const TileKey& k) const {
    return std::hash<std::uint64_t>{}((static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.tx)) << 32) |
                                      static_cast<std::uint32_t>(k.ty));
  }
};

// Position → the cell that contains it. res [m/cell].
inline CellIndex index_of(const Position& p, double res) {
  return {static_cast<std::int32_t>(std::floor(p.x() / res)),
          static_cast<std::int32_t>(std::floor(p.y() / res))};
}
// Cell → its centre.
inline Position center_of(const CellIndex& c, double res) {
  return {(c.ix + 0.5) * res, (c.iy + 0.5) * res};
}

inline TileKey tile_of(const CellIndex& c) { return {c.ix >> kTileShift, c.iy >> kTileShift}; }
// Offset of a cell inside its tile, row-major with x fastest (the codec's layout).
inline int offset_in_tile(const CellIndex& c) {
  return ((c.iy & kTileMask) << kTileShift) | (c.ix & kTileMask);
}
inline CellIndex first_cell(const TileKey& k) { return {k.tx * kTileCells, k.ty * kTileCells}; }
// Lower-left corner of a tile in I [m].
inline Position tile_origin(const TileKey& k, double res) {
  return {k.tx * kTileCells * res, k.ty * kTileCells * res};
}

}  // namespace dozer::mapping
