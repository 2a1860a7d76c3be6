// Local mirror of the elevation-map tiles around the machine (decoded MapTile samples) and the
// checks of tiles and nominal paths before the control loop uses them (DESIGN §7, issue 5
// item 5, issue 12 item 2). Runs on the DDS thread, never on the real-time thread (it allocates
// and decodes).
//
// Frames and units: tiles and paths are in the worksite frame I [m]; stamps are Unix [ns] on the
// DDS clock (CLOCK_REALTIME), `now_ns` the reader's clock.
//
// Tiles (validate(), then add()): a tile must have exactly the configured geometry — tile_cells
// × tile_cells cells of tile_resolution [m] (a finite resolution), its origin at its key times
// the tile side (within 1 mm) —, a known encoding, at most MAX_DATA_BYTES of data, a revision
// ≥ 1, a stamp no later than now + max_future_stamp, and (once the machine's position is known)
// its centre within keep_radius of the machine. A new key is refused when max_tiles are
// mirrored. Only then is it decoded (the geometry bounds the decoder's memory: 3 layers of
// tile_cells² floats, of which the mirror keeps the elevation layer only). A different map
// epoch drops every mirrored tile (the caller, DdsIntake, lets only the pinned mapping writer
// get that far).
//
// Paths (bounds(), then check()): see PathLimits. check() compares z_G(s) at points `step`
// apart (at most max_check_points of them) with the mirrored cell under each: a path is
// rejected when more than max_bad_fraction of the checked points differ from their cell by more
// than tolerance [m]; points over unobserved or unmirrored cells are not checked, and a path
// with fewer than min_checked checked points is accepted as "unchecked" (the map has not seen
// that ground yet). A path point at arc length s lies at start_xy + s·(cos heading, sin heading).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/control_intake/node.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer/spline/piecewise_cubic.hpp"
#include "dozer/time/never.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::control_rt {

// Bounds of a NominalPath before it is converted or checked against the map (all finite,
// validated when read).
struct PathLimits {
  double max_future_stamp = 1.0;  // [s] header.stamp later than now by more: rejected
  double max_age = 1.5;    // [s] older than this on arrival: rejected (control.modes.max_age_path)
  int max_segments = 256;  // [count] knots (1 .. NominalPath MAX_SEGMENTS)
  double min_knot_spacing = 0.01;     // [m] consecutive knots closer than this: rejected
  double max_s_range = 50.0;          // [m] s_end − first knot
  double max_abs_s = 100.0;           // [m] |first knot|, |s_end|
  double max_abs_z = 1000.0;          // [m] |z_G(s)| over the whole range
  double max_slope = 4.0;             // [1] |dz_G/ds| over the whole range (ledges: 2.6)
  double max_curvature = 100.0;       // [1/m] |d²z_G/ds²| over the whole range
  double max_start_distance = 150.0;  // [m] start (xy) from the machine, once its position is known
};

struct MapCheckParams {
  bool enabled = true;
  double tolerance = 0.15;        // [m] |z_G(s) − cell z| above this is a bad point
  double max_bad_fraction = 0.2;  // [-] more bad points than this fraction: path rejected
  double step = 0.2;              // [m] arc-length step of the checked points
  int min_checked = 5;            // fewer checked points: accepted unchecked
  int max_check_points = 2000;    // [count] points checked per path at most
  double keep_radius = 150.0;     // [m] tiles whose centre is farther from the machine are evicted
  // Tiles.
  int tile_cells = 64;           // cells per tile side (dozer-mapping's kTileCells)
  double tile_resolution = 0.2;  // [m/cell] (mapping.map.resolution)
  int max_tiles = 600;  // tiles mirrored at most (≈ π·keep_radius² / side², plus the rim)
  double max_future_stamp = 1.0;  // [s] tile stamp later than now by more: rejected
  int max_tiles_per_wake = 32;    // samples taken per wake-up of the tile reader (the rest waits)
  PathLimits path;                // `map_check.path:`
};
void read(const config::Node& n, PathLimits& p);
void read(const config::Node& n, MapCheckParams& p);

using control_intake::PathBuffer;  // node.hpp

