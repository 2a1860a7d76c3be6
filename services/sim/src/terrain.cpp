#include "dozer/sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace dozer::sim {

Terrain::Terrain(
    const Eigen::Vector2d& origin_I, double cell_size, int nx, int ny, double frozen_depth)
    : origin_(origin_I), cell_(cell_size), nx_(nx), ny_(ny) {
  if (!(cell_size > 0.0)) {
    throw std::invalid_argument("terrain: cell_size must be > 0, got " + std::to_string(cell_size));
  }
  if (nx < 2 || ny < 2) {
    throw std::invalid_argument("terrain: need at least 2x2 nodes, got " + std::to_string(nx) +
                                "x" + std::to_string(ny));
  }
  if (!(frozen_depth >= 0.0)) {
    throw std::invalid_argument("terrain: frozen_depth must be >= 0, got " +
                                std::to_string(frozen_depth));
  }
  const auto n = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  surface_.assign(n, 0.0);
  frozen_.assign(n, -frozen_depth);
  loose_.assign(n, 0.0);
  ntx_ = (nx - 1 + kTile - 1) / kTile;
  nty_ = (ny - 1 + kTile - 1) / kTile;
  nbx_ = (nx - 1 + kBlock - 1) / kBlock;
  nby_ = (ny - 1 + kBlock - 1) / kBlock;
  const auto nt = static_cast<std::size_t>(ntx_) * static_cast<std::size_t>(nty_);
  const auto nb = static_cast<std::size_t>(nbx_) * static_cast<std::size_t>(nby_);
  tile_max_.assign(nt, 0.0);
  block_max_.assign(nb, 0.0);
  global_max_ = 0.0;
  any_dirty_ = false;
  block_dirty_.assign(nb, 0);
}

Eigen::AlignedBox2d Terrain::bounds() const {
  return {origin_, origin_ + cell_ * Eigen::Vector2d(nx_ - 1, ny_ - 1)};
}

NodeIndex Terrain::nearest(double x, double y) const {
  const int ix = static_cast<int>(std::lround((x - origin_.x()) / cell_));
  const int iy = static_cast<int>(std::lround((y - origin_.y()) / cell_));
  return {std::clamp(ix, 0, nx_ - 1), std::clamp(iy, 0, ny_ - 1)};
}

double Terrain::bilinear(const std::vector<double>& f,
                         double x,
                         double y,
                         Eigen::Vector2d* grad) const {
  const double fx = std::clamp((x - origin_.x()) / cell_, 0.0, static_cast<double>(nx_ - 1));
  const double fy = std::clamp((y - origin_.y()) / cell_, 0.0, static_cast<double>(ny_ - 1));
  const int ix = std::min(static_cast<int>(fx), nx_ - 2);
  const int iy = std::min(static_cast<int>(fy), ny_ - 2);
  const double tx = fx - ix;
  const double ty = fy - iy;
  const std::size_t i00 = flat({ix, iy});
  const std::size_t nxs = static_cast<std::size_t>(nx_);
  const double z00 = f[i00];
  const double z10 = f[i00 + 1];
  const double z01 = f[i00 + nxs];
  const double z11 = f[i00 + nxs + 1];
  if (grad != nullptr) {
    (*grad)(0) = ((z10 - z00) * (1.0 - ty) + (z11 - z01) * ty) / cell_;
    (*grad)(1) = ((z01 - z00) * (1.0 - tx) + (z11 - z10) * tx) / cell_;
  }
  return (z00 * (1.0 - tx) + z10 * tx) * (1.0 - ty) + (z01 * (1.0 - tx) + z11 * tx) * ty;
}

double Terrain::surface_height(double x, double y) const {
  return bilinear(surface_, x, y, nullptr);
}
double Terrain::surface_height(double x, double y, Eigen::Vector2d* grad) const {
  return bilinear(surface_, x, y, grad);
}
double Terrain::frozen_height(double x, double y) const {
  return bilinear(frozen_, x, y, nullptr);
}

