#include "dozer/mapping/integrator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace dozer::mapping {

PointCounters& PointCounters::operator+=(const PointCounters& o) {
  in += o.in;
  fused += o.fused;
  not_finite += o.not_finite;
  range += o.range;
  self += o.self;
  outlier += o.outlier;
  gated += o.gated;
  variance += o.variance;
  obstacle += o.obstacle;
  no_pose += o.no_pose;
  no_tile += o.no_tile;
  return *this;
}

CloudIntegrator::CloudIntegrator(const MappingParams& params)
    : p_(params), X_VS_(params.mount.X_VS()) {}

namespace {

// Float boxes for the per-point test.
struct BoxF {
  float lo[3];
  float hi[3];
  bool contains(float x, float y, float z) const {
    return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
  }
};
BoxF to_f(const Box& b) {
  return {
      {static_cast<float>(b.min.x()), static_cast<float>(b.min.y()), static_cast<float>(b.min.z())},
      {static_cast<float>(b.max.x()), static_cast<float>(b.max.y()),
       static_cast<float>(b.max.z())}};
}

// One knot of the per-frame pose table: X_IS, and the slope to the next knot.
struct Knot {
  float R[9];   // R_IS row-major
  float dR[9];  // R_IS(next) − R_IS
  float p[3];   // p_IS_I
  float dp[3];
  float v[3];  // p_IV_I (lever arm origin for the attitude covariance)
  float n[3];  // R_IS^T e_z: I's vertical expressed in s
};

[[gnu::always_inline]] inline int fast_floor(float v) {
  const int i = static_cast<int>(v);
  return i - static_cast<int>(v < static_cast<float>(i));
}

[[maybe_unused]] constexpr int kKnots = CloudIntegrator::kKnots;  // clang 14 misses its uses in types

// A point of the frame in I at its own time, with what the variance model needs of it.
struct PointI {
  float x, y, h;  // [m] p_I; h is the elevation
  float np;       // [m] n·p_s: the point's offset from s along I's vertical
  float lx, ly;   // [m] lever arm from V's origin, in I
};

}  // namespace

// The frame's poses: X_IS sampled at kKnots + 1 instants across the points' time span, each
// point's pose blended linearly between the two knots around its time (integrator.hpp), and
// the vehicle's state at the frame middle.
struct CloudIntegrator::FramePoses {
  std::array<Knot, kKnots + 1> knots{};
  float t_lo = 0.0F;    // [s] offset of the first knot from the stamp
  float inv_dt = 0.0F;  // [1/s] knots per second of point time (0 for a frame without a span)
  Matrix6d pose_covariance = Matrix6d::Zero();  // at the middle knot
  Eigen::Isometry3d X_VE = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_IS_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();

  const Knot& middle() const { return knots[kKnots / 2]; }

  // p_I = X_IS(t)·p_s at point time offset tp [s].
  [[gnu::always_inline]] PointI to_world(float tp, float px, float py, float pz) const {
    float u = (tp - t_lo) * inv_dt;
    u = u < 0.0F ? 0.0F : (u > static_cast<float>(kKnots) ? static_cast<float>(kKnots) : u);
    int j = static_cast<int>(u);
    if (j >= kKnots) j = kKnots - 1;
    const float f = u - static_cast<float>(j);
    const Knot& K = knots[static_cast<std::size_t>(j)];
    const float R0 = K.R[0] + f * K.dR[0], R1 = K.R[1] + f * K.dR[1], R2 = K.R[2] + f * K.dR[2];
    const float R3 = K.R[3] + f * K.dR[3], R4 = K.R[4] + f * K.dR[4], R5 = K.R[5] + f * K.dR[5];
    const float R6 = K.R[6] + f * K.dR[6], R7 = K.R[7] + f * K.dR[7], R8 = K.R[8] + f * K.dR[8];
    PointI q;
    q.x = R0 * px + R1 * py + R2 * pz + K.p[0] + f * K.dp[0];
    q.y = R3 * px + R4 * py + R5 * pz + K.p[1] + f * K.dp[1];
    q.h = R6 * px + R7 * py + R8 * pz + K.p[2] + f * K.dp[2];
    q.np = R6 * px + R7 * py + R8 * pz;  // (R_IS p_s)·e_z = n·p_s
    q.lx = q.x - K.v[0];
    q.ly = q.y - K.v[1];
    return q;
  }
};

