#include "dozer/mapping/obstacles.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <vector>

namespace dozer::mapping {

struct ObstacleMap::Impl {
  explicit Impl(double res) : tree(res) {}
  // Inner nodes are brought up to date before the tree is read (query, save), not after every
  // frame: updateInnerOccupancy() walks the whole tree, and a frame's batch only touches leaves
  // (lazy evaluation, as OctoMap's batch insertion does). Leaf occupancy, which query() reads,
  // is exact either way.
  void refresh() {
    if (!inner_stale) return;
    tree.updateInnerOccupancy();
    inner_stale = false;
  }
  octomap::OcTree tree;
  bool inner_stale = false;
  // One frame's batch as Morton codes of the voxel keys, sorted: each voxel is updated once,
  // and in the tree's own order (neighbouring updates share their path from the root).
  std::vector<std::uint64_t> free_codes, occupied_codes, free_only;
  octomap::KeyRay ray;
};

namespace {

// Interleaves the three 16-bit key components into a 48-bit Morton code (x lowest).
std::uint64_t spread(std::uint64_t v) {
  v &= 0xFFFF;
  v = (v | (v << 16)) & 0x0000FF0000FFULL;
  v = (v | (v << 8)) & 0x00F00F00F00FULL;
  v = (v | (v << 4)) & 0x0C30C30C30C3ULL;
  v = (v | (v << 2)) & 0x249249249249ULL;
  return v;
}
std::uint64_t compact(std::uint64_t v) {
  v &= 0x249249249249ULL;
  v = (v | (v >> 2)) & 0x0C30C30C30C3ULL;
  v = (v | (v >> 4)) & 0x00F00F00F00FULL;
  v = (v | (v >> 8)) & 0x0000FF0000FFULL;
  v = (v | (v >> 16)) & 0xFFFF;
  return v;
}
std::uint64_t morton(const octomap::OcTreeKey& k) {
  return spread(k[0]) | (spread(k[1]) << 1) | (spread(k[2]) << 2);
}
octomap::OcTreeKey key_of(std::uint64_t m) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(compact(m)),
                            static_cast<octomap::key_type>(compact(m >> 1)),
                            static_cast<octomap::key_type>(compact(m >> 2)));
}
void sort_unique(std::vector<std::uint64_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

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
  auto& free_codes = impl_->free_codes;
  auto& occupied_codes = impl_->occupied_codes;
  octomap::KeyRay& ray = impl_->ray;
  free_codes.clear();
  occupied_codes.clear();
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
    if (tree.computeRayKeys(origin, stop, ray)) {
      for (const octomap::OcTreeKey& k : ray) free_codes.push_back(morton(k));
    }
    if (q.above_ground) {
      octomap::OcTreeKey key;
      if (tree.coordToKeyChecked(end, key)) occupied_codes.push_back(morton(key));
    }
  }
  sort_unique(free_codes);
  sort_unique(occupied_codes);
  auto& free_only = impl_->free_only;  // a voxel hit in this frame is not also cleared
  free_only.clear();
  std::set_difference(free_codes.begin(), free_codes.end(), occupied_codes.begin(),
                      occupied_codes.end(), std::back_inserter(free_only));
  for (const std::uint64_t m : free_only) tree.updateNode(key_of(m), false, true);
  for (const std::uint64_t m : occupied_codes) tree.updateNode(key_of(m), true, true);
  impl_->inner_stale = true;
}

ObstacleReport ObstacleMap::query(const Eigen::Vector3d& p_IE_I, double heading, double d_L) const {
  impl_->refresh();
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
  for (const Eigen::Vector2d& q :
       {Eigen::Vector2d(e + w * nrm), Eigen::Vector2d(e - w * nrm),
        Eigen::Vector2d(e + d_L * dir + w * nrm), Eigen::Vector2d(e + d_L * dir - w * nrm)}) {
    x0 = std::min(x0, q.x());
    x1 = std::max(x1, q.x());
    y0 = std::min(y0, q.y());
    y1 = std::max(y1, q.y());
  }
  const octomap::point3d lo(static_cast<float>(x0), static_cast<float>(y0),
                            static_cast<float>(p_IE_I.z() - 0.5));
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

bool ObstacleMap::save(const std::string& path) const {
  impl_->refresh();
  return impl_->tree.writeBinaryConst(path);
}

}  // namespace dozer::mapping
