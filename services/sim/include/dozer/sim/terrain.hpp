// Terrain heightfield of the simulated worksite: a manipulable soil layer over an impenetrable
// (frozen) layer. Frame I (worksite ENU), metres.
//
// The field is a regular grid of nodes at p = origin + (ix, iy) * cell_size. Each node carries
//   surface  z_s [m]  top of the soil (what the lidar sees and the tracks rest on),
//   frozen   z_f [m]  top of the frozen layer, z_f <= z_s (the blade cannot cut below it),
//   loose    t_l [m]  thickness of loose (swelled) soil at the top of the column, 0 <= t_l <= z_s -
//   z_f.
// Heights between nodes are bilinear. For volume accounting each node owns a cell_size² column, so
// the soil in the field, in bank (in-situ) m³, is Σ A·((z_s − z_f − t_l) + t_l / swell).
// Outside the grid the surface and frozen heights are those of the nearest edge node.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace dozer::sim {

// Integer node index (ix along I x, iy along I y). Distinct from a metric position.
struct NodeIndex {
  int ix{0};
  int iy{0};
};

class Terrain {
 public:
  // A flat field: nx × ny nodes, surface at z = 0 and the frozen layer at z = -frozen_depth.
  // Throws std::invalid_argument on cell_size <= 0, nx or ny < 2, or frozen_depth < 0.
  Terrain(const Eigen::Vector2d& origin_I, double cell_size, int nx, int ny, double frozen_depth);

  double cell_size() const { return cell_; }  // [m]
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  Eigen::Vector2d origin() const { return origin_; }  // xy of node (0, 0) in I [m]
  Eigen::AlignedBox2d bounds() const;                 // xy extent of the nodes in I [m]
  double cell_area() const { return cell_ * cell_; }  // [m²]

  // Node ↔ position bridges.
  Eigen::Vector2d position(NodeIndex n) const {
    return origin_ + cell_ * Eigen::Vector2d(n.ix, n.iy);
  }
  bool contains(NodeIndex n) const { return n.ix >= 0 && n.iy >= 0 && n.ix < nx_ && n.iy < ny_; }
  // Node whose column contains (x, y) (nearest node), clamped to the grid.
  NodeIndex nearest(double x, double y) const;

  // Bilinear heights in I [m].
  double surface_height(double x, double y) const;
  double frozen_height(double x, double y) const;
  // Surface height and its gradient (dz/dx, dz/dy) at (x, y).
  double surface_height(double x, double y, Eigen::Vector2d* grad) const;

  // Node access [m]. Index must be inside the grid (checked in debug builds only).
  double surface_at(NodeIndex n) const { return surface_[flat(n)]; }
  double frozen_at(NodeIndex n) const { return frozen_[flat(n)]; }
  double loose_at(NodeIndex n) const { return loose_[flat(n)]; }

  // Sets the surface and frozen heights of a node (scenario construction). Clamps frozen to
  // <= surface and the loose thickness into the new soil column.
  void set_node(NodeIndex n, double surface, double frozen);
  // Removes soil down to z_cut (never below the frozen top). Returns the removed volume in bank m³
  // (loose soil counted as loose_m³ / swell). Loose soil goes first.
  double cut_to(NodeIndex n, double z_cut, double swell);
  // Adds loose soil of thickness dh [m] (loose m³ = dh · cell_area()).
  void deposit_loose(NodeIndex n, double dh);
  // Loose soil steeper than its angle of repose runs down: over the nodes lo..hi (clamped to the
  // grid), wherever the surface of a node stands more than tan_repose · cell_size() above a
  // 4-neighbour, loose soil of the higher node moves to the lower one until the pair is at repose
  // (at most the higher node's loose thickness; bank and frozen soil do not flow). Sweeps until
  // no step exceeds repose by more than 1 mm or max_sweeps. Loose volume is conserved exactly.
  // Returns the number of sweeps run.
  int slump_loose(NodeIndex lo, NodeIndex hi, double tan_repose, int max_sweeps = 2000);

  // Bank m³ of soil above the frozen layer over the whole grid (O(nx·ny)).
  double soil_bank_volume(double swell) const;

  // First intersection of the ray origin + t·dir (dir need not be unit) with the surface, for
  // 0 < t·|dir| <= max_range [m]. Returns the point in I (z = surface height there), or nothing if
  // the ray starts below the surface, leaves the grid or exceeds the range first. Exact on the
  // bilinear surface (see cast_ray).
  std::optional<Eigen::Vector3d> intersect_ray(const Eigen::Vector3d& origin_I,
                                               const Eigen::Vector3d& dir_I,
                                               double max_range) const;

