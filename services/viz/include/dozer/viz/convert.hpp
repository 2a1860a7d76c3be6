// dozer-viz's conversions: dozer's own messages → the standard types the robotics ecosystem's
// viewers draw (Foxglove, RViz, PlotJuggler). Pure functions and one map mirror; no DDS here.
//
// Frames (REP-105 names; docs/visualization.md):
//   map        the worksite frame I (ENU at the geodetic origin, DESIGN §3)
//   odom       = map (dozer's EKF fuses RTK GNSS: no separate drifting odometry frame), identity
//   base_link  the vehicle frame V (pose_IV of VehicleState)
//   lidar      the lidar frame s (the machine file's lidar mount X_VS, static under base_link),
//              named as the clouds' header.frame_id (viz.lidar_frame, default "s")
//   blade      the cutting-edge frame e (pose_IE of VehicleState), under base_link
// Units SI; angles as quaternions; stamps from the source messages.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "dozer_msgs/msg/Health.h"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"
#include "dozer_msgs/msg/VehicleState.h"
#include "foxglove_msgs/msg/Grid.h"
#include "geometry_msgs/msg/PolygonStamped.h"
#include "nav_msgs/msg/Path.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace dozer::viz {

struct Frames {
  std::string map = "map", odom = "odom", base = "base_link", lidar = "lidar", blade = "blade";
};

// map → odom (identity), odom → base_link (pose_IV), base_link → lidar (X_VS), base_link →
// blade (pose_IV⁻¹ · pose_IE), stamped with the state's stamp. False (out untouched) when the
// state's poses are not finite unit quaternions.
bool to_tf(const dozer_msgs::msg::VehicleState& state, const Eigen::Isometry3d& X_VS,
           const Frames& frames, tf2_msgs::msg::TFMessage& out);

// The nominal path as poses every `step` [m] along its heading from its start (z = z_G(s), the
// orientation along the path's slope), in `frames.map`. False (out cleared, header set) when the
// path is invalid or its curve does not convert.
bool to_path(const dozer_msgs::msg::NominalPath& path, double step, const Frames& frames,
             nav_msgs::msg::Path& out);

// The cutting edge as a closed polygon in `frames.map`: the blade's width across at the edge,
// and `height` [m] up the blade face (a thin rectangle in the blade's plane). False when the
// state's edge pose is not finite.
bool to_blade(const dozer_msgs::msg::VehicleState& state, double width, double height,
              const Frames& frames, geometry_msgs::msg::PolygonStamped& out);

// Health of every service → one DiagnosticStatus each (name = service, hardware_id = host,
// level OK / WARN (starting, degraded, stopping) / ERROR (fault) / STALE (older than
// `stale_ns`), message = the faults or "ok", values = the counters and gauges).
void to_diagnostics(const std::vector<dozer_msgs::msg::Health>& health,
                    const std::vector<std::int64_t>& received_ns, std::int64_t now_ns,
                    std::int64_t stale_ns, const Frames& frames,
                    diagnostic_msgs::msg::DiagnosticArray& out);

// The decoded elevation of the newest tile per key (map epoch changes clear it), drawn as a
// foxglove_msgs/Grid: one float32 field "elevation" [m] (NaN: not observed) in `frames.map`.
class ElevationMirror {
 public:
  // Bounded: at most `max_tiles` tiles are kept (the farthest from the last grid centre go first).
  explicit ElevationMirror(std::size_t max_tiles = 4096) : max_tiles_(max_tiles) {}
  // False (mirror unchanged) when the tile does not decode or is older than the one kept.
  bool on_tile(const dozer_msgs::msg::MapTile& tile);
  // The square of side 2·half_size [m] centred on (cx, cy) [m in I] at the tiles' resolution.
  // False (out untouched) without any tile.
  bool to_grid(double cx, double cy, double half_size, std::int64_t stamp_ns, const Frames& frames,
               foxglove_msgs::msg::Grid& out);
  std::size_t tiles() const { return tiles_.size(); }
  std::uint64_t rejected() const { return rejected_; }

 private:
  struct Tile {
    std::uint64_t revision = 0;
    double origin_x = 0.0, origin_y = 0.0;
    std::uint16_t nx = 0, ny = 0;
    std::vector<float> z;
  };
  std::size_t max_tiles_;
  std::map<std::pair<std::int32_t, std::int32_t>, Tile> tiles_;
  std::uint32_t epoch_ = 0;
  float resolution_ = 0.0F;
  double last_cx_ = 0.0, last_cy_ = 0.0;
  std::uint64_t rejected_ = 0;
};

}  // namespace dozer::viz