namespace {

// The squares of side `size` (in cells) that hold node index i: one, or two when i lies on a seam.
// Entries outside [0, count) are -1.
struct Owners {
  int k[2];
};
Owners owners(int i, int size, int count) {
  Owners o{{i / size, (i % size == 0) ? i / size - 1 : -1}};
  for (int& k : o.k) {
    if (k >= count) k = -1;
  }
  return o;
}

}  // namespace

void Terrain::raise_bounds(NodeIndex n, double z) {
  const Owners tx = owners(n.ix, kTile, ntx_);
  const Owners ty = owners(n.iy, kTile, nty_);
  for (int b : ty.k) {
    if (b < 0) continue;
    for (int a : tx.k) {
      if (a < 0) continue;
      double& m = tile_max_[static_cast<std::size_t>(b) * static_cast<std::size_t>(ntx_) +
                            static_cast<std::size_t>(a)];
      m = std::max(m, z);
    }
  }
  const Owners bx = owners(n.ix, kBlock, nbx_);
  const Owners by = owners(n.iy, kBlock, nby_);
  for (int b : by.k) {
    if (b < 0) continue;
    for (int a : bx.k) {
      if (a < 0) continue;
      double& m = block_max_[static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) +
                             static_cast<std::size_t>(a)];
      m = std::max(m, z);
    }
  }
  global_max_ = std::max(global_max_, z);
}

void Terrain::mark_lowered(NodeIndex n) {
  // Only blocks are flagged: a refresh recomputes every tile of a flagged block.
  const Owners bx = owners(n.ix, kBlock, nbx_);
  const Owners by = owners(n.iy, kBlock, nby_);
  for (int b : by.k) {
    if (b < 0) continue;
    for (int a : bx.k) {
      if (a < 0) continue;
      block_dirty_[static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) +
                   static_cast<std::size_t>(a)] = 1;
    }
  }
  any_dirty_ = true;
}

void Terrain::refresh_block_bounds() {
  if (!any_dirty_) return;
  // Every tile of a flagged block from its nodes, then the block from its tiles.
  constexpr int kTilesPerBlock = kBlock / kTile;
  for (int b = 0; b < nby_; ++b) {
    for (int a = 0; a < nbx_; ++a) {
      const std::size_t k = static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) +
                            static_cast<std::size_t>(a);
      if (block_dirty_[k] == 0) continue;
      double m_block = -std::numeric_limits<double>::infinity();
      for (int ty = b * kTilesPerBlock; ty < std::min(nty_, (b + 1) * kTilesPerBlock); ++ty) {
        for (int tx = a * kTilesPerBlock; tx < std::min(ntx_, (a + 1) * kTilesPerBlock); ++tx) {
          const std::size_t kt = static_cast<std::size_t>(ty) * static_cast<std::size_t>(ntx_) +
                                 static_cast<std::size_t>(tx);
          double m = -std::numeric_limits<double>::infinity();
          const int x1 = std::min(nx_ - 1, (tx + 1) * kTile);
          const int y1 = std::min(ny_ - 1, (ty + 1) * kTile);
          for (int iy = ty * kTile; iy <= y1; ++iy) {
            for (int ix = tx * kTile; ix <= x1; ++ix) m = std::max(m, surface_[flat({ix, iy})]);
          }
          tile_max_[kt] = m;
          m_block = std::max(m_block, m);
        }
      }
      block_max_[k] = m_block;
      block_dirty_[k] = 0;
    }
  }
  global_max_ = *std::max_element(block_max_.begin(), block_max_.end());
  any_dirty_ = false;
}

