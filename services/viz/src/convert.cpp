#include "dozer/viz/convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "dozer/dds/time.hpp"
#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"
#include "dozer/spline/piecewise_cubic.hpp"

namespace dozer::viz {

namespace {

bool finite(const geometry_msgs::msg::Pose& p) {
  const auto& q = p.orientation();
  const double n = q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z();
  return std::isfinite(p.position().x()) && std::isfinite(p.position().y()) &&
         std::isfinite(p.position().z()) && std::isfinite(n) && std::fabs(n - 1.0) < 1e-3;
}

Eigen::Isometry3d iso(const geometry_msgs::msg::Pose& p) {
  const auto& q = p.orientation();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position().x(), p.position().y(), p.position().z());
  return X;
}

geometry_msgs::msg::TransformStamped transform(const builtin_interfaces::msg::Time& stamp,
                                               const std::string& parent, const std::string& child,
                                               const Eigen::Isometry3d& X) {
  geometry_msgs::msg::TransformStamped t;
  t.header().stamp(stamp);
  t.header().frame_id(parent);
  t.child_frame_id(child);
  t.transform().translation().x(X.translation().x());
  t.transform().translation().y(X.translation().y());
  t.transform().translation().z(X.translation().z());
  const Eigen::Quaterniond q(X.rotation());
  t.transform().rotation().w(q.w());
  t.transform().rotation().x(q.x());
  t.transform().rotation().y(q.y());
  t.transform().rotation().z(q.z());
  return t;
}

}  // namespace

bool to_tf(const dozer_msgs::msg::VehicleState& state, const Eigen::Isometry3d& X_VS,
           const Frames& frames, tf2_msgs::msg::TFMessage& out) {
  if (!finite(state.pose_IV()) || !finite(state.pose_IE())) return false;
  const auto& stamp = state.header().stamp();
  const Eigen::Isometry3d X_IV = iso(state.pose_IV());
  const Eigen::Isometry3d X_IE = iso(state.pose_IE());
  out.transforms().clear();
  out.transforms().push_back(transform(stamp, frames.map, frames.odom, Eigen::Isometry3d::Identity()));
  out.transforms().push_back(transform(stamp, frames.odom, frames.base, X_IV));
  out.transforms().push_back(transform(stamp, frames.base, frames.lidar, X_VS));
  out.transforms().push_back(transform(stamp, frames.base, frames.blade, X_IV.inverse() * X_IE));
  return true;
}

