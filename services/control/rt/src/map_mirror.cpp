#include "dozer/control_rt/map_mirror.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"

namespace dozer::control_rt {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kOriginTolerance = 1e-3;  // [m] origin vs key · tile side

std::int64_t to_ns(const builtin_interfaces::msg::Time& t) {
  return std::int64_t{t.sec()} * 1'000'000'000 + t.nanosec();
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Extremes of the cubic z(d) = g0 + g1 d + g2 d² + g3 d³ on [0, len]: of z and of dz/ds
// (candidates: the ends and the interior stationary points), and |d²z/ds²| (linear: the ends).
struct Extremes {
  double z = 0.0, slope = 0.0, curvature = 0.0;  // max |·|
};
Extremes extremes(const spline::Segment& g, double len) {
  auto z = [&](double d) { return g.g0 + d * (g.g1 + d * (g.g2 + d * g.g3)); };
  auto dz = [&](double d) { return g.g1 + d * (2.0 * g.g2 + 3.0 * d * g.g3); };
  Extremes e;
  e.z = std::max(std::abs(z(0.0)), std::abs(z(len)));
  e.slope = std::max(std::abs(dz(0.0)), std::abs(dz(len)));
  e.curvature = std::max(std::abs(2.0 * g.g2), std::abs(2.0 * g.g2 + 6.0 * g.g3 * len));
  // dz/ds is extreme where d²z/ds² = 0: d = −g2 / (3 g3).
  if (g.g3 != 0.0) {
    const double d = -g.g2 / (3.0 * g.g3);
    if (d > 0.0 && d < len) e.slope = std::max(e.slope, std::abs(dz(d)));
  }
  // z is extreme where dz/ds = 0: 3 g3 d² + 2 g2 d + g1 = 0.
  const double a = 3.0 * g.g3, b = 2.0 * g.g2, c = g.g1;
  if (a != 0.0) {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double r = std::sqrt(disc);
      for (const double d : {(-b + r) / (2.0 * a), (-b - r) / (2.0 * a)}) {
        if (d > 0.0 && d < len) e.z = std::max(e.z, std::abs(z(d)));
      }
    }
  } else if (b != 0.0) {
    const double d = -c / b;
    if (d > 0.0 && d < len) e.z = std::max(e.z, std::abs(z(d)));
  }
  // Non-finite anywhere (overflow of a huge coefficient) propagates as NaN/Inf into e.
  if (!std::isfinite(e.z) || !std::isfinite(e.slope) || !std::isfinite(e.curvature)) {
    e.z = e.slope = e.curvature = std::numeric_limits<double>::infinity();
  }
  return e;
}

}  // namespace

void read(const config::Node& n, PathLimits& p) {
  n.get("max_future_stamp", p.max_future_stamp, config::Range{0.0, 60.0});
  n.get("max_age", p.max_age, config::Range{0.01, 60.0});
  n.get("max_segments", p.max_segments,
        config::Range{1, static_cast<int>(dozer_msgs::msg::NominalPath_Constants::MAX_SEGMENTS)});
  n.get("min_knot_spacing", p.min_knot_spacing, config::Range{1e-6, 10.0});
  n.get("max_s_range", p.max_s_range, config::Range{0.1, 1000.0});
  n.get("max_abs_s", p.max_abs_s, config::Range{0.1, 10000.0});
  n.get("max_abs_z", p.max_abs_z, config::Range{1.0, 1e5});
  n.get("max_slope", p.max_slope, config::Range{0.01, 10.0});
  n.get("max_curvature", p.max_curvature, config::Range{0.01, 1000.0});
  n.get("max_start_distance", p.max_start_distance, config::Range{1.0, 10000.0});
}

