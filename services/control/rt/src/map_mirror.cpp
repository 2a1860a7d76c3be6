#include "dozer/control_rt/map_mirror.hpp"

#include <cmath>
#include <limits>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::control_rt {

void read(const config::Node& n, MapCheckParams& p) {
  n.get("enabled", p.enabled);
  n.get("tolerance", p.tolerance, config::positive());
  n.get("max_bad_fraction", p.max_bad_fraction, config::Range{0.0, 1.0});
  n.get("step", p.step, config::positive());
  n.get("min_checked", p.min_checked, config::Range{1, 100000});
  n.get("keep_radius", p.keep_radius, config::positive());
}

maptile::Result MapMirror::add(const dozer_msgs::msg::MapTile& msg) {
  Tile t;
  maptile::Result r = maptile::from_msg(msg, t.layers);
  if (!r) return r;
  if (msg.map_epoch() != epoch_) {
    if (msg.map_epoch() < epoch_ && !tiles_.empty()) {
      r.error = maptile::Error::kBadHeader;
      r.detail = "tile of an older map epoch";
      return r;
    }
    tiles_.clear();
    epoch_ = msg.map_epoch();
  }
  const auto key = std::make_pair(msg.tile_ix(), msg.tile_iy());
  const std::int64_t stamp_ns =
      std::int64_t{msg.stamp().sec()} * 1'000'000'000 + msg.stamp().nanosec();
  auto it = tiles_.find(key);
  // Older: keep ours. A lower revision with a newer stamp is a tile dozer-mapping made afresh
  // after evicting it without a store (its revisions restart at 1): the newer ground wins.
  if (it != tiles_.end() && it->second.revision > msg.revision() && it->second.stamp_ns >= stamp_ns)
    return r;
  t.revision = msg.revision();
  t.stamp_ns = stamp_ns;
  t.origin_x = msg.origin_x();
  t.origin_y = msg.origin_y();
  t.resolution = msg.resolution();
  tiles_[key] = std::move(t);
  return r;
}

std::size_t MapMirror::evict_far(double x, double y) {
  std::size_t n = 0;
  for (auto it = tiles_.begin(); it != tiles_.end();) {
    const Tile& t = it->second;
    const double r = static_cast<double>(t.resolution);
    const double cx = t.origin_x + 0.5 * r * t.layers.cells_x;
    const double cy = t.origin_y + 0.5 * r * t.layers.cells_y;
    if (std::hypot(cx - x, cy - y) > p_.keep_radius) {
      it = tiles_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

double MapMirror::elevation(double x, double y) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [key, t] : tiles_) {
    const double r = static_cast<double>(t.resolution);
    const double fx = (x - t.origin_x) / r, fy = (y - t.origin_y) / r;
    if (fx < 0.0 || fy < 0.0 || fx >= t.layers.cells_x || fy >= t.layers.cells_y) continue;
    const auto ix = static_cast<std::size_t>(fx), iy = static_cast<std::size_t>(fy);
    const float z = t.layers.z[iy * t.layers.cells_x + ix];
    return std::isfinite(z) ? static_cast<double>(z) : kNaN;
  }
  return kNaN;
}

PathCheck MapMirror::check(const PathBuffer& path) const {
  PathCheck c;
  if (!p_.enabled || !path.valid || path.curve.empty()) return c;
  const double ch = std::cos(path.heading), sh = std::sin(path.heading);
  for (double s = path.curve.s_begin(); s <= path.curve.s_end(); s += p_.step) {
    const double zc = elevation(path.start_x + s * ch, path.start_y + s * sh);
    if (!std::isfinite(zc)) continue;
    const double dev = std::abs(path.curve.evaluate(s).z - zc);
    ++c.checked;
    if (dev > p_.tolerance) ++c.bad;
    c.max_abs_dev = std::max(c.max_abs_dev, dev);
  }
  c.accepted = c.checked < p_.min_checked ||
               static_cast<double>(c.bad) <= p_.max_bad_fraction * static_cast<double>(c.checked);
  return c;
}

}  // namespace dozer::control_rt