std::optional<CloudIntegrator::FramePoses> CloudIntegrator::sample_poses(
    double stamp, const FrameSpan& fs, const PoseHistory& history) const {
  FramePoses fp;
  const float span = fs.t_hi - fs.t_lo;
  fp.t_lo = fs.t_lo;
  fp.inv_dt = span > 0.0F ? static_cast<float>(kKnots) / span : 0.0F;
  for (int k = 0; k <= kKnots; ++k) {
    const double tk = stamp + static_cast<double>(fs.t_lo) + static_cast<double>(span) * k / kKnots;
    const auto s = history.at(tk);
    if (!s) return std::nullopt;
    const Eigen::Isometry3d X_IS = s->X_IV() * X_VS_;
    Knot& kn = fp.knots[static_cast<std::size_t>(k)];
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) kn.R[3 * r + q] = static_cast<float>(X_IS.linear()(r, q));
      kn.p[r] = static_cast<float>(X_IS.translation()[r]);
      kn.v[r] = static_cast<float>(s->p_IV_I[r]);
      kn.n[r] = static_cast<float>(X_IS.linear()(2, r));
    }
    if (k == kKnots / 2) {
      fp.pose_covariance = s->pose_covariance;
      fp.X_VE = s->X_IV().inverse() * s->X_IE();
      fp.p_IS_I = X_IS.translation();
      fp.p_IV_I = s->p_IV_I;
    }
  }
  for (int k = 0; k < kKnots; ++k) {
    Knot& a = fp.knots[static_cast<std::size_t>(k)];
    const Knot& b = fp.knots[static_cast<std::size_t>(k + 1)];
    for (int i = 0; i < 9; ++i) a.dR[i] = b.R[i] - a.R[i];
    for (int i = 0; i < 3; ++i) a.dp[i] = b.p[i] - a.p[i];
  }
  fp.knots[kKnots] =
      fp.knots[kKnots - 1];  // a point exactly at t_hi uses the last interval at f = 1
  return fp;
}

namespace {

// Elevation variance of a point (Kolu et al. 2015; first-order propagation, docs/mapping.md),
// with the frame's constants taken at the middle knot:
//   σ² = A + σ_r² (n·p)²/r² + σ_a² (r² − (n·p)²) + [ℓ_y, −ℓ_x] Σ_att [ℓ_y, −ℓ_x]ᵀ + cross terms
struct VarianceModel {
  float A, c_y, c_x, c_yy, c_xy, c_xx;  // pose and calibration terms
  float sr2, sa2;                       // [m²], [rad²] range and angle noise
  float var_max;                        // [m²] larger: the point is dropped

  [[gnu::always_inline]] float operator()(const PointI& q, float r2) const {
    const float np2 = q.np * q.np;
    return A + sr2 * np2 / r2 + sa2 * (r2 - np2) + c_y * q.ly + c_x * q.lx + c_yy * q.ly * q.ly +
           c_xy * q.lx * q.ly + c_xx * q.lx * q.lx;
  }
};

VarianceModel variance_model(const NoiseParams& nz,
                             const Knot& mid,
                             const Matrix6d& cov,
                             const Eigen::Isometry3d& X_VS) {
  const Eigen::Vector3d n_mid(static_cast<double>(mid.n[0]), static_cast<double>(mid.n[1]),
                             static_cast<double>(mid.n[2]));
  const Eigen::Vector3d g_V = X_VS.linear() * n_mid;  // R_IVᵀ e_z: I's vertical in V
  double calib_pos = 0.0;
  for (int i = 0; i < 3; ++i)
    calib_pos += g_V[i] * g_V[i] * nz.sigma_calib_pos[i] * nz.sigma_calib_pos[i];
  VarianceModel m;
  m.A = static_cast<float>(cov(2, 2) + calib_pos);
  m.c_y = static_cast<float>(2.0 * cov(2, 3));
  m.c_x = static_cast<float>(-2.0 * cov(2, 4));
  m.c_yy = static_cast<float>(cov(3, 3));
  m.c_xy = static_cast<float>(-2.0 * cov(3, 4));
  m.c_xx = static_cast<float>(cov(4, 4));
  m.sr2 = static_cast<float>(nz.sigma_range * nz.sigma_range);
  m.sa2 = static_cast<float>(nz.sigma_angle * nz.sigma_angle +
                             nz.sigma_calib_angle * nz.sigma_calib_angle);
  m.var_max = static_cast<float>(nz.variance_max);
  return m;
}

// Self filter: the machine's boxes in V (body, push arms, cab) and in e (blade and masts, which
// move with the lift), in float for the per-point test. At most 8 boxes of each.
struct SelfFilter {
  std::array<BoxF, 8> boxes_V{};
  std::array<BoxF, 8> boxes_E{};
  std::size_t nbV = 0;
  std::size_t nbE = 0;
  float RVS[9];  // R_VS: s → V
  float pVS[3];
  float REV[9];  // R_VE^T: V → e
  float pEV[3];  // −R_VEᵀ p_VE