void read(const config::Node& n, MapCheckParams& p) {
  n.get("enabled", p.enabled);
  n.get("tolerance", p.tolerance, config::Range{1e-3, 100.0});
  n.get("max_bad_fraction", p.max_bad_fraction, config::Range{0.0, 1.0});
  n.get("step", p.step, config::Range{0.01, 10.0});
  n.get("min_checked", p.min_checked, config::Range{1, 100000});
  n.get("max_check_points", p.max_check_points, config::Range{1, 100000});
  n.get("keep_radius", p.keep_radius, config::Range{1.0, 10000.0});
  n.get("tile_cells", p.tile_cells, config::Range{1, 1024});
  n.get("tile_resolution", p.tile_resolution, config::Range{0.001, 100.0});
  n.get("max_tiles", p.max_tiles, config::Range{1, 100000});
  n.get("max_future_stamp", p.max_future_stamp, config::Range{0.0, 60.0});
  n.get("max_tiles_per_wake", p.max_tiles_per_wake, config::Range{1, 100000});
  n.get("path", p.path);
}

const char* to_string(TileReject r) {
  switch (r) {
    case TileReject::kNone:
      return "ok";
    case TileReject::kGeometry:
      return "geometry";
    case TileReject::kFar:
      return "far";
    case TileReject::kStamp:
      return "stamp";
    case TileReject::kWriter:
      return "writer";
    case TileReject::kFull:
      return "full";
    case TileReject::kDecode:
      return "decode";
  }
  return "?";
}

const char* to_string(PathReject r) {
  switch (r) {
    case PathReject::kNone:
      return "ok";
    case PathReject::kStamp:
      return "stamp";
    case PathReject::kShape:
      return "shape";
    case PathReject::kValues:
      return "values";
    case PathReject::kFar:
      return "far";
    case PathReject::kMap:
      return "map";
    case PathReject::kWriter:
      return "writer";
  }
  return "?";
}

void MapMirror::set_machine(double x, double y) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  machine_known_ = true;
  machine_x_ = x;
  machine_y_ = y;
}

bool MapMirror::near_machine(double x, double y, double radius) const {
  return !machine_known_ || std::hypot(x - machine_x_, y - machine_y_) <= radius;
}

TileVerdict MapMirror::validate(const dozer_msgs::msg::MapTile& msg, std::int64_t now_ns) const {
  using R = TileReject;
  const double side = p_.tile_cells * p_.tile_resolution;
  const double res = static_cast<double>(msg.resolution());
  if (msg.cells_x() != p_.tile_cells || msg.cells_y() != p_.tile_cells) {
    return {R::kGeometry, std::to_string(msg.cells_x()) + "x" + std::to_string(msg.cells_y()) +
                              " cells, configured " + std::to_string(p_.tile_cells)};
  }
  if (!std::isfinite(res) || std::abs(res - p_.tile_resolution) > 1e-6 * p_.tile_resolution) {
    return {R::kGeometry, "resolution " + num(res) + " m, configured " + num(p_.tile_resolution)};
  }
  const double ox = msg.tile_ix() * side, oy = msg.tile_iy() * side;
  if (!(std::abs(msg.origin_x() - ox) <= kOriginTolerance) ||
      !(std::abs(msg.origin_y() - oy) <= kOriginTolerance)) {
    return {R::kGeometry, "origin (" + num(msg.origin_x()) + ", " + num(msg.origin_y()) +
                              ") is not key · side (" + num(ox) + ", " + num(oy) + ")"};
  }
  if (msg.encoding() != dozer_msgs::msg::MapTile_Constants::ENCODING_Q_DELTA_ZSTD ||
      msg.data().size() < maptile::kHeaderBytes ||
      msg.data().size() > dozer_msgs::msg::MapTile_Constants::MAX_DATA_BYTES) {
    return {R::kGeometry, "encoding " + std::to_string(msg.encoding()) + ", " +
                              std::to_string(msg.data().size()) + " bytes"};
  }
  if (msg.revision() == 0) return {R::kGeometry, "revision 0"};
  const std::int64_t stamp = to_ns(msg.stamp());
  if (stamp - now_ns > static_cast<std::int64_t>(p_.max_future_stamp * 1e9)) {
    return {R::kStamp,
            "stamp " + num(static_cast<double>(stamp - now_ns) * 1e-9) + " s in the future"};
  }
  if (!near_machine(ox + 0.5 * side, oy + 0.5 * side, p_.keep_radius)) {
    return {R::kFar, "centre (" + num(ox + 0.5 * side) + ", " + num(oy + 0.5 * side) +
                         ") farther than keep_radius from the machine"};
  }
  const auto key = std::make_pair(msg.tile_ix(), msg.tile_iy());
  const bool new_epoch = msg.map_epoch() != epoch_;
  if (!new_epoch && tiles_.size() >= static_cast<std::size_t>(p_.max_tiles) &&
      tiles_.find(key) == tiles_.end()) {
    return {R::kFull, std::to_string(tiles_.size()) + " tiles mirrored (max_tiles)"};
  }
  return {};
}

