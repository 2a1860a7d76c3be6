#include "dozer/design/grid.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace dozer::design {

void DesignGrid::clear() {
  id_ = 0;
  name_.clear();
  nx_ = ny_ = 0;
  z_.clear();
  gx_.clear();
  gy_.clear();
  inside_ = skipped_ = 0;
}

void DesignGrid::build(const Tin& tin, const GridParams& params, std::uint64_t id) {
  if (!(std::isfinite(params.resolution) && params.resolution > 0.0)) {
    throw std::invalid_argument("design grid: resolution = " + std::to_string(params.resolution) +
                                ": must be finite and > 0 [m]");
  }
  validate(tin);
  const Bounds b = bounds(tin);
  const double res = params.resolution;
  const double nxd = std::floor((b.x_max - b.x_min) / res) + 2.0;
  const double nyd = std::floor((b.y_max - b.y_min) / res) + 2.0;
  if (nxd * nyd > static_cast<double>(params.max_nodes) || nxd > 1e9 || nyd > 1e9) {
    // The node count as a double: an absurd extent (1e90 m) is outside any integer type.
    char nodes[32];
    std::snprintf(nodes, sizeof nodes, "%.3g", nxd * nyd);
    throw std::invalid_argument(
        "design '" + tin.name + "': " + std::to_string(b.x_max - b.x_min) + " m x " +
        std::to_string(b.y_max - b.y_min) + " m at " + std::to_string(res) + " m is " + nodes +
        " grid nodes, more than max_nodes " + std::to_string(params.max_nodes) +
        " (use a coarser resolution)");
  }
  clear();
  id_ = id;
  name_ = tin.name;
  res_ = res;
  inv_res_ = 1.0 / res;
  x0_ = b.x_min;
  y0_ = b.y_min;
  nx_ = static_cast<int>(nxd);
  ny_ = static_cast<int>(nyd);
  const std::size_t n = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  z_.assign(n, nan);
  gx_.assign(n, 0.0f);
  gy_.assign(n, 0.0f);

  for (const auto& f : tin.faces) {
    const Eigen::Vector3d& a = tin.p_I[f[0]];
    const Eigen::Vector3d& bb = tin.p_I[f[1]];
    const Eigen::Vector3d& c = tin.p_I[f[2]];
    // Plane through the face: normal n, gradient −n_xy / n_z; barycentric coordinates in plan.
    const Eigen::Vector3d nrm = (bb - a).cross(c - a);
    const double area2 = nrm.z();  // twice the signed plan area
    const double span = std::max({(bb - a).head<2>().norm(), (c - a).head<2>().norm(),
                                  (c - bb).head<2>().norm()});
    if (!(std::abs(area2) > 1e-9 * span * span) || span <= 0.0) {
      ++skipped_;
      continue;
    }
    const double gx = -nrm.x() / nrm.z(), gy = -nrm.y() / nrm.z();
    const int i0 = std::max(0, static_cast<int>(std::floor((std::min({a.x(), bb.x(), c.x()}) - x0_) * inv_res_)));
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::ceil((std::max({a.x(), bb.x(), c.x()}) - x0_) * inv_res_)));
    const int j0 = std::max(0, static_cast<int>(std::floor((std::min({a.y(), bb.y(), c.y()}) - y0_) * inv_res_)));
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::ceil((std::max({a.y(), bb.y(), c.y()}) - y0_) * inv_res_)));
    // A node on a shared edge belongs to both faces: a small tolerance keeps it inside.
    const double tol = -1e-9;
    for (int j = j0; j <= j1; ++j) {
      const double y = y0_ + j * res_;
      for (int i = i0; i <= i1; ++i) {
        const double x = x0_ + i * res_;
        const double w0 = ((bb.x() - x) * (c.y() - y) - (c.x() - x) * (bb.y() - y)) / area2;
        const double w1 = ((c.x() - x) * (a.y() - y) - (a.x() - x) * (c.y() - y)) / area2;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < tol || w1 < tol || w2 < tol) continue;
        const double z = a.z() + gx * (x - a.x()) + gy * (y - a.y());
        const std::size_t k = index(i, j);
        if (std::isnan(z_[k])) {
          ++inside_;
        } else if (static_cast<double>(z_[k]) >= z) {
          continue;  // overlapping faces: the highest wins
        }
        z_[k] = static_cast<float>(z);
        gx_[k] = static_cast<float>(gx);
        gy_[k] = static_cast<float>(gy);
      }
    }
  }
}

DesignSample DesignGrid::at(double x, double y) const noexcept {
  DesignSample s;
  if (nx_ < 2 || ny_ < 2) return s;
  const double u = (x - x0_) * inv_res_, v = (y - y0_) * inv_res_;
  if (!(u >= 0.0 && v >= 0.0 && u <= nx_ - 1 && v <= ny_ - 1)) return s;  // NaN lands here too
  const int i = std::min(static_cast<int>(u), nx_ - 2);
  const int j = std::min(static_cast<int>(v), ny_ - 2);
  const double fu = u - i, fv = v - j;
  const std::size_t k00 = index(i, j), k10 = k00 + 1, k01 = k00 + static_cast<std::size_t>(nx_),
                    k11 = k01 + 1;
  const auto d = [](float f) { return static_cast<double>(f); };
  const double z00 = d(z_[k00]), z10 = d(z_[k10]), z01 = d(z_[k01]), z11 = d(z_[k11]);
  if (std::isnan(z00) || std::isnan(z10) || std::isnan(z01) || std::isnan(z11)) return s;
  const double w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
  s.valid = true;
  s.z = w00 * z00 + w10 * z10 + w01 * z01 + w11 * z11;
  s.dz_dx = w00 * d(gx_[k00]) + w10 * d(gx_[k10]) + w01 * d(gx_[k01]) + w11 * d(gx_[k11]);
  s.dz_dy = w00 * d(gy_[k00]) + w10 * d(gy_[k10]) + w01 * d(gy_[k01]) + w11 * d(gy_[k11]);
  return s;
}

}  // namespace dozer::design
