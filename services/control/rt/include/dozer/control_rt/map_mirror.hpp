// Local mirror of the elevation-map tiles around the machine (decoded MapTile samples) and the
// check of a nominal path against it before the control loop uses the path (DESIGN §7, issue 5
// item 5). Runs on the DDS thread, never on the real-time thread (it allocates and decodes).
//
// Frames and units: tiles and paths are in the worksite frame I [m]. A path point at arc length s
// lies at start_xy + s·(cos heading, sin heading); its elevation z_G(s) is compared with the
// mirrored cell under it. A path is rejected when more than max_bad_fraction of the checked
// points differ from their cell by more than tolerance [m]; points over unobserved or
// unmirrored cells are not checked, and a path with fewer than min_checked checked points is
// accepted as "unchecked" (the map has not seen that ground yet).
#pragma once

#include <cstdint>
#include <map>
#include <utility>

#include "dozer/config/config.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer/time/never.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::control_rt {

struct MapCheckParams {
  bool enabled = true;
  double tolerance = 0.15;        // [m] |z_G(s) − cell z| above this is a bad point
  double max_bad_fraction = 0.2;  // [-] more bad points than this fraction: path rejected
  double step = 0.2;              // [m] arc-length step of the checked points
  int min_checked = 5;            // fewer checked points: accepted unchecked
  double keep_radius = 150.0;     // [m] tiles whose centre is farther from the machine are evicted
};
void read(const config::Node& n, MapCheckParams& p);

using control_intake::PathBuffer;  // node.hpp

struct PathCheck {
  int checked = 0;           // points over observed mirrored cells
  int bad = 0;               // of those, beyond the tolerance
  double max_abs_dev = 0.0;  // [m]
  bool accepted = true;
};

class MapMirror {
 public:
  explicit MapMirror(const MapCheckParams& p = {}) : p_(p) {}

  // Decodes and stores a tile (replacing the key's older revision — unless the older-revision
  // tile has a newer stamp, i.e. dozer-mapping rebuilt it without a store —; a newer map epoch
  // drops all tiles of older epochs). Returns the decoder's result; a bad tile leaves the mirror
  // as it was.
  maptile::Result add(const dozer_msgs::msg::MapTile& msg);
  // Drops tiles whose centre is farther than keep_radius from (x, y) [m] in I. This is the
  // mirror's only eviction: when dozer-mapping evicts a tile to its store it unregisters the
  // tile's DDS instance, and the feed's take() consumes that notice (freeing the reader's
  // instance) without touching the mirrored copy, which is still the tile's newest state.
  std::size_t evict_far(double x, double y);
  // Elevation [m] of the observed cell holding (x, y), or NaN.
  double elevation(double x, double y) const;
  PathCheck check(const PathBuffer& path) const;

  std::size_t tiles() const { return tiles_.size(); }
  std::uint32_t epoch() const { return epoch_; }
  const MapCheckParams& params() const { return p_; }

 private:
  struct Tile {
    std::uint64_t revision = 0;
    std::int64_t stamp_ns = 0;  // [ns] Unix, MapTile.stamp (newest observation in the tile)
    double origin_x = 0.0, origin_y = 0.0;
    float resolution = 0.2F;
    maptile::TileLayers layers;
  };
  MapCheckParams p_;
  std::uint32_t epoch_ = 0;
  std::map<std::pair<std::int32_t, std::int32_t>, Tile> tiles_;
};

}  // namespace dozer::control_rt
