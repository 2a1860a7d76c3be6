// The mapping pipeline of dozer-mapping without DDS endpoints or threads: vehicle states and
// lidar frames in; changed tiles (MapTile messages), nominal paths (NominalPath messages) and
// counters out; tiles evicted to and persisted in an optional FileTileStore. The service
// (service.hpp) runs it on its worker thread; the in-process simulator tests drive it directly.
// Times are seconds on the clock of the vehicle states and lidar stamps (Unix seconds in the
// service, plant time in the simulator).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dozer/design/grid.hpp"
#include "dozer/mapping/cloud_msg.hpp"
#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/file_store.hpp"
#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/nominal_path.hpp"
#include "dozer/mapping/obstacles.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/mapping/pose_history.hpp"
#include "dozer/maptile/codec.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"
#include "dozer_msgs/msg/VehicleState.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace dozer::mapping {

class PclCloudFilter;

enum class FilterBackend { kPcl, kFast };

// The pose gate's verdict on one VehicleState (docs/mapping.md "Pose gate"), in test order.
enum class PoseVerdict : std::uint8_t {
  kOk,            // into the pose history
  kNotLocalized,  // not LOC_OK (uninitialized, converging, failed; dead reckoning unless PoseParams::dead_reckoning)
  kInvalid,       // a non-finite position, attitude or covariance entry, no unit quaternion (vehicle
                  // or blade), a vehicle or blade position beyond mapping.pose.max_position, or the
                  // blade farther than mapping.pose.max_edge_distance from the vehicle
  kCovariance,    // a negative variance, or a 1σ beyond mapping.pose.max_position/attitude_sigma
  kFuture,        // stamped more than mapping.pose.max_future ahead of the receiver's clock
  kOutOfOrder,    // passed the gate but not newer than the newest state in the history
};
inline constexpr std::size_t kPoseVerdicts = 6;
const char* to_string(PoseVerdict v);

struct PipelineCounters {
  PointCounters points;           // per reason, all frames
  std::uint64_t frames = 0;       // integrated
  std::uint64_t frames_refused = 0;  // malformed PointCloud2, or not in the lidar's frame
  std::uint64_t frames_refused_frame_id = 0;  // of those: header.frame_id ≠ the configured lidar frame
  std::uint64_t tiles_sent = 0;   // MapTile messages produced
  std::uint64_t tiles_failed = 0; // encoder refused a tile
  std::uint64_t paths = 0;        // nominal paths fitted
  std::uint64_t paths_invalid = 0;
  std::uint64_t paths_confirmed = 0;  // paths that re-sent the path in use (path.confirm_tolerance)
  std::array<std::uint64_t, kPoseVerdicts> states{};  // vehicle states offered, per PoseVerdict
  std::uint64_t history_resets = 0;  // pose history cleared: its newest state lay in the future (clock step)
  double newest_lidar_stamp = 0.0;  // [s] newest frame integrated (0: none)
  double last_frame_s = 0.0;      // [s] processing time of the last frame (set by the caller)
};

class MappingPipeline {
 public:
  // `store` may be null (no persistence; evicted tiles are then lost). It must outlive this.
  MappingPipeline(const MappingParams& params, FilterBackend backend, FileTileStore* store = nullptr);
  ~MappingPipeline();
  MappingPipeline(const MappingPipeline&) = delete;
  MappingPipeline& operator=(const MappingPipeline&) = delete;

  // Sets the map clock's origin [s] now (the service: wall clock at start, so reloaded tiles
  // get their times) and reloads every stored tile, marking them changed so the first
  // take_tiles() publishes the whole stored map. Returns how many tiles were loaded.
  std::size_t start(double t_origin);

  // A sample straight into the pose history (in-process tests; no gate but push()'s own).
  void add_state(const VehicleSample& s) { history_.push(s); }
  // A vehicle state from the wire through the pose gate (gate_pose) into the history, counted
  // per verdict. `now` [s]: the receiver's clock on the stamps' time base (the service: Unix
  // seconds); NaN skips the future test. Only kOk states place lidar points, so nothing is
  // fused, and so nothing persisted, before localization converged (LOC_OK). When the history's
  // newest state lies more than max_future ahead of `now` (the clocks stepped back), the history
  // is cleared first (history_resets), so a clock step cannot freeze it either.
  PoseVerdict offer_state(const dozer_msgs::msg::VehicleState& msg, double now);
  const PoseHistory& history() const { return history_; }
  // True once the vehicle states reach the end of a frame stamped `stamp` [s] (its start, the
  // scan taking frame_span_max()): the frame can be integrated with poses on both sides of every
  // point. A frame waits for this at most intake.pose_wait.
  static constexpr double kFrameSpan = 0.05;  // [s] 20 Hz (the YVT-35LX): the least span assumed
  bool covers(double stamp) const {
    const auto newest = history_.newest_t();
    return newest && *newest >= stamp + frame_span_;
  }
  // [s] The longest point-time span of the frames seen so far, at least kFrameSpan (a 10 Hz
  // spinning lidar's frames span 0.1 s).
  double frame_span_max() const { return frame_span_; }

  // One frame from the wire: conversion, filtering by the backend, integration, obstacles,
  // eviction. Returns "" or why the message was refused.
  std::string integrate(const sensor_msgs::msg::PointCloud2& msg);
  // The frame every PointCloud2 must be in (header.frame_id; the lidar frame s whose mount the
  // machine file gives). Empty (the default): not checked. A cloud in another frame would be
  // placed with the wrong mount, so it is refused (counted in frames_refused_frame_id).
  void set_lidar_frame(std::string frame_id) { lidar_frame_ = std::move(frame_id); }
  // One frame already in SoA form (in-process simulator); `cloud.prefilter` is filled by the
  // PCL backend, left empty by the fast one.
  FrameResult integrate(CloudBuffer& cloud);

