#include "dozer/mapping/obstacles.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <vector>

namespace dozer::mapping {

namespace {

// OctoMap's keys cover ±32768 voxels around the origin, and coordToKeyChecked casts to int
// before its range check: a coordinate far outside (or non-finite) is undefined behaviour there
// (found by fuzz_mapping_intake under UBSan), so such coordinates never reach the tree.
template <class V>
bool in_key_range(const V& p, double resolution) {
  const double limit = 32000.0 * resolution;
  for (int k = 0; k < 3; ++k) {
    const double v = static_cast<double>(p[k]);
    if (!std::isfinite(v) || std::fabs(v) >= limit) return false;
  }
  return true;
}

// A set of voxel Morton codes (open addressing, linear probing, backward-shift erase): the
// free voxels at the clamping minimum, asked about for every voxel of every clearing ray.
class CodeSet {
 public:
  bool contains(std::uint64_t c) const {
    if (slots_.empty()) return false;
    for (std::size_t i = slot(c);; i = (i + 1) & mask_) {
      if (slots_[i] == c) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }
  void insert(std::uint64_t c) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    std::size_t i = slot(c);
    while (slots_[i] != kEmpty) {
      if (slots_[i] == c) return;
      i = (i + 1) & mask_;
    }
    slots_[i] = c;
    ++size_;
  }
  void erase(std::uint64_t c) {
    if (slots_.empty()) return;
    std::size_t i = slot(c);
    while (slots_[i] != c) {
      if (slots_[i] == kEmpty) return;
      i = (i + 1) & mask_;
    }
    // Backward shift: move later entries of the probe run into the hole.
    for (std::size_t j = (i + 1) & mask_; slots_[j] != kEmpty; j = (j + 1) & mask_) {
      const std::size_t home = slot(slots_[j]);
      if (((j - home) & mask_) >= ((j - i) & mask_)) {
        slots_[i] = slots_[j];
        i = j;
      }
    }
    slots_[i] = kEmpty;
    --size_;
  }

  // Keeps the codes keep(c) is true for (evict_far).
  template <class Keep>
  void retain(Keep keep) {
    std::vector<std::uint64_t> old;
    old.swap(slots_);
    slots_.assign(old.size(), kEmpty);
    size_ = 0;
    for (const std::uint64_t c : old) {
      if (c != kEmpty && keep(c)) insert(c);
    }
  }
  std::size_t bytes() const { return slots_.capacity() * sizeof(std::uint64_t); }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no 48-bit code is this
  std::size_t slot(std::uint64_t c) const {
    return static_cast<std::size_t>((c * 0x9E3779B97F4A7C15ULL) >> shift_);
  }
  void grow() {
    std::vector<std::uint64_t> old;
    old.swap(slots_);
    const std::size_t n = old.empty() ? 4096 : 2 * old.size();
    slots_.assign(n, kEmpty);
    mask_ = n - 1;
    shift_ = 64 - static_cast<int>(std::countr_zero(n));
    size_ = 0;
    for (const std::uint64_t c : old) {
      if (c != kEmpty) insert(c);
    }
  }
  std::vector<std::uint64_t> slots_;
  std::size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

}  // namespace

// The OcTree with eviction of far subtrees (ObstacleMap::evict_far). OctoMap 1.9's own
// deleteNode(key, depth) deletes a node whose last child it removed while the node still holds
// its (empty) child array, which trips the node destructor's assertion; here a subtree is
// collapsed into one leaf first (missing children created, then pruneNode with
// isNodeCollapsible forced, which frees the array) and that leaf deleted.
class EvictingOcTree : public octomap::OcTree {
 public:
  explicit EvictingOcTree(double res) : octomap::OcTree(res) {}

  // Deletes every subtree whose xy square lies entirely farther than d [m] from (px, py).
  // Returns the number of tree nodes removed.
  std::size_t evict_far(double px, double py, double d) {
    if (root == nullptr) return 0;
    const std::size_t before = size();
    px_ = px;
    py_ = py;
    d_ = d;
    if (evict(root, 0, 0, 0)) clear();
    return before - size();
  }

