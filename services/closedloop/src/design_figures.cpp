#include "dozer/closedloop/design_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace dozer::closedloop {

namespace {
constexpr int kClamped = 2, kFinishing = 3;  // control::DesignState
}

DesignTracker::DesignTracker(const design::Tin& tin, const sim::Terrain& terrain, double blade_width)
    : half_width_(0.5 * blade_width),
      origin_(terrain.origin()),
      cell_(terrain.cell_size()),
      nx_(terrain.nx()),
      ny_(terrain.ny()),
      mark_(static_cast<std::size_t>(terrain.nx()) * static_cast<std::size_t>(terrain.ny()), 0) {
  // The truth lookup: the design rasterised at the terrain's node spacing (exact on a face; a
  // coarser spacing only for a design too large for that).
  design::GridParams gp;
  gp.max_nodes = 16u << 20;
  const design::Bounds b = design::bounds(tin);
  const double area = (b.x_max - b.x_min + 1.0) * (b.y_max - b.y_min + 1.0);
  gp.resolution = std::max(cell_, std::sqrt(area / static_cast<double>(gp.max_nodes)) * 1.05);
  grid_.build(tin, gp, design::content_id(tin));
}

void DesignTracker::on_cycle(const Eigen::Vector3d& p_IE_I, const Eigen::Quaterniond& q_IV, bool is_auto,
                             int design_state, double design_lift, double reported_clearance, double dt) {
  if (!is_auto) return;
  const Eigen::Vector3d across = q_IV * Eigen::Vector3d::UnitY();  // the edge lies along y of V
  // The true edge's lowest point above the design (both ends and between).
  bool over = false;
  double lowest = 1e9;
  for (int k = -4; k <= 4; ++k) {
    const Eigen::Vector3d p = p_IE_I + (half_width_ * k / 4.0) * across;
    const design::DesignSample d = grid_.at(p.x(), p.y());
    if (!d.valid) continue;
    over = true;
    lowest = std::min(lowest, p.z() - d.z);
  }
  if (!over) return;
  any_auto_ = true;
  clearance_min_ = std::min(clearance_min_, lowest);
  if (lowest < 0.0) below_s_ += dt;
  if (std::isfinite(reported_clearance)) reported_min_ = std::min(reported_min_, reported_clearance);
  // Mark the nodes under the edge line (one node spacing along it).
  const bool on_grade = design_state == kClamped || (design_state == kFinishing && design_lift <= max_finish_lift);
  const double reach = half_width_ - edge_margin;
  const Eigen::Vector2d a(across.x(), across.y());
  const double n = a.norm();
  if (n < 1e-6 || reach <= 0.0) return;
  const Eigen::Vector2d u = a / n;
  for (double s = -reach; s <= reach + 1e-9; s += 0.5 * cell_) {
    const Eigen::Vector2d q = p_IE_I.head<2>() + s * u;
    const int ix = static_cast<int>(std::lround((q.x() - origin_.x()) / cell_));
    const int iy = static_cast<int>(std::lround((q.y() - origin_.y()) / cell_));
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) continue;
    mark_[flat(ix, iy)] = on_grade ? 2 : 1;
  }
}

void DesignTracker::on_pile_left(const Eigen::Vector3d& p_IE_I, double yaw, double length) {
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), u(-std::sin(yaw), std::cos(yaw));
  for (double a = -cell_; a <= length + 1e-9; a += 0.5 * cell_) {
    for (double s = -half_width_; s <= half_width_ + 1e-9; s += 0.5 * cell_) {
      const Eigen::Vector2d q = p_IE_I.head<2>() + a * f + s * u;
      const int ix = static_cast<int>(std::lround((q.x() - origin_.x()) / cell_));
      const int iy = static_cast<int>(std::lround((q.y() - origin_.y()) / cell_));
      if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) continue;
      std::uint8_t& m = mark_[flat(ix, iy)];
      if (m == 2) m = 1;
    }
  }
}