  bool any() const { return nbV + nbE > 0; }

  // Whether p_s [m] lies inside one of the boxes.
  [[gnu::always_inline]] bool contains(float px, float py, float pz) const {
    const float vx = RVS[0] * px + RVS[1] * py + RVS[2] * pz + pVS[0];
    const float vy = RVS[3] * px + RVS[4] * py + RVS[5] * pz + pVS[1];
    const float vz = RVS[6] * px + RVS[7] * py + RVS[8] * pz + pVS[2];
    bool inside = false;
    for (std::size_t b = 0; b < nbV && !inside; ++b) inside = boxes_V[b].contains(vx, vy, vz);
    if (!inside && nbE > 0) {
      const float ex = REV[0] * vx + REV[1] * vy + REV[2] * vz + pEV[0];
      const float ey = REV[3] * vx + REV[4] * vy + REV[5] * vz + pEV[1];
      const float ez = REV[6] * vx + REV[7] * vy + REV[8] * vz + pEV[2];
      for (std::size_t b = 0; b < nbE && !inside; ++b) inside = boxes_E[b].contains(ex, ey, ez);
    }
    return inside;
  }
};

SelfFilter self_filter(const FilterParams& fp,
                       const Eigen::Isometry3d& X_VS,
                       const Eigen::Isometry3d& X_VE) {
  SelfFilter sf;
  sf.nbV = std::min<std::size_t>(fp.boxes_V.size(), sf.boxes_V.size());
  sf.nbE = std::min<std::size_t>(fp.boxes_E.size(), sf.boxes_E.size());
  for (std::size_t i = 0; i < sf.nbV; ++i) sf.boxes_V[i] = to_f(fp.boxes_V[i]);
  for (std::size_t i = 0; i < sf.nbE; ++i) sf.boxes_E[i] = to_f(fp.boxes_E[i]);
  const Eigen::Isometry3d X_EV = X_VE.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) {
      sf.RVS[3 * r + q] = static_cast<float>(X_VS.linear()(r, q));
      sf.REV[3 * r + q] = static_cast<float>(X_EV.linear()(r, q));
    }
    sf.pVS[r] = static_cast<float>(X_VS.translation()[r]);
    sf.pEV[r] = static_cast<float>(X_EV.translation()[r]);
  }
  return sf;
}

// Adjacent-point outlier test in scan order (paper §III.B): isolated in range from its
// neighbours. A neighbour without a return (NaN, or beyond the frame's ends) is left out of the
// test; a return with no neighbour at all is isolated by definition (dust against the sky).
struct OutlierTest {
  float jump;      // [m]
  float jump_rel;  // [1]

  [[gnu::always_inline]] bool isolated(const float* range, std::size_t i, std::size_t n) const {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float r = range[i];
    const float ra = i > 0 ? range[i - 1] : nan;
    const float rb = i + 1 < n ? range[i + 1] : nan;
    const bool has_a = ra == ra;
    const bool has_b = rb == rb;
    const float thr = std::max(jump, jump_rel * r);
    const float da = r - ra;
    const float db = r - rb;
    const bool nearer = (!has_a || da < -thr) && (!has_b || db < -thr);
    const bool farther = (!has_a || da > thr) && (!has_b || db > thr);
    return nearer || farther;
  }
};