TileVerdict MapMirror::add(const dozer_msgs::msg::MapTile& msg, std::int64_t now_ns) {
  TileVerdict v = validate(msg, now_ns);
  if (!v) return v;
  maptile::TileLayers layers;
  const auto n = static_cast<std::uint16_t>(p_.tile_cells);
  const maptile::Result r = maptile::decode(msg.data(), msg.checksum(), layers, n, n);
  if (!r) return {TileReject::kDecode, std::string(maptile::to_string(r.error)) + ": " + r.detail};
  if (msg.map_epoch() != epoch_) reset(msg.map_epoch());
  const auto key = std::make_pair(msg.tile_ix(), msg.tile_iy());
  const std::int64_t stamp_ns = to_ns(msg.stamp());
  auto it = tiles_.find(key);
  // Older: keep ours. A lower revision with a newer stamp is a tile dozer-mapping made afresh
  // after evicting it without a store (its revisions restart at 1): the newer ground wins.
  if (it != tiles_.end() && it->second.revision > msg.revision() && it->second.stamp_ns >= stamp_ns)
    return v;
  Tile t;
  t.revision = msg.revision();
  t.stamp_ns = stamp_ns;
  t.origin_x = msg.origin_x();
  t.origin_y = msg.origin_y();
  t.z = std::move(layers.z);
  tiles_[key] = std::move(t);
  return v;
}

void MapMirror::reset(std::uint32_t epoch) {
  tiles_.clear();
  epoch_ = epoch;
}