  // Where a ray meets the surface: the point in I, its distance along the ray and the slope.
  struct SurfaceHit {
    Eigen::Vector3d p_I;     // xy on the ray, z = surface_height(x, y) [m]
    double t = 0.0;          // distance from the ray origin [m]
    Eigen::Vector2d grad_I;  // surface gradient (dz/dx, dz/dy) there, as surface_height gives it
  };
  // intersect_ray for a unit direction u_I, with the distance. Walks the squares of the max
  // pyramid (blocks of kBlock cells, tiles of kTile cells, cells) that the ray crosses (2D DDA),
  // skips every square whose upper bound the ray passes above, and in a cell it cannot skip
  // solves for the exact crossing: along a ray the bilinear patch is quadratic in t.
  // No allocation; safe to call from several threads on a terrain nobody modifies meanwhile.
  std::optional<SurfaceHit> cast_ray(const Eigen::Vector3d& origin_I,
                                     const Eigen::Vector3d& u_I,
                                     double max_range) const;

  // Surface heights along a polyline from a to b every `step` [m], e.g. the pass profile.
  std::vector<double> profile(const Eigen::Vector2d& a_I,
                              const Eigen::Vector2d& b_I,
                              double step) const;

  // Edge lengths in cells of the squares of the max pyramid used by ray casting: blocks of
  // kBlock × kBlock cells, each split into tiles of kTile × kTile cells. Every square holds an
  // upper bound of the surface over its nodes: raising a node raises the bounds at once, lowering
  // one (cut_to, set_node) leaves them high (still valid, only slower to cast over) until
  // refresh_block_bounds().
  static constexpr int kBlock = 16;
  static constexpr int kTile = 4;
  // Recomputes the exact bounds of the blocks (and their tiles) lowered since the last call: a scan
  // of the block flags plus ~17² node reads per such block, so cheap to call every step or every
  // lidar frame while the blade cuts. No allocation.
  void refresh_block_bounds();

  // The heights of one node (what shift() asks for the nodes it brings in).
  struct NodeValues {
    double surface = 0.0;  // [m]
    double frozen = 0.0;   // [m], <= surface
    double loose = 0.0;    // [m], in [0, surface − frozen]
  };
  // Moves the grid over the worksite by (dx, dy) nodes, each a multiple of kBlock: afterwards
  // node n holds what node n + (dx, dy) held, the origin is origin + (dx, dy)·cell_size, and the
  // nodes with no such predecessor get fill(n) (n in the moved grid). Bounds exact afterwards.
  // O(nx·ny), allocates: for a window that follows the machine (the plant's windowed terrain,
  // docs/simulator.md §1), called every few tens of metres, not per step. Throws
  // std::invalid_argument when dx or dy is not a multiple of kBlock.
  void shift(int dx, int dy, const std::function<NodeValues(NodeIndex)>& fill);

 private:
  std::size_t flat(NodeIndex n) const {
    return static_cast<std::size_t>(n.iy) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(n.ix);
  }
  double bilinear(const std::vector<double>& f, double x, double y, Eigen::Vector2d* grad) const;
  void raise_bounds(NodeIndex n, double z);
  void mark_lowered(NodeIndex n);
  // Ray in grid units and the walk over one level of the pyramid (terrain.cpp).
  struct GridRay;
  bool cast_in_block(const GridRay& r, int bx, int by, double ta, double tb, double* t_hit) const;
  bool cast_in_tile(const GridRay& r, int tx, int ty, double ta, double tb, double* t_hit) const;
  bool cast_in_cell(const GridRay& r, int ix, int iy, double ta, double tb, double* t_hit) const;

  Eigen::Vector2d origin_;
  double cell_;
  int nx_;
  int ny_;
  std::vector<double> surface_;
  std::vector<double> frozen_;
  std::vector<double> loose_;
  int ntx_;  // tiles along x, y
  int nty_;
  int nbx_;  // blocks along x, y
  int nby_;
  std::vector<double> tile_max_;   // upper bound of surface heights on each tile's nodes [m]
  std::vector<double> block_max_;  // the same per block [m]
  double global_max_;              // upper bound of all surface heights [m]
  std::vector<std::uint8_t> block_dirty_;  // 1: a node was lowered since the last refresh
  bool any_dirty_;
};

}  // namespace dozer::sim