struct PathCheck {
  int checked = 0;           // points over observed mirrored cells
  int bad = 0;               // of those, beyond the tolerance
  double max_abs_dev = 0.0;  // [m]
  bool accepted = true;
};

// Why a tile or path was refused (DdsIntake counts each in Health).
enum class TileReject : std::uint8_t {
  kNone,
  kGeometry,  // cells, resolution, origin vs key, encoding, size, revision 0
  kFar,       // centre beyond keep_radius from the machine
  kStamp,     // stamp in the future
  kWriter,    // not the pinned mapping writer (DdsIntake)
  kFull,      // max_tiles mirrored, new key
  kDecode,    // the codec refused the data
};
enum class PathReject : std::uint8_t {
  kNone,
  kStamp,   // in the future or older than max_age
  kShape,   // knot count, spacing, s range
  kValues,  // non-finite or out-of-bounds coefficients, start, heading, z_G, slope, curvature
  kFar,     // start beyond max_start_distance from the machine
  kMap,     // z_G disagrees with the mirrored terrain (check())
  kWriter,  // not from the mapping participant (DdsIntake)
};
const char* to_string(TileReject r);
const char* to_string(PathReject r);

struct TileVerdict {
  TileReject reason = TileReject::kNone;
  std::string detail;  // one line with the offending numbers, empty when ok
  explicit operator bool() const { return reason == TileReject::kNone; }
};
struct PathVerdict {
  PathReject reason = PathReject::kNone;
  std::string detail;
  explicit operator bool() const { return reason == PathReject::kNone; }
};

class MapMirror {
 public:
  explicit MapMirror(const MapCheckParams& p = {}) : p_(p) {}

  // The cheap checks of a tile (geometry, stamp, distance, capacity), before any decoding.
  TileVerdict validate(const dozer_msgs::msg::MapTile& msg, std::int64_t now_ns) const;
  // validate(), then decodes and stores the tile (replacing the key's older revision — unless
  // the older-revision tile has a newer stamp, i.e. dozer-mapping rebuilt it without a store —;
  // a different map epoch first drops all mirrored tiles). A refused tile leaves the mirror as
  // it was.
  TileVerdict add(const dozer_msgs::msg::MapTile& msg, std::int64_t now_ns);
  // The machine's position (x, y) [m] in I, for the distance checks and evict_far.
  void set_machine(double x, double y);
  // Drops tiles whose centre is farther than keep_radius from (x, y) [m] in I. This is the
  // mirror's only eviction: when dozer-mapping evicts a tile to its store it unregisters the
  // tile's DDS instance, and the feed's take() consumes that notice (freeing the reader's
  // instance) without touching the mirrored copy, which is still the tile's newest state.
  std::size_t evict_far(double x, double y);
  // Drops every tile and adopts `epoch`.
  void reset(std::uint32_t epoch);
  // Elevation [m] of the observed cell holding (x, y), or NaN.
  double elevation(double x, double y) const;
  // The bounds of p.path on a path message (stamp against now_ns, start against the machine).
  PathVerdict bounds(const dozer_msgs::msg::NominalPath& msg, std::int64_t now_ns) const;
  // The converted path against the mirrored terrain (at most max_check_points points).
  PathCheck check(const PathBuffer& path) const;

  std::size_t tiles() const { return tiles_.size(); }
  std::uint32_t epoch() const { return epoch_; }
  const MapCheckParams& params() const { return p_; }

 private:
  struct Tile {
    std::uint64_t revision = 0;
    std::int64_t stamp_ns = 0;  // [ns] Unix, MapTile.stamp (newest observation in the tile)
    double origin_x = 0.0, origin_y = 0.0;
    std::vector<float> z;  // [m] tile_cells², row-major, x fastest; NaN = unobserved
  };
  bool near_machine(double x, double y, double radius) const;

  MapCheckParams p_;
  std::uint32_t epoch_ = 0;
  bool machine_known_ = false;
  double machine_x_ = 0.0, machine_y_ = 0.0;
  std::map<std::pair<std::int32_t, std::int32_t>, Tile> tiles_;
};

}  // namespace dozer::control_rt