 protected:
  bool isNodeCollapsible(const octomap::OcTreeNode* node) const override {
    return force_collapse_ || octomap::OcTree::isNodeCollapsible(node);
  }

 private:
  using Node = octomap::OcTreeNode;
  // Nearest and farthest xy distance [m] of the key square [x0, x0 + n) × [y0, y0 + n).
  void span(long x0, long y0, long n, double* near, double* far) const {
    const double res = getResolution();
    const double lx = static_cast<double>(x0 - static_cast<long>(tree_max_val)) * res;
    const double ly = static_cast<double>(y0 - static_cast<long>(tree_max_val)) * res;
    const double side = static_cast<double>(n) * res;
    const double dx = std::max({0.0, lx - px_, px_ - (lx + side)});
    const double dy = std::max({0.0, ly - py_, py_ - (ly + side)});
    *near = std::hypot(dx, dy);
    *far = std::hypot(std::max(std::fabs(px_ - lx), std::fabs(px_ - lx - side)),
                      std::max(std::fabs(py_ - ly), std::fabs(py_ - ly - side)));
  }
  // Makes `x` a leaf without a child array. `emptied`: x's children were all deleted (its
  // array is still there).
  void collapse(Node* x, bool emptied) {
    if (!nodeHasChildren(x) && !emptied) return;
    for (unsigned i = 0; i < 8; ++i) {
      if (nodeChildExists(x, i)) {
        collapse(getNodeChild(x, i), false);
      } else {
        createNodeChild(x, i);
      }
    }
    force_collapse_ = true;
    pruneNode(x);
    force_collapse_ = false;
  }
  // True when `n` (an inner node at `depth`, keys from (x0, y0)) has no children left.
  bool evict(Node* n, unsigned depth, long x0, long y0) {
    const long half = 1L << (tree_depth - 1 - depth);
    for (unsigned i = 0; i < 8; ++i) {
      if (!nodeChildExists(n, i)) continue;
      const long cx = x0 + ((i & 1U) != 0 ? half : 0);
      const long cy = y0 + ((i & 2U) != 0 ? half : 0);
      double near = 0.0, far = 0.0;
      span(cx, cy, half, &near, &far);
      Node* c = getNodeChild(n, i);
      bool drop = near > d_;
      if (!drop && far > d_ && nodeHasChildren(c)) drop = evict(c, depth + 1, cx, cy);
      if (drop) {
        collapse(c, !nodeHasChildren(c) && near <= d_);
        deleteNodeChild(n, i);
      }
    }
    return !nodeHasChildren(n);
  }

