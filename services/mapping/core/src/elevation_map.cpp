#include "dozer/mapping/elevation_map.hpp"

#include <algorithm>

namespace dozer::mapping {

ElevationMap::ElevationMap(const GridParams& grid, const ForgetParams& forget, TileStore* store)
    : res_(grid.resolution), inv_res_(1.0 / grid.resolution), grid_(grid), forget_(forget), store_(store) {
  tiles_.reserve(static_cast<std::size_t>(grid.max_tiles) * 2);
}

Tile* ElevationMap::tile_slow(const TileKey& key) {
  Tile* tile = nullptr;
  if (const auto it = tiles_.find(key); it != tiles_.end()) {
    tile = it->second.get();
  } else {
    if (tiles_.size() >= static_cast<std::size_t>(grid_.max_tiles)) {
      ++counters_.tile_pool_full;
      return nullptr;
    }
    auto fresh = std::make_unique<Tile>();
    if (store_ != nullptr && store_->load(key, *fresh)) {
      ++counters_.tiles_loaded;
    } else {
      ++counters_.tiles_created;
    }
    fresh->key = key;
    tile = fresh.get();
    tiles_.emplace(key, std::move(fresh));
  }
  cache_[cache_slot(key)] = CacheEntry{key, tile};
  return tile;
}

const Tile* ElevationMap::find_tile(const TileKey& key) const {
  const CacheEntry& e = cache_[cache_slot(key)];
  if (e.tile != nullptr && e.key == key) return e.tile;
  const auto it = tiles_.find(key);
  return it == tiles_.end() ? nullptr : it->second.get();
}

float ElevationMap::variance_at(const Cell& cell, float t, const ForgetParams& f) {
  if (cell.count == 0) return cell.variance;
  const float dt = t > cell.t ? t - cell.t : 0.0F;
  const float grown = cell.variance + static_cast<float>(f.rate) * dt;
  const float bound = std::max(cell.variance, static_cast<float>(f.variance_cap));
  return std::min(grown, bound);
}

std::size_t ElevationMap::evict_far(const Position& p_I) {
  const double half = 0.5 * kTileCells * res_;
  const double d2 = grid_.evict_distance * grid_.evict_distance;
  std::size_t n = 0;
  for (auto it = tiles_.begin(); it != tiles_.end();) {
    const Position c = tile_origin(it->first, res_) + Position(half, half);
    if ((c - p_I).squaredNorm() > d2) {
      if (store_ != nullptr && !store_->save(*it->second)) {
        ++counters_.evict_failed;
        ++it;
        continue;
      }
      CacheEntry& e = cache_[cache_slot(it->first)];
      if (e.tile == it->second.get()) e = CacheEntry{};
      it = tiles_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  counters_.tiles_evicted += n;
  return n;
}

void ElevationMap::save_all() {
  if (store_ == nullptr) return;
  for (const auto& [key, tile] : tiles_) store_->save(*tile);
}

std::vector<TileKey> ElevationMap::take_dirty() {
  std::vector<TileKey> keys;
  for (auto& [key, tile] : tiles_) {
    if (tile->dirty) {
      keys.push_back(key);
      tile->dirty = false;
    }
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace dozer::mapping
