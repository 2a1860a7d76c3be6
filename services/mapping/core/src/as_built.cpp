#include "dozer/mapping/as_built.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace dozer::mapping {

std::string validate(const AsBuiltParams& p) {
  auto bad = [](const char* key, double v, const char* what) {
    return std::string(key) + " = " + std::to_string(v) + ": " + what;
  };
  if (!(p.blade_width > 0.0 && p.blade_width < 20.0)) return bad("blade_width", p.blade_width, "in (0, 20) m");
  if (!(p.blade_sigma > 0.0 && p.blade_sigma < 1.0)) return bad("blade_sigma", p.blade_sigma, "in (0, 1) m");
  if (!(p.blade_margin >= 0.0 && p.blade_margin < 1.0)) return bad("blade_margin", p.blade_margin, "in [0, 1) m");
  if (!(p.traversal_gap > 0.0)) return bad("traversal_gap", p.traversal_gap, "> 0 s");
  if (!(p.dust_height > 0.0)) return bad("dust_height", p.dust_height, "> 0 m");
  if (p.dust_max_count < 0) return bad("dust_max_count", p.dust_max_count, ">= 0");
  if (!(p.heap_reach >= 0.0 && p.heap_reach <= 10.0)) return bad("heap_reach", p.heap_reach, "in [0, 10] m");
  if (!(p.heap_side >= 0.0 && p.heap_side <= 5.0)) return bad("heap_side", p.heap_side, "in [0, 5] m");
  if (!(p.heap_blade_down > 0.0)) return bad("heap_blade_down", p.heap_blade_down, "> 0 m");
  if (!(p.blade_height > 0.0 && p.blade_height < 10.0)) return bad("blade_height", p.blade_height, "in (0, 10) m");
  if (!(p.heap_over >= 0.0 && p.heap_over < 10.0)) return bad("heap_over", p.heap_over, "in [0, 10) m");
  if (p.heap_min_points < 1) return bad("heap_min_points", p.heap_min_points, ">= 1");
  if (!(p.heap_confirm >= 0.0 && p.heap_confirm < 5.0)) return bad("heap_confirm", p.heap_confirm, "in [0, 5) m");
  if (!(p.heap_confirm_time > 0.0)) return bad("heap_confirm_time", p.heap_confirm_time, "> 0 s");
  if (p.heap_mean_frames < 1) return bad("heap_mean_frames", p.heap_mean_frames, ">= 1");
  return {};
}

AsBuiltLayer::AsBuiltLayer(double resolution, const AsBuiltParams& params)
    : res_(resolution), p_(params) {}

bool AsBuiltLayer::is_dust(const ElevationMap& map, const CellIndex& c) const {
  const Cell* cell = map.find_cell(c);
  if (cell == nullptr || !cell->observed()) return false;
  if (cell->count > static_cast<std::uint32_t>(p_.dust_max_count)) return false;
  std::array<float, 8> z{};
  std::size_t n = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const Cell* nb = map.find_cell({c.ix + dx, c.iy + dy});
      if (nb != nullptr && nb->observed()) z[n++] = nb->z;
    }
  }
  if (n < 3) return false;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(n / 2), z.begin() + static_cast<std::ptrdiff_t>(n));
  return cell->z - z[n / 2] > static_cast<float>(p_.dust_height);
}

std::optional<float> AsBuiltLayer::height(const ElevationMap& map, const CellIndex& c, Source* source) const {
  Source unused{};
  Source& src = source != nullptr ? *source : unused;
  const Cell* cell = map.find_cell(c);
  const bool have_map = cell != nullptr && cell->observed() && !is_dust(map, c);
  const auto it = cells_.find(key(c));
  // The heap's points, when they are the newest measurement of the cell.
  if (const auto h = heap_.find(key(c)); h != heap_.end() && h->second.t > -1e29F &&
                                         (!have_map || h->second.t >= cell->t) &&
                                         (it == cells_.end() || it->second.n == 0 || h->second.t > it->second.t)) {
    src = Source::kHeap;
    return h->second.z;
  }
  // The edge's measurement stands until the lidar sees something else there: a newer map value
  // within blade_override of it is the same ground seen with the lidar's larger error.
  if (it != cells_.end() && it->second.n > 0) {
    const Measure& m = it->second;
    const float z = m.cover * m.z + (1.0F - m.cover) * m.z_ref;  // the cell's mean ground
    if (!have_map || m.t >= cell->t || std::abs(cell->z - z) <= static_cast<float>(p_.blade_override)) {
      src = Source::kEdge;
      return z;
    }
  }
  src = Source::kMap;
  if (have_map) return cell->z;
  return std::nullopt;
}