void Terrain::shift(int dx, int dy, const std::function<NodeValues(NodeIndex)>& fill) {
  if (dx % kBlock != 0 || dy % kBlock != 0) {
    throw std::invalid_argument("terrain: shift by whole blocks of " + std::to_string(kBlock) +
                                " nodes, got " + std::to_string(dx) + ", " + std::to_string(dy));
  }
  std::vector<double> surface(surface_.size());
  std::vector<double> frozen(frozen_.size());
  std::vector<double> loose(loose_.size());
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const NodeIndex n{ix, iy};
      const NodeIndex from{ix + dx, iy + dy};
      const std::size_t i = flat(n);
      if (contains(from)) {
        const std::size_t j = flat(from);
        surface[i] = surface_[j];
        frozen[i] = frozen_[j];
        loose[i] = loose_[j];
      } else {
        const NodeValues v = fill(n);
        surface[i] = v.surface;
        frozen[i] = std::min(v.frozen, v.surface);
        loose[i] = std::clamp(v.loose, 0.0, surface[i] - frozen[i]);
      }
    }
  }
  surface_.swap(surface);
  frozen_.swap(frozen);
  loose_.swap(loose);
  origin_ += cell_ * Eigen::Vector2d(dx, dy);
  std::fill(block_dirty_.begin(), block_dirty_.end(), std::uint8_t{1});
  any_dirty_ = true;
  refresh_block_bounds();
}

void Terrain::set_node(NodeIndex n, double surface, double frozen) {
  const std::size_t i = flat(n);
  const double before = surface_[i];
  surface_[i] = surface;
  frozen_[i] = std::min(frozen, surface);
  loose_[i] = std::clamp(loose_[i], 0.0, surface_[i] - frozen_[i]);
  if (surface > before) {
    raise_bounds(n, surface);
  } else if (surface < before) {
    mark_lowered(n);
  }
}

double Terrain::cut_to(NodeIndex n, double z_cut, double swell) {
  const std::size_t i = flat(n);
  const double z_target = std::max(z_cut, frozen_[i]);
  const double dz = surface_[i] - z_target;
  if (dz <= 0.0) return 0.0;
  const double loose_cut = std::min(dz, loose_[i]);
  loose_[i] -= loose_cut;
  surface_[i] = z_target;
  mark_lowered(n);
  return ((dz - loose_cut) + loose_cut / swell) * cell_area();
}

void Terrain::deposit_loose(NodeIndex n, double dh) {
  if (dh <= 0.0) return;
  const std::size_t i = flat(n);
  surface_[i] += dh;
  loose_[i] += dh;
  raise_bounds(n, surface_[i]);
}

int Terrain::slump_loose(NodeIndex lo, NodeIndex hi, double tan_repose, int max_sweeps) {
  const int x0 = std::max(0, lo.ix), x1 = std::min(nx_ - 1, hi.ix);
  const int y0 = std::max(0, lo.iy), y1 = std::min(ny_ - 1, hi.iy);
  if (x0 > x1 || y0 > y1 || !(tan_repose > 0.0)) return 0;
  const double step_max = tan_repose * cell_;
  constexpr double kTolerance = 1e-3;  // [m] above repose that is left
  // Moves loose soil from node i down to node j while the step i → j exceeds repose.
  auto relax = [&](std::size_t i, std::size_t j) {
    const double excess = surface_[i] - surface_[j] - step_max;
    if (excess <= kTolerance) return 0.0;
    const double move = std::min(0.5 * excess, loose_[i]);
    if (move <= 0.0) return 0.0;
    surface_[i] -= move;
    loose_[i] -= move;
    surface_[j] += move;
    loose_[j] += move;
    return excess;
  };
  int sweep = 0;
  for (; sweep < max_sweeps; ++sweep) {
    double worst = 0.0;
    // Alternate the sweep direction: a front travels one node per sweep against the direction.
    const bool forward = (sweep % 2) == 0;
    for (int ky = 0; ky <= y1 - y0; ++ky) {
      const int iy = forward ? y0 + ky : y1 - ky;
      for (int kx = 0; kx <= x1 - x0; ++kx) {
        const int ix = forward ? x0 + kx : x1 - kx;
        const std::size_t i = flat({ix, iy});
        if (ix > x0) worst = std::max(worst, relax(i, flat({ix - 1, iy})));
        if (ix < x1) worst = std::max(worst, relax(i, flat({ix + 1, iy})));
        if (iy > y0) worst = std::max(worst, relax(i, flat({ix, iy - 1})));
        if (iy < y1) worst = std::max(worst, relax(i, flat({ix, iy + 1})));
      }
    }
    if (worst <= kTolerance) break;
  }
  // The ray caster's bounds: raised nodes widen them now, lowered blocks are refreshed lazily.
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      raise_bounds({ix, iy}, surface_[flat({ix, iy})]);
      mark_lowered({ix, iy});
    }
  }
  return sweep;
}