std::size_t MapMirror::evict_far(double x, double y) {
  std::size_t n = 0;
  const double half = 0.5 * p_.tile_cells * p_.tile_resolution;
  for (auto it = tiles_.begin(); it != tiles_.end();) {
    const Tile& t = it->second;
    if (std::hypot(t.origin_x + half - x, t.origin_y + half - y) > p_.keep_radius) {
      it = tiles_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

double MapMirror::elevation(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return kNaN;
  const double r = p_.tile_resolution;
  const int cells = p_.tile_cells;
  // The key holding (x, y), then its cell: every mirrored tile has the configured geometry.
  const double fx = std::floor(x / r), fy = std::floor(y / r);
  if (std::abs(fx) > 2e9 || std::abs(fy) > 2e9) return kNaN;
  const auto cx = static_cast<std::int64_t>(fx), cy = static_cast<std::int64_t>(fy);
  auto floordiv = [](std::int64_t a, std::int64_t b) {
    return a >= 0 ? a / b : -((-a + b - 1) / b);
  };
  const std::int64_t kx = floordiv(cx, cells), ky = floordiv(cy, cells);
  if (kx < std::numeric_limits<std::int32_t>::min() ||
      kx > std::numeric_limits<std::int32_t>::max() ||
      ky < std::numeric_limits<std::int32_t>::min() ||
      ky > std::numeric_limits<std::int32_t>::max())
    return kNaN;
  const auto it = tiles_.find({static_cast<std::int32_t>(kx), static_cast<std::int32_t>(ky)});
  if (it == tiles_.end()) return kNaN;
  const auto ix = static_cast<std::size_t>(cx - kx * cells),
             iy = static_cast<std::size_t>(cy - ky * cells);
  const float z = it->second.z[iy * static_cast<std::size_t>(cells) + ix];
  return std::isfinite(z) ? static_cast<double>(z) : kNaN;
}

PathVerdict MapMirror::bounds(const dozer_msgs::msg::NominalPath& msg, std::int64_t now_ns) const {
  using R = PathReject;
  const PathLimits& l = p_.path;
  const double ahead = static_cast<double>(to_ns(msg.header().stamp()) - now_ns) * 1e-9;
  if (ahead > l.max_future_stamp) return {R::kStamp, "stamp " + num(ahead) + " s in the future"};
  if (-ahead > l.max_age)
    return {R::kStamp, "stamp " + num(-ahead) + " s old (max_age " + num(l.max_age) + ")"};
  const auto& segs = msg.segments();
  if (!msg.valid()) return {};  // an invalid path carries no curve: the loop drops the feedforward
  if (segs.empty() || segs.size() > static_cast<std::size_t>(l.max_segments)) {
    return {R::kShape,
            std::to_string(segs.size()) + " segments (1.." + std::to_string(l.max_segments) + ")"};
  }
  const double s_begin = segs.front().s0(), s_end = msg.s_end();
  if (!std::isfinite(s_begin) || !std::isfinite(s_end) || std::abs(s_begin) > l.max_abs_s ||
      std::abs(s_end) > l.max_abs_s || !(s_end - s_begin <= l.max_s_range)) {
    return {R::kShape, "s range [" + num(s_begin) + ", " + num(s_end) + "] m"};
  }
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const double next = k + 1 < segs.size() ? segs[k + 1].s0() : s_end;
    if (!(next - segs[k].s0() >= l.min_knot_spacing)) {
      return {R::kShape,
              "knots " + num(segs[k].s0()) + " and " + num(next) + " closer than min_knot_spacing"};
    }
  }
  const double sx = msg.start().x(), sy = msg.start().y(), h = msg.heading();
  if (!std::isfinite(sx) || !std::isfinite(sy) || !std::isfinite(h) || std::abs(h) > 100.0) {
    return {R::kValues, "start (" + num(sx) + ", " + num(sy) + "), heading " + num(h)};
  }
  // The reference over the whole range, segment by segment (exact extremes of each cubic).
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const auto& m = segs[k];
    const spline::Segment g{m.s0(), m.g0(), m.g1(), m.g2(), m.g3()};
    const double len = (k + 1 < segs.size() ? segs[k + 1].s0() : s_end) - g.s0;
    if (!std::isfinite(g.g0) || !std::isfinite(g.g1) || !std::isfinite(g.g2) ||
        !std::isfinite(g.g3)) {
      return {R::kValues, "segment " + std::to_string(k) + ": non-finite coefficient"};
    }
    const Extremes e = extremes(g, len);
    if (!(e.z <= l.max_abs_z) || !(e.slope <= l.max_slope) || !(e.curvature <= l.max_curvature)) {
      return {R::kValues, "segment " + std::to_string(k) + ": |z_G| " + num(e.z) + " m, |dz/ds| " +
                              num(e.slope) + ", |d2z/ds2| " + num(e.curvature) +
                              " 1/m beyond max_abs_z/max_slope/max_curvature"};
    }
  }
  if (!near_machine(sx, sy, l.max_start_distance)) {
    return {R::kFar, "start (" + num(sx) + ", " + num(sy) + ") farther than max_start_distance"};
  }
  return {};
}

PathCheck MapMirror::check(const PathBuffer& path) const {
  PathCheck c;
  if (!p_.enabled || !path.valid || path.curve.empty()) return c;
  const double ch = std::cos(path.heading), sh = std::sin(path.heading);
  const double s0 = path.curve.s_begin(), range = path.curve.s_end() - s0;
  // Bounded by count: at most max_check_points points, whatever the range and step.
  const double n_points = std::floor(range / p_.step) + 1.0;
  const int n = std::isfinite(n_points) && n_points > 0.0
                    ? static_cast<int>(std::min(n_points, static_cast<double>(p_.max_check_points)))
                    : 0;
  for (int i = 0; i < n; ++i) {
    const double s = s0 + i * p_.step;
    const double zc = elevation(path.start_x + s * ch, path.start_y + s * sh);
    if (!std::isfinite(zc)) continue;
    const double dev = std::abs(path.curve.evaluate(s).z - zc);
    ++c.checked;
    if (!(dev <= p_.tolerance)) ++c.bad;
    c.max_abs_dev = std::max(c.max_abs_dev, std::isfinite(dev) ? dev : 1e300);
  }
  c.accepted = c.checked < p_.min_checked ||
               static_cast<double>(c.bad) <= p_.max_bad_fraction * static_cast<double>(c.checked);
  return c;
}

}  // namespace dozer::control_rt
