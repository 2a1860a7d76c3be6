#include "dozer/mapping/obstacles.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>

namespace dozer::mapping {

struct ObstacleMap::Impl {
  explicit Impl(double res) : tree(res) {}
  octomap::OcTree tree;
};

ObstacleMap::ObstacleMap(const ObstacleParams& params, double resolution)
    : p_(params), impl_(std::make_unique<Impl>(resolution)) {
  impl_->tree.setProbHit(params.prob_hit);
  impl_->tree.setProbMiss(params.prob_miss);
  impl_->tree.setOccupancyThres(params.occupancy_threshold);
}

ObstacleMap::~ObstacleMap() = default;

void ObstacleMap::insert(const Eigen::Vector3d& p_IS_I, std::span<const ObstaclePoint> points) {
  // Batch as OctoMap does: collect the free and the occupied keys first, update each once.
  octomap::OcTree& tree = impl_->tree;
  const octomap::point3d origin(static_cast<float>(p_IS_I.x()), static_cast<float>(p_IS_I.y()),
                                static_cast<float>(p_IS_I.z()));
  octomap::KeySet free_cells;
  octomap::KeySet occupied_cells;
  octomap::KeyRay ray;
  const double res = tree.getResolution();
  for (const ObstaclePoint& q : points) {
    const octomap::point3d end(q.p_I.x(), q.p_I.y(), q.p_I.z());
    octomap::point3d stop = end;
    if (!q.above_ground) {
      // Clear up to one voxel short of the ground so the ground itself is never cleared.
      const octomap::point3d d = end - origin;
      const double len = d.norm();
      if (len <= 2.0 * res) continue;
      stop = origin + d * static_cast<float>((len - 1.5 * res) / len);
    }
    if (tree.computeRayKeys(origin, stop, ray)) free_cells.insert(ray.begin(), ray.end());
    if (q.above_ground) {
      octomap::OcTreeKey key;
      if (tree.coordToKeyChecked(end, key)) occupied_cells.insert(key);
    }
  }
  for (const auto& k : free_cells) {
    if (occupied_cells.find(k) == occupied_cells.end()) tree.updateNode(k, false, true);
  }
  for (const auto& k : occupied_cells) tree.updateNode(k, true, true);
  tree.updateInnerOccupancy();
}

ObstacleReport ObstacleMap::query(const Eigen::Vector3d& p_IE_I, double heading, double d_L) const {
  const octomap::OcTree& tree = impl_->tree;
  ObstacleReport r;
  const double c = std::cos(heading);
  const double s = std::sin(heading);
  const double w = p_.corridor_half_width;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  // Axis-aligned bounding box of the corridor in I: its corners e ± w·n, e + d_L·dir ± w·n.
  const Eigen::Vector2d dir(c, s);
  const Eigen::Vector2d nrm(-s, c);
  const Eigen::Vector2d e = p_IE_I.head<2>();
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(e + w * nrm), Eigen::Vector2d(e - w * nrm),
                                   Eigen::Vector2d(e + d_L * dir + w * nrm), Eigen::Vector2d(e + d_L * dir - w * nrm)}) {
    x0 = std::min(x0, q.x());
    x1 = std::max(x1, q.x());
    y0 = std::min(y0, q.y());
    y1 = std::max(y1, q.y());
  }
  const octomap::point3d lo(static_cast<float>(x0), static_cast<float>(y0), static_cast<float>(p_IE_I.z() - 0.5));
  const octomap::point3d hi(static_cast<float>(x1), static_cast<float>(y1),
                            static_cast<float>(p_IE_I.z() + p_.corridor_height));
  r.distance = d_L;
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const Eigen::Vector2d q(it.getX(), it.getY());
    const double along = (q - e).dot(dir);
    const double across = (q - e).dot(nrm);
    if (along < 0.0 || along > d_L || std::fabs(across) > w) continue;
    ++r.occupied_voxels;
    r.in_path = true;
    r.distance = std::min(r.distance, along);
  }
  return r;
}

std::size_t ObstacleMap::occupied_leaves() const {
  std::size_t n = 0;
  const octomap::OcTree& tree = impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it)) ++n;
  }
  return n;
}

bool ObstacleMap::save(const std::string& path) const { return impl_->tree.writeBinaryConst(path); }

}  // namespace dozer::mapping