DesignFigures DesignTracker::finish(const sim::Terrain& terrain) const {
  DesignFigures f;
  f.name = grid_.name();
  std::vector<double> graded;
  double sum = 0.0, sum2 = 0.0;
  f.dz_min_m = 1e9;
  f.graded_dz_min_m = 1e9;
  f.graded_dz_max_m = -1e9;
  std::uint64_t within = 0;
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const Eigen::Vector2d p = terrain.position({ix, iy});
      const design::DesignSample d = grid_.at(p.x(), p.y());
      if (!d.valid) continue;
      const double dz = terrain.surface_at({ix, iy}) - d.z;
      ++f.design_nodes;
      if (dz < f.dz_min_m) {
        f.dz_min_m = dz;
        f.dz_min_x = p.x();
        f.dz_min_y = p.y();
      }
      if (dz < -0.02) ++f.below_2cm_nodes;
      const std::uint8_t m = mark_[flat(ix, iy)];
      if (m == 0) continue;
      ++f.worked_nodes;
      if (m != 2) continue;
      graded.push_back(dz);
      sum += dz;
      sum2 += dz * dz;
      f.graded_dz_min_m = std::min(f.graded_dz_min_m, dz);
      f.graded_dz_max_m = std::max(f.graded_dz_max_m, dz);
      if (std::abs(dz) <= 0.03) ++within;
    }
  }
  if (f.design_nodes == 0) f.dz_min_m = 0.0;
  f.graded_nodes = graded.size();
  if (!graded.empty()) {
    const double n = static_cast<double>(graded.size());
    f.graded_dz_mean_m = sum / n;
    f.graded_dz_rms_m = std::sqrt(sum2 / n);
    f.graded_within_3cm = static_cast<double>(within) / n;
    auto pct = [&](double p) {
      std::vector<double> v = graded;
      const auto k = static_cast<std::size_t>(std::clamp(p * (n - 1.0), 0.0, n - 1.0));
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
      return v[k];
    };
    f.graded_dz_p02_m = pct(0.02);
    f.graded_dz_p98_m = pct(0.98);
  } else {
    f.graded_dz_min_m = f.graded_dz_max_m = 0.0;
  }
  f.graded_fraction = f.worked_nodes > 0 ? static_cast<double>(f.graded_nodes) / static_cast<double>(f.worked_nodes) : 0.0;
  f.any_auto = any_auto_;
  f.edge_clearance_min_m = any_auto_ ? clearance_min_ : 0.0;
  f.edge_below_s = below_s_;
  f.reported_clearance_min_m = reported_min_ < 1e8 ? reported_min_ : 0.0;
  return f;
}

void DesignTracker::write_csv(const std::filesystem::path& file, const sim::Terrain& terrain, double step) const {
  std::ofstream o(file);
  if (!o) throw std::runtime_error("cannot write " + file.string());
  o << "x,y,z_true,z_design,dz,graded,worked\n";
  o.precision(10);
  const int stride = std::max(1, static_cast<int>(std::lround(step / cell_)));
  for (int iy = 0; iy < ny_; iy += stride) {
    for (int ix = 0; ix < nx_; ix += stride) {
      const Eigen::Vector2d p = terrain.position({ix, iy});
      const design::DesignSample d = grid_.at(p.x(), p.y());
      if (!d.valid) continue;
      const double z = terrain.surface_at({ix, iy});
      const std::uint8_t m = mark_[flat(ix, iy)];
      o << p.x() << ',' << p.y() << ',' << z << ',' << d.z << ',' << z - d.z << ',' << (m == 2 ? 1 : 0) << ','
        << (m != 0 ? 1 : 0) << '\n';
    }
  }
  if (!o) throw std::runtime_error("cannot write " + file.string());
}

std::string to_json(const DesignFigures& f) {
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "{\n    \"name\": \"%s\",\n    \"design_nodes\": %llu,\n    \"worked_nodes\": %llu,\n"
                "    \"graded_nodes\": %llu,\n    \"graded_fraction\": %.4f,\n    \"graded_dz_mean_m\": %.4f,\n"
                "    \"graded_dz_rms_m\": %.4f,\n    \"graded_dz_min_m\": %.4f,\n    \"graded_dz_max_m\": %.4f,\n"
                "    \"graded_dz_p02_m\": %.4f,\n    \"graded_dz_p98_m\": %.4f,\n    \"graded_within_3cm\": %.4f,\n"
                "    \"dz_min_m\": %.4f,\n    \"dz_min_x\": %.2f,\n    \"dz_min_y\": %.2f,\n"
                "    \"below_2cm_nodes\": %llu,\n    \"edge_clearance_min_m\": %.4f,\n    \"edge_below_s\": %.2f,\n"
                "    \"reported_clearance_min_m\": %.4f\n  }",
                f.name.c_str(), static_cast<unsigned long long>(f.design_nodes),
                static_cast<unsigned long long>(f.worked_nodes), static_cast<unsigned long long>(f.graded_nodes),
                f.graded_fraction, f.graded_dz_mean_m, f.graded_dz_rms_m, f.graded_dz_min_m, f.graded_dz_max_m,
                f.graded_dz_p02_m, f.graded_dz_p98_m, f.graded_within_3cm, f.dz_min_m, f.dz_min_x, f.dz_min_y,
                static_cast<unsigned long long>(f.below_2cm_nodes), f.edge_clearance_min_m, f.edge_below_s,
                f.reported_clearance_min_m);
  return buf;
}

}  // namespace dozer::closedloop