// Height of a cell as the edge starts crossing it: its as-built height, or, for a cell the lidar
// never hit (its 70 columns leave lines of cells unobserved at 5–10 m), the mean of the known
// cells within two cells (at least 3): whether the edge cuts there is told from the ground around.
std::optional<float> AsBuiltLayer::height_before(const ElevationMap& map, const CellIndex& c) const {
  if (auto z = height(map, c)) return z;
  double sum = 0.0;
  int n = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      if (auto z = height(map, {c.ix + dx, c.iy + dy})) {
        sum += static_cast<double>(*z);
        ++n;
      }
    }
  }
  if (n < 3) return std::nullopt;
  return static_cast<float>(sum / n);
}

void AsBuiltLayer::on_state(const ElevationMap& map, const VehicleSample& s) {
  if (!p_.blade || !map.has_time_origin()) return;
  ++stamp_;
  const float t = map.map_time(s.t);
  const Eigen::Vector3d y_E = s.q_IE * Eigen::Vector3d::UnitY();  // along the edge, to the left
  const double hw = 0.5 * p_.blade_width;
  const int samples = static_cast<int>(std::ceil(p_.blade_width / (0.5 * res_))) + 1;
  // The edge's direction in plan and the half extent of a cell along it [m].
  Eigen::Vector2d y_h = y_E.head<2>();
  if (y_h.norm() < 1e-6) return;
  y_h.normalize();
  const double half_extent = 0.5 * res_ * (std::abs(y_h.x()) + std::abs(y_h.y()));
  for (int k = 0; k < samples; ++k) {
    const double u = -hw + p_.blade_width * static_cast<double>(k) / (samples - 1);
    const Eigen::Vector3d p = s.p_IE_I + u * y_E;
    const CellIndex c = index_of(Position(p.x(), p.y()), res_);
    // At a blade end the cell reaches beyond the edge, where the windrow is spilled while the
    // edge passes: only the part under the edge (its share across the edge, `cover`) is cut to
    // the edge's height, the rest keeps the ground it had (in the gentle run, taking the edge for
    // the whole cell put such cells 3–20 cm below the plant's surface).
    const double u_c = (center_of(c, res_) - s.p_IE_I.head<2>()).dot(y_h);
    const auto cover = static_cast<float>(std::clamp((hw - (std::abs(u_c) - half_extent)) / (2.0 * half_extent), 0.0, 1.0));
    if (!(cover > 0.0F)) continue;
    const std::uint64_t kc = key(c);
    auto& seen = seen_[kc];
    if (seen == stamp_) continue;  // one sample per cell and state
    seen = stamp_;
    const auto z_edge = static_cast<float>(p.z());
    auto it = cells_.find(kc);
    if (it != cells_.end() && t - it->second.t <= static_cast<float>(p_.traversal_gap)) {
      // The same crossing: average the edge over it while it stays below the height the
      // crossing began at (the cell's ground is what the edge leaves behind).
      Measure& m = it->second;
      if (z_edge < m.z_ref - static_cast<float>(p_.blade_margin)) {
        ++m.n;
        m.z += (z_edge - m.z) / static_cast<float>(m.n);
        m.cover = std::max(m.cover, cover);
        m.t = t;
      }
      continue;
    }
    const std::optional<float> ref = height_before(map, c);
    if (!ref || !(z_edge < *ref - static_cast<float>(p_.blade_margin))) continue;
    cells_[kc] = Measure{z_edge, *ref, t, 1, cover};
  }
}