double Terrain::soil_bank_volume(double swell) const {
  double v = 0.0;
  for (std::size_t i = 0; i < surface_.size(); ++i) {
    v += (surface_[i] - frozen_[i] - loose_[i]) + loose_[i] / swell;
  }
  return v * cell_area();
}

// The ray in grid units: xy in cells from node (0, 0) (px = px0 + ux·t), z in metres.
struct Terrain::GridRay {
  double px0, py0;  // origin [cells]
  double ux, uy;    // xy rate [cells/m], exactly 0 when the ray is (nearly) vertical in that axis
  double iux, iuy;  // 1/ux, 1/uy [m/cell] (unused when ux, uy = 0)
  int sx, sy;       // step direction of the walk along x, y (±1)
  double oz, dz;    // z = oz + dz·t [m]
  double idz;       // 1/dz (unused when dz = 0)
};

namespace {

// Slack on the square bounds [m]: the bilinear patch never exceeds its corners, up to rounding.
constexpr double kBoundSlack = 1e-9;

// Shrinks [ta, tb] to the part where the ray is at or below z_max; false when nothing is left.
inline bool clip_below(double oz, double dz, double idz, double z_max, double& ta, double& tb) {
  if (dz < 0.0) {
    ta = std::max(ta, (z_max - oz) * idz);
  } else if (dz > 0.0) {
    tb = std::min(tb, (z_max - oz) * idz);
  } else if (oz > z_max) {
    return false;
  }
  return ta <= tb;
}

// 2D DDA over squares of side `size` cells for t in [t0, t1], starting in the square that holds the
// ray at t0, indices kept in [ilo, ihi] × [jlo, jhi]. visit(i, j, ta, tb) returns true on a hit.
template <class Ray, class Visit>
inline bool walk(const Ray& r,
                 int size,
                 double t0,
                 double t1,
                 int ilo,
                 int ihi,
                 int jlo,
                 int jhi,
                 Visit&& visit) {
  const double s = size;
  const double inv = 1.0 / s;  // a power of two: exact
  // Truncation is floor here: positions inside the grid are >= 0 (up to rounding, then clamped).
  int i = std::clamp(static_cast<int>((r.px0 + r.ux * t0) * inv), ilo, ihi);
  int j = std::clamp(static_cast<int>((r.py0 + r.uy * t0) * inv), jlo, jhi);
  constexpr double kNever = std::numeric_limits<double>::infinity();
  auto next_x = [&] { return r.ux == 0.0 ? kNever : ((i + (r.sx > 0)) * s - r.px0) * r.iux; };
  auto next_y = [&] { return r.uy == 0.0 ? kNever : ((j + (r.sy > 0)) * s - r.py0) * r.iuy; };
  double tnx = next_x();
  double tny = next_y();
  double t = t0;
  for (;;) {
    const double te = std::min(std::min(tnx, tny), t1);
    if (visit(i, j, t, std::max(te, t))) return true;
    if (te >= t1) return false;
    if (tnx <= tny) {
      i += r.sx;
      if (i < ilo || i > ihi) return false;
      tnx = next_x();
    } else {
      j += r.sy;
      if (j < jlo || j > jhi) return false;
      tny = next_y();
    }
    t = std::max(t, te);
  }
}

}  // namespace