bool to_path(const dozer_msgs::msg::NominalPath& path, double step, const Frames& frames,
             nav_msgs::msg::Path& out) {
  out.header().stamp(path.header().stamp());
  out.header().frame_id(frames.map);
  out.poses().clear();
  spline::PiecewiseCubic curve;
  if (!path.valid() || !(step > 0.0) || !spline::from_msg(path, curve) || !std::isfinite(path.heading())) {
    return false;
  }
  const double c = std::cos(path.heading()), s = std::sin(path.heading());
  const double lo = std::max(0.0, curve.s_begin()), hi = curve.s_end();
  const int n = static_cast<int>(std::floor((hi - lo) / step + 1e-9));
  if (n < 0 || n > 4096) return false;
  for (int k = 0; k <= n; ++k) {
    const double d = lo + k * step;
    const spline::Sample z = curve.evaluate(d);
    geometry_msgs::msg::PoseStamped p;
    p.header(out.header());
    p.pose().position().x(path.start().x() + d * c);
    p.pose().position().y(path.start().y() + d * s);
    p.pose().position().z(z.z);
    // Yaw along the heading, pitched up by the path's slope (nose-up positive about −y).
    const Eigen::Quaterniond q = Eigen::AngleAxisd(path.heading(), Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(-std::atan(z.dzds), Eigen::Vector3d::UnitY());
    p.pose().orientation().w(q.w());
    p.pose().orientation().x(q.x());
    p.pose().orientation().y(q.y());
    p.pose().orientation().z(q.z());
    out.poses().push_back(p);
  }
  return true;
}

bool to_blade(const dozer_msgs::msg::VehicleState& state, double width, double height,
              const Frames& frames, geometry_msgs::msg::PolygonStamped& out) {
  if (!finite(state.pose_IE())) return false;
  const Eigen::Isometry3d X_IE = iso(state.pose_IE());
  out.header().stamp(state.header().stamp());
  out.header().frame_id(frames.map);
  out.polygon().points().clear();
  const double h = 0.5 * width;
  for (const Eigen::Vector3d& r_E : {Eigen::Vector3d(0, -h, 0), Eigen::Vector3d(0, h, 0),
                                     Eigen::Vector3d(0, h, height), Eigen::Vector3d(0, -h, height)}) {
    const Eigen::Vector3d p = X_IE * r_E;
    geometry_msgs::msg::Point32 q;
    q.x(static_cast<float>(p.x()));
    q.y(static_cast<float>(p.y()));
    q.z(static_cast<float>(p.z()));
    out.polygon().points().push_back(q);
  }
  return true;
}

void to_diagnostics(const std::vector<dozer_msgs::msg::Health>& health,
                    const std::vector<std::int64_t>& received_ns, std::int64_t now_ns,
                    std::int64_t stale_ns, const Frames& frames,
                    diagnostic_msgs::msg::DiagnosticArray& out) {
  out.header().stamp(dds::to_msg(now_ns));
  out.header().frame_id(frames.base);
  out.status().clear();
  for (std::size_t i = 0; i < health.size(); ++i) {
    const auto& h = health[i];
    diagnostic_msgs::msg::DiagnosticStatus d;
    d.name(h.service().to_string());
    d.hardware_id(h.host().to_string());
    const bool stale = i < received_ns.size() && now_ns - received_ns[i] > stale_ns;
    // Health_Constants: 0 starting, 1 ok, 2 degraded, 3 fault, 4 stopping.
    d.level(stale ? 3 : h.state() == 1 ? 0 : h.state() == 3 ? 2 : 1);
    std::string message;
    for (const auto& f : h.faults()) message += (message.empty() ? "" : "; ") + f.to_string();
    if (stale) message = "no Health for " + std::to_string((now_ns - received_ns[i]) / 1'000'000) + " ms";
    d.message(message.empty() ? "ok" : message);
    for (const auto& c : h.counters()) {
      diagnostic_msgs::msg::KeyValue kv;
      kv.key(c.name().to_string());
      kv.value(std::to_string(c.value()));
      d.values().push_back(kv);
    }
    for (const auto& g : h.gauges()) {
      diagnostic_msgs::msg::KeyValue kv;
      kv.key(g.name().to_string());
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", g.value());
      kv.value(buf);
      d.values().push_back(kv);
    }
    out.status().push_back(d);
  }
}

bool ElevationMirror::on_tile(const dozer_msgs::msg::MapTile& m) {
  maptile::TileLayers layers;
  if (!maptile::from_msg(m, layers) || !(m.resolution() > 0.0F) || !std::isfinite(m.origin_x()) ||
      !std::isfinite(m.origin_y())) {
    ++rejected_;
    return false;
  }
  if (m.map_epoch() != epoch_ || m.resolution() != resolution_) {
    tiles_.clear();
    epoch_ = m.map_epoch();
    resolution_ = m.resolution();
  }
  const auto key = std::make_pair(m.tile_ix(), m.tile_iy());
  auto it = tiles_.find(key);
  if (it != tiles_.end() && it->second.revision > m.revision()) {
    ++rejected_;
    return false;
  }
  if (it == tiles_.end() && tiles_.size() >= max_tiles_) {
    // Drop the farthest tile from where the grid was last drawn.
    auto far = tiles_.begin();
    double worst = -1.0;
    for (auto t = tiles_.begin(); t != tiles_.end(); ++t) {
      const double d = std::hypot(t->second.origin_x - last_cx_, t->second.origin_y - last_cy_);
      if (d > worst) {
        worst = d;
        far = t;
      }
    }
    tiles_.erase(far);
  }
  Tile& t = tiles_[key];
  t.revision = m.revision();
  t.origin_x = m.origin_x();
  t.origin_y = m.origin_y();
  t.nx = layers.cells_x;
  t.ny = layers.cells_y;
  t.z = std::move(layers.z);
  return true;
}

bool ElevationMirror::to_grid(double cx, double cy, double half_size, std::int64_t stamp_ns,
                              const Frames& frames, foxglove_msgs::msg::Grid& out) {
  if (tiles_.empty() || !(resolution_ > 0.0F) || !std::isfinite(cx) || !std::isfinite(cy)) return false;
  last_cx_ = cx;
  last_cy_ = cy;
  const double r = static_cast<double>(resolution_);
  const auto cells = static_cast<std::int64_t>(std::ceil(2.0 * half_size / r));
  if (cells <= 0 || cells > 4000) return false;
  // Cell-aligned corner so the grid's cells coincide with the map's.
  const double x0 = std::floor((cx - half_size) / r) * r, y0 = std::floor((cy - half_size) / r) * r;
  const auto n = static_cast<std::uint32_t>(cells);
  std::vector<float> z(static_cast<std::size_t>(n) * n, std::numeric_limits<float>::quiet_NaN());
  for (const auto& [key, t] : tiles_) {
    for (std::uint16_t j = 0; j < t.ny; ++j) {
      const auto row = static_cast<std::int64_t>(std::llround((t.origin_y + (j + 0.5) * r - y0) / r - 0.5));
      if (row < 0 || row >= cells) continue;
      for (std::uint16_t i = 0; i < t.nx; ++i) {
        const auto col = static_cast<std::int64_t>(std::llround((t.origin_x + (i + 0.5) * r - x0) / r - 0.5));
        if (col < 0 || col >= cells) continue;
        z[static_cast<std::size_t>(row) * n + static_cast<std::size_t>(col)] = t.z[static_cast<std::size_t>(j) * t.nx + i];
      }
    }
  }
  out.timestamp(dds::to_msg(stamp_ns));
  out.frame_id(frames.map);
  out.pose().position().x(x0);
  out.pose().position().y(y0);
  out.pose().position().z(0.0);
  out.pose().orientation().w(1.0);
  out.pose().orientation().x(0.0);
  out.pose().orientation().y(0.0);
  out.pose().orientation().z(0.0);
  out.column_count(n);
  out.cell_size().x(r);
  out.cell_size().y(r);
  out.cell_stride(4);
  out.row_stride(4 * n);
  out.fields().clear();
  foxglove_msgs::msg::PackedElementField f;
  f.name("elevation");
  f.offset(0);
  f.type(7);  // FLOAT32
  out.fields().push_back(f);
  out.data().resize(z.size() * 4);
  std::memcpy(out.data().data(), z.data(), out.data().size());  // little-endian float32
  return true;
}

}  // namespace dozer::viz