void AsBuiltLayer::on_points(const ElevationMap& map, const std::vector<ObstaclePoint>& points,
                             const VehicleSample& s) {
  if (!p_.heap || !map.has_time_origin()) return;
  const Eigen::Vector2d e = s.p_IE_I.head<2>();
  Eigen::Vector2d y_E = (s.q_IE * Eigen::Vector3d::UnitY()).head<2>();
  if (y_E.norm() < 1e-6) return;
  y_E.normalize();
  const Eigen::Vector2d x_E(y_E.y(), -y_E.x());  // ahead of the edge, level
  // The blade is down (pushing) when its edge is near the ground under it.
  const std::optional<float> ground = height_before(map, index_of(Position(e.x(), e.y()), res_));
  if (ground && s.p_IE_I.z() < static_cast<double>(*ground) + p_.heap_blade_down) {
    const double half = 0.5 * p_.blade_width + p_.heap_side;
    const auto top = static_cast<float>(s.p_IE_I.z() + p_.blade_height + p_.heap_over);
    const CellIndex a = index_of(Position(e - Eigen::Vector2d::Constant(p_.heap_reach + half)), res_);
    const CellIndex b = index_of(Position(e + Eigen::Vector2d::Constant(p_.heap_reach + half)), res_);
    for (std::int32_t iy = a.iy; iy <= b.iy; ++iy) {
      for (std::int32_t ix = a.ix; ix <= b.ix; ++ix) {
        const Eigen::Vector2d d = center_of({ix, iy}, res_) - e;
        const double ahead = d.dot(x_E);
        if (ahead < 0.0 || ahead > p_.heap_reach || std::abs(d.dot(y_E)) > half) continue;
        float& cap = heap_[key({ix, iy})].z_cap;
        cap = std::max(cap, top);
      }
    }
  }
  if (heap_.empty()) return;
  touched_.clear();
  for (const ObstaclePoint& q : points) {
    if (!q.above_ground) continue;
    const auto k = key(index_of(Position(q.p_I.x(), q.p_I.y()), res_));
    const auto it = heap_.find(k);
    if (it == heap_.end() || q.p_I.z() > it->second.z_cap) continue;  // above the blade's top: not its soil
    if (it->second.n == 0) touched_.push_back(k);
    it->second.sum += static_cast<double>(q.p_I.z());
    ++it->second.n;
  }
  const float t = map.map_time(s.t);
  for (const std::uint64_t k : touched_) {
    Heap& h = heap_[k];
    if (h.n >= static_cast<std::uint32_t>(p_.heap_min_points)) {
      const auto z = static_cast<float>(h.sum / h.n);
      const auto tol = static_cast<float>(p_.heap_confirm);
      const bool same = h.t > -1e29F && std::abs(z - h.z) <= tol;
      const bool fresh = t - h.t_pending <= static_cast<float>(p_.heap_confirm_time) &&
                         std::abs(z - h.z_pending) <= tol;
      if (tol <= 0.0F || same) {
        // The surface seen again: into the mean of its confirmed frames.
        const auto m = static_cast<float>(std::min<std::uint32_t>(h.frames + 1, static_cast<std::uint32_t>(std::max(1, p_.heap_mean_frames))));
        h.z = h.frames == 0 || tol <= 0.0F ? z : h.z + (z - h.z) / m;
        h.frames = tol <= 0.0F ? 1 : h.frames + 1;
        h.t = t;
        h.t_pending = -1e30F;
      } else if (fresh) {
        // A new surface seen twice: its mean starts from the two frames.
        h.z = p_.heap_mean_frames > 1 ? 0.5F * (h.z_pending + z) : z;
        h.frames = p_.heap_mean_frames > 1 ? 2 : 1;
        h.t = t;
        h.t_pending = -1e30F;
      } else {
        h.z_pending = z;
        h.t_pending = t;
      }
    }
    h.sum = 0.0;
    h.n = 0;
  }
}

}  // namespace dozer::mapping
