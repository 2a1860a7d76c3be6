// Ray intersections with the primitive shapes the lidar sees besides the terrain: the blade
// plate and pile faces (parallelograms), masts and push arms (capsules), and the dust region
// (an oriented box). All in one frame (I in the simulator); a ray is o + t·d with unit d, and
// each function returns the smallest t > t_min [m] at which the ray enters the shape.
#pragma once

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dozer/sim/plant.hpp"

namespace dozer::sim::sensors {

struct RayHit {
  double t = 0.0;                                    // [m] along the unit direction
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();      // unit surface normal (any side)
};

// Parallelogram corner + a·edge_u + b·edge_v, a, b ∈ [0, 1]. Degenerate (zero-area) quads are
// never hit.
std::optional<RayHit> intersect(const Quad& q, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_min = 0.0);

// Capsule: points within radius of the segment a–b.
std::optional<RayHit> intersect(const Capsule& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_min = 0.0);

// Oriented box: X_IB places the box frame, half_extent along its axes. Returns the entry and
// exit parameters [t0, t1] (t0 clamped to >= 0) when the ray passes through it.
struct Interval {
  double t0 = 0.0;
  double t1 = 0.0;
};
std::optional<Interval> intersect_box(const Eigen::Isometry3d& X_IB, const Eigen::Vector3d& half_extent,
                                      const Eigen::Vector3d& o, const Eigen::Vector3d& d);

}  // namespace dozer::sim::sensors