// The obstacle layer's share of the points (ObstacleParams): above-ground points and every
// stride-th ground point within max_range go to the list.
struct ObstacleRouting {
  std::vector<ObstaclePoint>* out;  // null: nothing is collected
  float h_obst;                     // [m] above an observed cell: an obstacle, not terrain
  float r2_obst;                    // [m²] range² limit of collected points
  std::uint64_t stride;
  std::uint64_t ground_seen = 0;

  bool is_obstacle(const Cell& cell, float h) const {
    return cell.count != 0 && h - cell.z > h_obst;
  }
  void obstacle(const PointI& q, float r2) {
    if (out != nullptr && r2 <= r2_obst)
      out->push_back(ObstaclePoint{Eigen::Vector3f(q.x, q.y, q.h), true});
  }
  void ground(const PointI& q, float r2) {
    if (out != nullptr && r2 <= r2_obst && (ground_seen++ % stride) == 0) {
      out->push_back(ObstaclePoint{Eigen::Vector3f(q.x, q.y, q.h), false});
    }
  }
};

ObstacleRouting obstacle_routing(const ObstacleParams& op, std::vector<ObstaclePoint>* obstacles) {
  const bool collect = obstacles != nullptr && op.enabled;
  if (collect) obstacles->clear();
  return ObstacleRouting{collect ? obstacles : nullptr, static_cast<float>(op.height_above_ground),
                         static_cast<float>(op.max_range * op.max_range),
                         static_cast<std::uint64_t>(std::max(1.0, op.clear_stride))};
}

// The tile of the previous point, so that runs of points in one tile look it up once.
class TileCursor {
 public:
  [[gnu::always_inline]] Tile* at(ElevationMap& map, const TileKey& key) {
    if (!(key == key_)) {
      tile_ = map.tile_for_update(key);
      key_ = key;
    }
    return tile_;
  }

 private:
  TileKey key_{std::numeric_limits<std::int32_t>::min(), 0};
  Tile* tile_ = nullptr;
};

// The views a frame must have: y, z (and t, prefilter when given) as long as x.
bool well_formed(const CloudView& cloud) {
  const std::size_t n = cloud.size();
  if (n == 0 || cloud.y.size() != n || cloud.z.size() != n ||
      (!cloud.t.empty() && cloud.t.size() != n)) {
    return false;
  }
  return cloud.prefilter.empty() || cloud.prefilter.size() == n;
}

// Range of every point [m], NaN where the point is not finite (the outlier test needs both
// neighbours' ranges before the point's turn).
void compute_ranges(const CloudView& cloud, std::vector<float>& range) {
  const std::size_t n = cloud.size();
  range.resize(n);
  const float* X = cloud.x.data();
  const float* Y = cloud.y.data();
  const float* Z = cloud.z.data();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const float r2 = X[i] * X[i] + Y[i] * Y[i] + Z[i] * Z[i];
    range[i] = std::isfinite(r2) ? std::sqrt(r2) : nan;
  }
}

}  // namespace

FrameSpan frame_span(const CloudView& cloud) {
  FrameSpan fs;
  if (cloud.t.empty()) return fs;
  float lo = std::numeric_limits<float>::infinity();
  float hi = -lo;
  for (float t : cloud.t) {
    if (std::isfinite(t)) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
  }
  if (lo <= hi) {
    fs.t_lo = lo;
    fs.t_hi = hi;
  }
  return fs;
}

FrameResult CloudIntegrator::integrate(const CloudView& cloud,
                                       const PoseHistory& history,
                                       ElevationMap& map,
                                       std::vector<ObstaclePoint>* obstacles) {
  FrameResult res;
  PointCounters& c = res.counters;
  const std::size_t n = cloud.size();
  c.in = n;
  if (!well_formed(cloud)) {
    c.not_finite = n;
    totals_ += c;
    return res;
  }
  const FrameSpan fs = frame_span(cloud);
  res.t_first = cloud.stamp + static_cast<double>(fs.t_lo);
  res.t_last = cloud.stamp + static_cast<double>(fs.t_hi);
  map.set_time_origin(cloud.stamp);

  const std::optional<FramePoses> poses = sample_poses(cloud.stamp, fs, history);
  if (!poses) {
    c.no_pose = n;
    totals_ += c;
    return res;
  }
  res.p_IS_I = poses->p_IS_I;
  res.p_IV_I = poses->p_IV_I;
  res.pose_ok = true;

  compute_ranges(cloud, range_);
  fuse_points(cloud, *poses, map, obstacles, c);
  totals_ += c;
  return res;
}

