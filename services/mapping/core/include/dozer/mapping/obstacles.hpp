// What stands above the terrain near the machine (a person, another machine), held in an
// octomap::OcTree at the map resolution, in I. Points above an observed cell by more than
// ObstacleParams::height_above_ground mark their voxel occupied; rays to ground points clear
// the voxels they cross (so what moved away disappears). OctoMap stays out of this header.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <span>
#include <string>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/params.hpp"

namespace dozer::mapping {

struct ObstacleReport {
  bool in_path = false;        // an occupied voxel in the blade's corridor within d_L
  double distance = 0.0;       // [m] along the heading from e to the nearest such voxel
  std::size_t occupied_voxels = 0;  // in the corridor
  // The same from ObstacleParams::corridor_start on: what control is told (the voxels nearer
  // than that are the blade's own end plates and masts at the self filter's fringe).
  bool ahead = false;
  double ahead_distance = 0.0;  // [m] along the heading from e (d_L when !ahead)
  // Occupied voxels in the corridor left out as terrain (ObstacleParams::terrain_slope): soil
  // the machine moved (its pile, the heap of a pass) rising from the observed ground.
  std::size_t terrain_voxels = 0;
};

class ObstacleMap {
 public:
  ObstacleMap(const ObstacleParams& params, double resolution);
  ~ObstacleMap();
  ObstacleMap(const ObstacleMap&) = delete;
  ObstacleMap& operator=(const ObstacleMap&) = delete;

  // One frame's obstacle/ground points (CloudIntegrator's list) seen from p_IS_I [m].
  void insert(const Eigen::Vector3d& p_IS_I, std::span<const ObstaclePoint> points);

  // Occupied voxels in the box ahead of e: 0..d_L along the heading, ±corridor_half_width
  // across, from e's height − 0.5 m to + corridor_height. With `map` (the elevation map the
  // points were classified against, same resolution) and terrain_slope > 0, columns of voxels
  // that rise from the observed ground no steeper than soil can stand are terrain, not
  // obstacles (ObstacleParams::terrain_slope; the columns are the map's cells).
  ObstacleReport query(const Eigen::Vector3d& p_IE_I, double heading, double d_L,
                       const ElevationMap* map = nullptr) const;

  std::size_t occupied_leaves() const;
  // Memory the layer holds [bytes]: the octree's nodes and the set of voxels known free.
  std::size_t memory_bytes() const;
  // Drops every voxel whose centre is farther than `distance` [m] in xy from p_I (frame I): the
  // layer keeps the machine's surroundings, as the elevation map keeps its tiles (the pipeline
  // calls it when the map evicts). Returns how many leaves were dropped. O(leaves).
  std::size_t evict_far(const Eigen::Vector2d& p_I, double distance);
  // Writes the tree as an OctoMap binary .bt (for octovis). False on I/O failure.
  bool save(const std::string& path) const;

 private:
  static constexpr int kSupportCells = 2;  // columns beside the corridor that may carry it
  void mark_terrain(const ElevationMap& map) const;
  struct Impl;
  ObstacleParams p_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dozer::mapping