bool Terrain::cast_in_block(
    const GridRay& r, int bx, int by, double ta, double tb, double* t_hit) const {
  const double z_max = block_max_[static_cast<std::size_t>(by) * static_cast<std::size_t>(nbx_) +
                                  static_cast<std::size_t>(bx)] +
                       kBoundSlack;
  if (!clip_below(r.oz, r.dz, r.idz, z_max, ta, tb)) return false;
  constexpr int kTilesPerBlock = kBlock / kTile;
  return walk(
      r, kTile, ta, tb, bx * kTilesPerBlock, std::min(ntx_, (bx + 1) * kTilesPerBlock) - 1,
      by * kTilesPerBlock, std::min(nty_, (by + 1) * kTilesPerBlock) - 1,
      [&](int tx, int ty, double a, double b) { return cast_in_tile(r, tx, ty, a, b, t_hit); });
}

bool Terrain::cast_in_tile(
    const GridRay& r, int tx, int ty, double ta, double tb, double* t_hit) const {
  const double z_max = tile_max_[static_cast<std::size_t>(ty) * static_cast<std::size_t>(ntx_) +
                                 static_cast<std::size_t>(tx)] +
                       kBoundSlack;
  if (!clip_below(r.oz, r.dz, r.idz, z_max, ta, tb)) return false;
  return walk(r, 1, ta, tb, tx * kTile, std::min(nx_ - 1, (tx + 1) * kTile) - 1, ty * kTile,
              std::min(ny_ - 1, (ty + 1) * kTile) - 1, [&](int ix, int iy, double a, double b) {
                return cast_in_cell(r, ix, iy, a, b, t_hit);
              });
}

bool Terrain::cast_in_cell(
    const GridRay& r, int ix, int iy, double ta, double tb, double* t_hit) const {
  const std::size_t i00 = flat({ix, iy});
  const std::size_t nxs = static_cast<std::size_t>(nx_);
  const double z00 = surface_[i00];
  const double z10 = surface_[i00 + 1];
  const double z01 = surface_[i00 + nxs];
  const double z11 = surface_[i00 + nxs + 1];
  const double z_max = std::max(std::max(z00, z10), std::max(z01, z11)) + kBoundSlack;
  if (!clip_below(r.oz, r.dz, r.idz, z_max, ta, tb)) return false;
  // Cell coordinates (u, v) ∈ [0, 1]² at ta; the patch is h = z00 + a·u + b·v + c·u·v, and along
  // the ray u = u0 + ux·s, v = v0 + uy·s (s = t − ta), so the gap z_ray − h = A·s² + B·s + C.
  const double u0 = r.px0 + r.ux * ta - ix;
  const double v0 = r.py0 + r.uy * ta - iy;
  const double a = z10 - z00;
  const double b = z01 - z00;
  const double c = z00 - z10 - z01 + z11;
  const double C = (r.oz + r.dz * ta) - (z00 + a * u0 + b * v0 + c * u0 * v0);
  if (C <= 0.0) {
    *t_hit = ta;
    return true;
  }
  const double B = r.dz - (a * r.ux + b * r.uy + c * (u0 * r.uy + v0 * r.ux));
  const double A = -c * r.ux * r.uy;
  const double s1 = tb - ta;
  const double g1 = C + s1 * (B + s1 * A);
  if (g1 > 0.0) {
    // Both ends above: a crossing needs a convex gap dipping to <= 0 inside the interval.
    if (!(A > 0.0 && B < 0.0) || -B > 2.0 * A * s1 || C - B * B / (4.0 * A) > 0.0) return false;
  }
  // C > 0, so the roots are q/A and C/q with q = −(B + sign(B)·√disc)/2 (no cancellation);
  // the first crossing is the smaller positive one.
  const double sq = std::sqrt(std::max(0.0, B * B - 4.0 * A * C));
  const double q = -0.5 * (B + std::copysign(sq, B));
  double s = s1;
  for (const double root : {q / A, C / q}) {
    if (root >= 0.0 && root < s) s = root;
  }
  *t_hit = ta + s;
  return true;
}

