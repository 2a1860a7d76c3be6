#include "dozer/sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace dozer::sim {

Terrain::Terrain(const Eigen::Vector2d& origin_I, double cell_size, int nx, int ny,
                 double frozen_depth)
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
  nbx_ = (nx - 1 + kBlock - 1) / kBlock;
  nby_ = (ny - 1 + kBlock - 1) / kBlock;
  const auto nb = static_cast<std::size_t>(nbx_) * static_cast<std::size_t>(nby_);
  block_max_.assign(nb, 0.0);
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

double Terrain::bilinear(const std::vector<double>& f, double x, double y,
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
double Terrain::frozen_height(double x, double y) const { return bilinear(frozen_, x, y, nullptr); }

void Terrain::raise_block_bound(NodeIndex n, double z) {
  // A node on a block seam belongs to the blocks on both sides of it.
  const int bx[2] = {n.ix / kBlock, (n.ix % kBlock == 0) ? n.ix / kBlock - 1 : -1};
  const int by[2] = {n.iy / kBlock, (n.iy % kBlock == 0) ? n.iy / kBlock - 1 : -1};
  for (int a : bx) {
    if (a < 0 || a >= nbx_) continue;
    for (int b : by) {
      if (b < 0 || b >= nby_) continue;
      double& m = block_max_[static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) +
                             static_cast<std::size_t>(a)];
      m = std::max(m, z);
    }
  }
}

void Terrain::mark_block_lowered(NodeIndex n) {
  const int bx[2] = {n.ix / kBlock, (n.ix % kBlock == 0) ? n.ix / kBlock - 1 : -1};
  const int by[2] = {n.iy / kBlock, (n.iy % kBlock == 0) ? n.iy / kBlock - 1 : -1};
  for (int a : bx) {
    if (a < 0 || a >= nbx_) continue;
    for (int b : by) {
      if (b < 0 || b >= nby_) continue;
      block_dirty_[static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) +
                   static_cast<std::size_t>(a)] = 1;
    }
  }
}

void Terrain::refresh_block_bounds() {
  for (int b = 0; b < nby_; ++b) {
    for (int a = 0; a < nbx_; ++a) {
      const std::size_t k =
          static_cast<std::size_t>(b) * static_cast<std::size_t>(nbx_) + static_cast<std::size_t>(a);
      if (block_dirty_[k] == 0) continue;
      double m = -std::numeric_limits<double>::infinity();
      const int x1 = std::min(nx_ - 1, (a + 1) * kBlock);
      const int y1 = std::min(ny_ - 1, (b + 1) * kBlock);
      for (int iy = b * kBlock; iy <= y1; ++iy) {
        for (int ix = a * kBlock; ix <= x1; ++ix) m = std::max(m, surface_[flat({ix, iy})]);
      }
      block_max_[k] = m;
      block_dirty_[k] = 0;
    }
  }
}

void Terrain::set_node(NodeIndex n, double surface, double frozen) {
  const std::size_t i = flat(n);
  surface_[i] = surface;
  frozen_[i] = std::min(frozen, surface);
  loose_[i] = std::clamp(loose_[i], 0.0, surface_[i] - frozen_[i]);
  raise_block_bound(n, surface);
  mark_block_lowered(n);
}

double Terrain::cut_to(NodeIndex n, double z_cut, double swell) {
  const std::size_t i = flat(n);
  const double z_target = std::max(z_cut, frozen_[i]);
  const double dz = surface_[i] - z_target;
  if (dz <= 0.0) return 0.0;
  const double loose_cut = std::min(dz, loose_[i]);
  loose_[i] -= loose_cut;
  surface_[i] = z_target;
  mark_block_lowered(n);
  return ((dz - loose_cut) + loose_cut / swell) * cell_area();
}

void Terrain::deposit_loose(NodeIndex n, double dh) {
  if (dh <= 0.0) return;
  const std::size_t i = flat(n);
  surface_[i] += dh;
  loose_[i] += dh;
  raise_block_bound(n, surface_[i]);
}

double Terrain::soil_bank_volume(double swell) const {
  double v = 0.0;
  for (std::size_t i = 0; i < surface_.size(); ++i) {
    v += (surface_[i] - frozen_[i] - loose_[i]) + loose_[i] / swell;
  }
  return v * cell_area();
}

std::optional<Eigen::Vector3d> Terrain::intersect_ray(const Eigen::Vector3d& origin_I,
                                                      const Eigen::Vector3d& dir_I,
                                                      double max_range) const {
  const double norm = dir_I.norm();
  if (!(norm > 0.0) || !(max_range > 0.0)) return std::nullopt;
  const Eigen::Vector3d d = dir_I / norm;
  const Eigen::AlignedBox2d box = bounds();
  auto gap = [&](double t) {
    const Eigen::Vector3d p = origin_I + t * d;
    return p.z() - surface_height(p.x(), p.y());
  };
  auto inside = [&](double t) {
    const Eigen::Vector3d p = origin_I + t * d;
    return box.contains(p.head<2>());
  };
  if (!inside(0.0) || gap(0.0) <= 0.0) return std::nullopt;
  const double block_len = cell_ * kBlock;
  const double fine = 0.5 * cell_;
  double t = 0.0;
  while (t < max_range) {
    const Eigen::Vector3d p = origin_I + t * d;
    if (!box.contains(p.head<2>())) return std::nullopt;
    const int bx = std::clamp(static_cast<int>((p.x() - origin_.x()) / block_len), 0, nbx_ - 1);
    const int by = std::clamp(static_cast<int>((p.y() - origin_.y()) / block_len), 0, nby_ - 1);
    // Exit of the ray from this block's xy box (slab method).
    double t_exit = max_range;
    for (int k = 0; k < 2; ++k) {
      const int bi = (k == 0) ? bx : by;
      if (std::abs(d(k)) < 1e-12) continue;
      const double lo = origin_(k) + bi * block_len;
      const double hi = lo + block_len;
      const double bound = d(k) > 0.0 ? hi : lo;
      t_exit = std::min(t_exit, (bound - origin_I(k)) / d(k));
    }
    t_exit = std::max(t_exit, t);
    const double z_max = block_max_[static_cast<std::size_t>(by) * static_cast<std::size_t>(nbx_) +
                                    static_cast<std::size_t>(bx)];
    const double z_low = std::min(p.z(), origin_I.z() + t_exit * d.z());
    if (z_low > z_max) {
      t = t_exit + 1e-6;
      continue;
    }
    double t_prev = t;
    for (double tf = t + fine;; tf += fine) {
      const double te = std::min(tf, std::min(t_exit, max_range));
      if (!inside(te)) return std::nullopt;
      if (gap(te) <= 0.0) {
        double a = t_prev;
        double b = te;
        while (b - a > 1e-3) {
          const double m = 0.5 * (a + b);
          (gap(m) > 0.0 ? a : b) = m;
        }
        const Eigen::Vector3d hit = origin_I + b * d;
        return Eigen::Vector3d(hit.x(), hit.y(), surface_height(hit.x(), hit.y()));
      }
      t_prev = te;
      if (te >= t_exit || te >= max_range) break;
    }
    t = t_exit + 1e-6;
  }
  return std::nullopt;
}

std::vector<double> Terrain::profile(const Eigen::Vector2d& a_I, const Eigen::Vector2d& b_I,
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