  // Resident tiles whose newest revision has not been handed out yet, as messages (stamp =
  // newest update in the tile, age relative to it), appended to `out` in key order: tiles
  // changed since the last call, tiles reloaded from the store after an eviction and tiles whose
  // last message was not delivered (publish_failed). Returns how many. Each key enters the
  // published set with its revision.
  std::size_t take_tiles(std::vector<dozer_msgs::msg::MapTile>& out, const maptile::EncodeOptions& options = {});
  // The cut/fill twin of a resident tile (rt/dozer/map/cutfill, docs/design.md "Cut/fill"):
  // the same key, placement, stamp and revision as `tile` (a message take_tiles just handed
  // out), with z = map − design [m] at each cell centre (> 0 above grade: to cut; < 0 below it:
  // to fill), the map cell's variance [m²] and age [s]; a cell not observed or outside the design
  // is empty. False when the tile is not resident, no cell lies inside the design, or the
  // encoder refused it.
  bool cut_fill_tile(const dozer_msgs::msg::MapTile& tile, const design::DesignGrid& design,
                     const maptile::EncodeOptions& options, dozer_msgs::msg::MapTile& out) const;
  // Keys of the published set that are no longer resident (evicted to the store since),
  // appended to `out` in key order; they leave the set. The service unregisters their DDS
  // instances, so the writer's instances stay bounded by the resident tiles; when such a tile
  // comes back (reloaded and changed) take_tiles hands it out again, its revision continuing.
  // Returns how many.
  std::size_t take_evicted(std::vector<TileKey>& out);
  // The message take_tiles handed out for `key` was not delivered (the writer refused it): the
  // next take_tiles offers the tile again. The key stays in the published set.
  void publish_failed(const TileKey& key);
  // Tiles in the published set (handed out and not yet taken by take_evicted).
  std::size_t published_tiles() const { return published_.size(); }
  // Fits the nominal path from the newest vehicle state (e, heading = yaw of V), with the
  // obstacle layer's verdict for the corridor ahead of e (path_obstacle()). Nothing before any
  // state.
  const NominalPath* fit_path();
  // The obstacle layer's verdict now for the corridor ahead of the newest vehicle state's edge
  // (ObstacleMap::query over d_L); `ahead_distance` [m] from e along the heading to the nearest
  // occupied voxel's near face from corridor_start on. Nothing before any state, or with the
  // layer disabled.
  std::optional<ObstacleReport> obstacle_now() const;
  // The verdict the last fit_path() used (in_path false before any fit).
  const ObstacleReport& path_obstacle() const { return path_obstacle_; }
  // True when obstacle_now().ahead differs from path_obstacle().ahead: the caller fits and
  // publishes a path at once instead of waiting for the period, so control hears of an
  // obstacle (and of its leaving) one frame after the layer does.
  bool obstacle_changed() const;
  // The path as a message; newest_lidar_stamp = newest frame integrated; obstacle and
  // obstacle_s from path_obstacle() (ahead, ahead_distance).
  void to_msg(const NominalPath& path, dozer_msgs::msg::NominalPath& msg) const;

  // Writes changed tiles to the store (no-op without one). Returns how many.
  std::size_t persist();

  const ElevationMap& map() const { return map_; }
  ElevationMap& map() { return map_; }
  const ObstacleMap& obstacles() const { return obstacles_; }
  // The obstacle layer's points of the last frame integrated (frame I; within obstacle.max_range;
  // above_ground: left out of the map). The as-built survey takes the blade's heap from them.
  const std::vector<ObstaclePoint>& frame_obstacle_points() const { return obstacle_points_; }
  const PipelineCounters& counters() const { return counters_; }
  PipelineCounters& counters() { return counters_; }
  const MappingParams& params() const { return p_; }
  FilterBackend backend() const { return backend_; }

 private:
  FrameResult integrate_view(const CloudView& view, double stamp);

  MappingParams p_;
  FilterBackend backend_;
  FileTileStore* store_;
  ElevationMap map_;
  CloudIntegrator integrator_;
  ObstacleMap obstacles_;
  NominalPathFitter fitter_;
  PoseHistory history_;
  std::unique_ptr<PclCloudFilter> pcl_;
  CloudBuffer buffer_;
  double frame_span_ = kFrameSpan;
  std::vector<ObstaclePoint> obstacle_points_;
  PipelineCounters counters_;
  std::string lidar_frame_;  // "" : any
  ObstacleReport path_obstacle_;  // of the last fit_path()
  std::map<TileKey, std::uint64_t> published_;  // key → revision handed out (0: offer again)
  std::vector<TileKey> offer_;                  // take_tiles' scratch
};

// VehicleState (DDS, quaternions x, y, z, w) → the core's sample (Eigen), t [s] Unix.
VehicleSample from_msg(const dozer_msgs::msg::VehicleState& msg);
// The pose gate: whether a vehicle state may place lidar points (kOk) or why not. `now` as in
// MappingPipeline::offer_state. Never kOutOfOrder (that is the history's verdict).
PoseVerdict gate_pose(const dozer_msgs::msg::VehicleState& msg, const PoseParams& p, double now);

}  // namespace dozer::mapping