std::optional<Terrain::SurfaceHit> Terrain::cast_ray(const Eigen::Vector3d& origin_I,
                                                     const Eigen::Vector3d& u_I,
                                                     double max_range) const {
  if (!(max_range > 0.0)) return std::nullopt;
  const Eigen::AlignedBox2d box = bounds();
  if (!box.contains(origin_I.head<2>())) return std::nullopt;
  if (origin_I.z() - surface_height(origin_I.x(), origin_I.y()) <= 0.0) return std::nullopt;

  GridRay r{};
  const double inv_cell = 1.0 / cell_;
  r.px0 = (origin_I.x() - origin_.x()) * inv_cell;
  r.py0 = (origin_I.y() - origin_.y()) * inv_cell;
  // A rate below 1e-12 cells/m moves < 1e-9 cells over any range: treated as 0 (no division).
  r.ux = std::abs(u_I.x()) * inv_cell < 1e-12 ? 0.0 : u_I.x() * inv_cell;
  r.uy = std::abs(u_I.y()) * inv_cell < 1e-12 ? 0.0 : u_I.y() * inv_cell;
  r.iux = r.ux == 0.0 ? 0.0 : 1.0 / r.ux;
  r.iuy = r.uy == 0.0 ? 0.0 : 1.0 / r.uy;
  r.sx = r.ux < 0.0 ? -1 : 1;
  r.sy = r.uy < 0.0 ? -1 : 1;
  r.oz = origin_I.z();
  r.dz = u_I.z();
  r.idz = r.dz == 0.0 ? 0.0 : 1.0 / r.dz;

  // The walk ends at the range, at the grid's edge, or where the ray rises above all the ground.
  double t_end = max_range;
  if (r.ux != 0.0) t_end = std::min(t_end, ((r.ux > 0.0 ? nx_ - 1 : 0) - r.px0) * r.iux);
  if (r.uy != 0.0) t_end = std::min(t_end, ((r.uy > 0.0 ? ny_ - 1 : 0) - r.py0) * r.iuy);
  double t_begin = 0.0;
  if (!clip_below(r.oz, r.dz, r.idz, global_max_ + kBoundSlack, t_begin, t_end)) {
    return std::nullopt;
  }
  double t_hit = 0.0;
  const bool hit = walk(
      r, kBlock, t_begin, t_end, 0, nbx_ - 1, 0, nby_ - 1,
      [&](int bx, int by, double a, double b) { return cast_in_block(r, bx, by, a, b, &t_hit); });
  if (!hit) return std::nullopt;
  const double x = origin_I.x() + t_hit * u_I.x();
  const double y = origin_I.y() + t_hit * u_I.y();
  Eigen::Vector2d grad;
  const double z = surface_height(x, y, &grad);
  return SurfaceHit{Eigen::Vector3d(x, y, z), t_hit, grad};
}

std::optional<Eigen::Vector3d> Terrain::intersect_ray(const Eigen::Vector3d& origin_I,
                                                      const Eigen::Vector3d& dir_I,
                                                      double max_range) const {
  const double norm = dir_I.norm();
  if (!(norm > 0.0)) return std::nullopt;
  if (auto h = cast_ray(origin_I, dir_I / norm, max_range)) return h->p_I;
  return std::nullopt;
}

std::vector<double> Terrain::profile(const Eigen::Vector2d& a_I,
                                     const Eigen::Vector2d& b_I,
                                     double step) const {
  std::vector<double> out;
  const double len = (b_I - a_I).norm();
  if (!(step > 0.0) || len <= 0.0) return out;
  const Eigen::Vector2d u = (b_I - a_I) / len;
  const auto n = static_cast<std::size_t>(std::floor(len / step)) + 1;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = a_I + u * (step * static_cast<double>(i));
    out.push_back(surface_height(p.x(), p.y()));
  }
  return out;
}

}  // namespace dozer::sim