  double px_ = 0.0, py_ = 0.0, d_ = 0.0;
  bool force_collapse_ = false;
};

struct ObstacleMap::Impl {
  explicit Impl(double res) : tree(res) {}
  // Inner nodes are brought up to date only before the tree is written (save), not after every
  // frame nor before every query: updateInnerOccupancy() walks the whole tree (it was a third of
  // the mapping thread in the closed loop, the pipeline queries after every frame), and nothing
  // else reads them. A frame's batch only touches leaves (lazy evaluation, as OctoMap's batch
  // insertion does), and a lazy update never prunes, so the tree's shape does not depend on the
  // inner nodes' values either; query() walks that shape (the leaf bbx iterator follows child
  // pointers only) and reads leaf occupancy, exact either way (obstacles_test: the same reports
  // with the inner nodes refreshed before every query and never).
  void refresh() {
    if (!inner_stale) return;
    tree.updateInnerOccupancy();
    inner_stale = false;
  }
  EvictingOcTree tree;
  bool inner_stale = false;
  // One frame's batch as Morton codes of the voxel keys, sorted: each voxel is updated once,
  // and in the tree's own order (neighbouring updates share their path from the root).
  std::vector<std::uint64_t> free_codes, occupied_codes, free_only;
  // Voxels whose log-odds sit at the clamping minimum (free for sure). A further miss changes
  // nothing there (OctoMap's updateNode returns early for them after its own search), so their
  // ray voxels are dropped before the batch; a hit takes a voxel out of the set.
  CodeSet clamped_free;
  // The frame's ray voxels seen last in each slot: most rays share their first voxels, which
  // are then appended once (the sort below removes the remaining duplicates).
  std::array<std::uint64_t, 4096> recent{};
  std::uint64_t frame = 0;  // tag of the current frame, 1..0xFFFF
  octomap::KeyRay ray;
  // query()'s scratch: the occupied voxels in and around the corridor, and the terrain rule's
  // columns (top voxel, surface, taken), reused from query to query.
  struct Hit {
    double along;      // [m] from e along the heading
    bool in_corridor;  // else only a neighbour that may carry a corridor column
    double cx, cy;     // the map cell (column) of the voxel's centre [cells, integral]
    double z;          // [m] the voxel's centre
    bool terrain = false;
  };
  std::vector<Hit> hits;
  std::vector<double> top, surface, ground;
  std::vector<std::uint8_t> taken;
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
  // Non-finite or out-of-range coordinates have no voxel: OctoMap would log each one (a stream
  // of absurd poses would flood stderr) or worse (in_key_range). Skipped here.
  if (!in_key_range(p_IS_I, impl_->tree.getResolution())) return;
  // Batch as OctoMap does: collect the free and the occupied keys first, update each once.
  octomap::OcTree& tree = impl_->tree;
  const octomap::point3d origin(static_cast<float>(p_IS_I.x()), static_cast<float>(p_IS_I.y()),
                                static_cast<float>(p_IS_I.z()));
  auto& free_codes = impl_->free_codes;
  auto& occupied_codes = impl_->occupied_codes;
  octomap::KeyRay& ray = impl_->ray;
  CodeSet& clamped = impl_->clamped_free;
  auto& recent = impl_->recent;
  // Frames are tagged 1..0xFFFF in the slots' top 16 bits; at the wrap the slots are cleared
  // (tag 0, never a frame's), so a slot from 65535 frames ago cannot pass for this frame's.
  if (++impl_->frame > 0xFFFF) {
    impl_->frame = 1;
    recent.fill(0);
  }
  free_codes.clear();
  occupied_codes.clear();
  const double res = tree.getResolution();
  for (const ObstaclePoint& q : points) {
    if (!in_key_range(q.p_I, res)) continue;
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
      for (const octomap::OcTreeKey& k : ray) {
        const std::uint64_t m = morton(k);
        std::uint64_t& seen = recent[static_cast<std::size_t>((m * 0x9E3779B97F4A7C15ULL) >> 52)];
        const std::uint64_t tagged =
            m | (impl_->frame << 48);  // a slot from another frame never matches
        if (seen == tagged || clamped.contains(m)) continue;
        seen = tagged;
        free_codes.push_back(m);
      }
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
  const float clamp_min = tree.getClampingThresMinLog();
  for (const std::uint64_t m : free_only) {
    const octomap::OcTreeNode* node = tree.updateNode(key_of(m), false, true);
    if (node != nullptr && node->getLogOdds() <= clamp_min) clamped.insert(m);
  }
  for (const std::uint64_t m : occupied_codes) {
    clamped.erase(m);
    tree.updateNode(key_of(m), true, true);
  }
  impl_->inner_stale = true;
}

ObstacleReport ObstacleMap::query(const Eigen::Vector3d& p_IE_I, double heading, double d_L,
                                  const ElevationMap* map) const {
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
  const double res = tree.getResolution();
  // Columns beside the corridor can carry its columns (terrain rule): the walk covers them too.
  const bool terrain_rule = map != nullptr && p_.terrain_slope > 0.0 &&
                            std::fabs(map->resolution() - res) <= 1e-9 * res;
  const double margin = terrain_rule ? kSupportCells * res : 0.0;
  const double z_lo = p_IE_I.z() - 0.5;
  const double z_hi = p_IE_I.z() + p_.corridor_height;
  if (!in_key_range(Eigen::Vector3d(x0 - margin, y0 - margin, z_lo), res) ||
      !in_key_range(Eigen::Vector3d(x1 + margin, y1 + margin, z_hi), res)) {
    return r;  // an edge position outside the map's range: nothing known there
  }
  r.distance = d_L;
  r.ahead_distance = d_L;
  auto& hits = impl_->hits;
  hits.clear();
  const octomap::point3d lo(static_cast<float>(x0 - margin), static_cast<float>(y0 - margin),
                            static_cast<float>(z_lo));
  const octomap::point3d hi(static_cast<float>(x1 + margin), static_cast<float>(y1 + margin),
                            static_cast<float>(z_hi));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const Eigen::Vector2d q(it.getX(), it.getY());
    const double along = (q - e).dot(dir);
    const double across = (q - e).dot(nrm);
    const bool in_corridor = along >= 0.0 && along <= d_L && std::fabs(across) <= w;
    if (!in_corridor && !terrain_rule) continue;
    hits.push_back(Impl::Hit{along, in_corridor, std::floor(q.x() / res), std::floor(q.y() / res),
                             it.getZ()});
  }
  if (terrain_rule) mark_terrain(*map);
  for (const Impl::Hit& h : hits) {
    if (!h.in_corridor) continue;
    if (h.terrain) {
      ++r.terrain_voxels;
      continue;
    }
    ++r.occupied_voxels;
    r.in_path = true;
    r.distance = std::min(r.distance, h.along);
    if (h.along >= p_.corridor_start) {
      r.ahead = true;
      r.ahead_distance = std::min(r.ahead_distance, h.along);
    }
  }
  return r;
}

// The terrain rule over the hits' columns (the map's cells): a column's top voxel that rises from
// a neighbour's surface by at most terrain_slope · distance + terrain_step is terrain, and that
// column's surface becomes its top. Surfaces start from the map's observed cells, so a column is
// taken only through a chain of such steps from the observed ground (the least fixed point:
// columns that only carry each other, like the top of a box, are never taken). A map cell that
// is a step above all its observed neighbours is no ground to start from.
void ObstacleMap::mark_terrain(const ElevationMap& map) const {
  auto& hits = impl_->hits;
  if (hits.empty()) return;
  double fx0 = 1e300, fx1 = -1e300, fy0 = 1e300, fy1 = -1e300;
  for (const Impl::Hit& h : hits) {
    fx0 = std::min(fx0, h.cx);
    fx1 = std::max(fx1, h.cx);
    fy0 = std::min(fy0, h.cy);
    fy1 = std::max(fy1, h.cy);
  }
  // Three rings of the map's cells around the hits' columns: their neighbours, and the cells
  // that tell whether those are ground (below).
  const auto ix0 = static_cast<std::int64_t>(fx0) - 3, iy0 = static_cast<std::int64_t>(fy0) - 3;
  const auto nx = static_cast<std::int64_t>(fx1) + 3 - ix0 + 1;
  const auto ny = static_cast<std::int64_t>(fy1) + 3 - iy0 + 1;
  const auto n = static_cast<std::size_t>(nx * ny);
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  auto& top = impl_->top;
  auto& surface = impl_->surface;
  auto& taken = impl_->taken;
  top.assign(n, kNone);
  surface.assign(n, kNone);
  taken.assign(n, 0);
  auto at = [&](std::int64_t ix, std::int64_t iy) {
    return static_cast<std::size_t>((iy - iy0) * nx + (ix - ix0));
  };
  for (const Impl::Hit& h : hits) {
    double& t = top[at(static_cast<std::int64_t>(h.cx), static_cast<std::int64_t>(h.cy))];
    t = std::max(t, h.z);
  }
  auto& ground = impl_->ground;
  ground.assign(n, kNone);
  for (std::int64_t iy = iy0; iy < iy0 + ny; ++iy) {
    for (std::int64_t ix = ix0; ix < ix0 + nx; ++ix) {
      const Cell* cell = map.find_cell(CellIndex{static_cast<std::int32_t>(ix), static_cast<std::int32_t>(iy)});
      if (cell != nullptr && cell->observed()) ground[at(ix, iy)] = static_cast<double>(cell->z);
    }
  }
  const double res = map.resolution();
  const double rise_side = p_.terrain_slope * res + p_.terrain_step;
  const double rise_diagonal = p_.terrain_slope * std::sqrt(2.0) * res + p_.terrain_step;
  auto rise_to = [&](int dx, int dy) { return (dx != 0 && dy != 0) ? rise_diagonal : rise_side; };
  // The ground to start from: map cells that are no step above any observed neighbour. Cells a
  // step up from a neighbour are ground only through a chain of such steps from there (below):
  // the cells of a person's face climb it (their low returns are fused, docs/reliability.md) and
  // carry each other, but nothing carries them from the ground in front.
  // The outer ring (two cells from any voxel) is taken as ground: it carries only the next ring's
  // map cells, so a chain from the foot of a slope reaches the voxels.
  for (std::int64_t iy = iy0; iy < iy0 + ny; ++iy) {
    for (std::int64_t ix = ix0; ix < ix0 + nx; ++ix) {
      const double z = ground[at(ix, iy)];
      if (z == kNone) continue;
      if (ix == ix0 || iy == iy0 || ix == ix0 + nx - 1 || iy == iy0 + ny - 1) {
        surface[at(ix, iy)] = z;
        continue;
      }
      bool step = false;
      for (int dy = -1; dy <= 1 && !step; ++dy) {
        for (int dx = -1; dx <= 1 && !step; ++dx) {
          const double zn = ground[at(ix + dx, iy + dy)];
          step = zn != kNone && z - zn > rise_to(dx, dy);
        }
      }
      if (!step) surface[at(ix, iy)] = z;
    }
  }
  // True when h rises from some neighbour's surface by at most the step to it.
  auto carried = [&](std::int64_t ix, std::int64_t iy, double h) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        if (h - surface[at(ix + dx, iy + dy)] <= rise_to(dx, dy)) return true;
      }
    }
    return false;
  };
  // Sweeps until nothing more is taken: a map cell a step up, then a column's top voxel. Each
  // sweep takes at least one, so it ends.
  for (bool more = true; more;) {
    more = false;
    for (std::int64_t iy = iy0 + 1; iy < iy0 + ny - 1; ++iy) {
      for (std::int64_t ix = ix0 + 1; ix < ix0 + nx - 1; ++ix) {
        const std::size_t k = at(ix, iy);
        if (surface[k] == kNone && ground[k] != kNone && carried(ix, iy, ground[k])) {
          surface[k] = ground[k];
          more = true;
        }
        if (taken[k] != 0 || top[k] == kNone || !carried(ix, iy, top[k])) continue;
        taken[k] = 1;
        surface[k] = std::max(surface[k], top[k]);
        more = true;
      }
    }
  }
  for (Impl::Hit& h : hits) {
    h.terrain = taken[at(static_cast<std::int64_t>(h.cx), static_cast<std::int64_t>(h.cy))] != 0;
  }
}

std::size_t ObstacleMap::occupied_leaves() const {
  std::size_t n = 0;
  const octomap::OcTree& tree = impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it)) ++n;
  }
  return n;
}

std::size_t ObstacleMap::memory_bytes() const {
  return impl_->tree.memoryUsage() + impl_->clamped_free.bytes();
}

std::size_t ObstacleMap::evict_far(const Eigen::Vector2d& p_I, double distance) {
  EvictingOcTree& tree = impl_->tree;
  const std::size_t dropped = tree.evict_far(p_I.x(), p_I.y(), distance);
  if (dropped > 0) {
    const double d2 = distance * distance;
    impl_->clamped_free.retain([&](std::uint64_t m) {
      const octomap::point3d c = tree.keyToCoord(key_of(m));
      return (Eigen::Vector2d(c.x(), c.y()) - p_I).squaredNorm() <= d2;
    });
    impl_->inner_stale = true;
  }
  return dropped;
}

bool ObstacleMap::save(const std::string& path) const {
  impl_->refresh();
  return impl_->tree.writeBinaryConst(path);
}

}  // namespace dozer::mapping