void CloudIntegrator::fuse_points(const CloudView& cloud,
                                  const FramePoses& poses,
                                  ElevationMap& map,
                                  std::vector<ObstaclePoint>* obstacles,
                                  PointCounters& c) {
  const std::size_t n = cloud.size();
  const FilterParams& fp = p_.filter;
  const auto r2_min = static_cast<float>(fp.range_min * fp.range_min);
  const auto r2_max = static_cast<float>(fp.range_max * fp.range_max);
  const Prefilter* PF = cloud.prefilter.empty() ? nullptr : cloud.prefilter.data();
  const SelfFilter self = self_filter(fp, X_VS_, poses.X_VE);
  const bool self_test = PF == nullptr && self.any();
  const OutlierTest outlier{static_cast<float>(fp.outlier_jump),
                            static_cast<float>(fp.outlier_jump_rel)};
  const VarianceModel variance =
      variance_model(p_.noise, poses.middle(), poses.pose_covariance, X_VS_);
  ObstacleRouting routing = obstacle_routing(p_.obstacle, obstacles);

  const float* X = cloud.x.data();
  const float* Y = cloud.y.data();
  const float* Z = cloud.z.data();
  const float* T = cloud.t.empty() ? nullptr : cloud.t.data();
  const float* range = range_.data();
  const float inv_res = static_cast<float>(map.inv_resolution());
  const float t_stamp = map.map_time(cloud.stamp);
  const ForgetParams& fg = map.forget();
  TileCursor tiles;

  for (std::size_t i = 0; i < n; ++i) {
    // Filters, in the order the counters report them.
    const float r = range[i];
    if (!(r == r) || (T != nullptr && !std::isfinite(T[i]))) {
      ++c.not_finite;
      continue;
    }
    const float r2 = r * r;
    if (PF != nullptr) {
      if (PF[i] != Prefilter::kKeep) {
        // The adapter's NaN test already agreed with ours above; a finite point it calls
        // not-finite cannot occur, count it as range to keep the sum.
        if (PF[i] == Prefilter::kSelf) {
          ++c.self;
        } else {
          ++c.range;
        }
        continue;
      }
    } else if (r2 < r2_min || r2 > r2_max) {
      ++c.range;
      continue;
    }
    if (self_test && self.contains(X[i], Y[i], Z[i])) {
      ++c.self;
      continue;
    }
    if (outlier.isolated(range, i, n)) {
      ++c.outlier;
      continue;
    }
    // Into I at the point's own time; its elevation variance.
    const float tp = T != nullptr ? T[i] : 0.0F;
    const PointI q = poses.to_world(tp, X[i], Y[i], Z[i]);
    const float var = variance(q, r2);
    if (!(var <= variance.var_max)) {
      ++c.variance;
      continue;
    }
    // Its cell: integer arithmetic, tile cached.
    const CellIndex ci{fast_floor(q.x * inv_res), fast_floor(q.y * inv_res)};
    Tile* tile = tiles.at(map, tile_of(ci));
    if (tile == nullptr) {
      ++c.no_tile;
      continue;
    }
    Cell& cell = tile->cells[static_cast<std::size_t>(offset_in_tile(ci))];
    if (routing.is_obstacle(cell, q.h)) {
      // Stands above the known terrain: a person, a machine. Not terrain.
      ++c.obstacle;
      routing.obstacle(q, r2);
      continue;
    }
    routing.ground(q, r2);
    // Forgetfulness + Kalman fusion behind the gate.
    const float tm = t_stamp + tp;
    const bool fused = ElevationMap::fuse_gated(cell, q.h, var, tm, fg);
    ElevationMap::mark_dirty(*tile, tm);
    if (fused) {
      ++c.fused;
    } else {
      ++c.gated;
    }
  }
}

}  // namespace dozer::mapping
