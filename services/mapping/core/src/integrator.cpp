#include "dozer/mapping/integrator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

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
  return {{static_cast<float>(b.min.x()), static_cast<float>(b.min.y()), static_cast<float>(b.min.z())},
          {static_cast<float>(b.max.x()), static_cast<float>(b.max.y()), static_cast<float>(b.max.z())}};
}

// One knot of the per-frame pose table: X_IS, and the slope to the next knot.
struct Knot {
  float R[9];   // R_IS row-major
  float dR[9];  // R_IS(next) − R_IS
  float p[3];   // p_IS_I
  float dp[3];
  float v[3];   // p_IV_I (lever arm origin for the attitude covariance)
  float n[3];   // R_IS^T e_z: I's vertical expressed in s
};

int fast_floor(float v) {
  const int i = static_cast<int>(v);
  return i - static_cast<int>(v < static_cast<float>(i));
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

FrameResult CloudIntegrator::integrate(const CloudView& cloud, const PoseHistory& history,
                                       ElevationMap& map, std::vector<ObstaclePoint>* obstacles) {
  FrameResult res;
  PointCounters& c = res.counters;
  const std::size_t n = cloud.size();
  c.in = n;
  if (n == 0 || cloud.y.size() != n || cloud.z.size() != n || (!cloud.t.empty() && cloud.t.size() != n)) {
    c.not_finite = n;
    totals_ += c;
    return res;
  }
  const bool timed = !cloud.t.empty();
  const FrameSpan fs = frame_span(cloud);
  const float t_lo = fs.t_lo;
  const float t_hi = fs.t_hi;
  const bool prefiltered = !cloud.prefilter.empty();
  if (prefiltered && cloud.prefilter.size() != n) {
    c.not_finite = n;
    totals_ += c;
    return res;
  }
  res.t_first = cloud.stamp + static_cast<double>(t_lo);
  res.t_last = cloud.stamp + static_cast<double>(t_hi);
  map.set_time_origin(cloud.stamp);

  // Pose knots across [t_lo, t_hi].
  std::array<Knot, kKnots + 1> knots{};
  const float span = t_hi - t_lo;
  const float inv_dt = span > 0.0F ? static_cast<float>(kKnots) / span : 0.0F;
  Matrix6d cov = Matrix6d::Zero();
  Eigen::Isometry3d X_VE = Eigen::Isometry3d::Identity();
  for (int k = 0; k <= kKnots; ++k) {
    const double tk = cloud.stamp + static_cast<double>(t_lo) +
                      static_cast<double>(span) * k / kKnots;
    const auto s = history.at(tk);
    if (!s) {
      c.no_pose = n;
      totals_ += c;
      return res;
    }
    const Eigen::Isometry3d X_IS = s->X_IV() * X_VS_;
    Knot& kn = knots[static_cast<std::size_t>(k)];
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) kn.R[3 * r + q] = static_cast<float>(X_IS.linear()(r, q));
      kn.p[r] = static_cast<float>(X_IS.translation()[r]);
      kn.v[r] = static_cast<float>(s->p_IV_I[r]);
      kn.n[r] = static_cast<float>(X_IS.linear()(2, r));
    }
    if (k == kKnots / 2) {
      cov = s->pose_covariance;
      X_VE = s->X_IV().inverse() * s->X_IE();
      res.p_IS_I = X_IS.translation();
      res.p_IV_I = s->p_IV_I;
    }
  }
  for (int k = 0; k < kKnots; ++k) {
    Knot& a = knots[static_cast<std::size_t>(k)];
    const Knot& b = knots[static_cast<std::size_t>(k + 1)];
    for (int i = 0; i < 9; ++i) a.dR[i] = b.R[i] - a.R[i];
    for (int i = 0; i < 3; ++i) a.dp[i] = b.p[i] - a.p[i];
  }
  knots[kKnots] = knots[kKnots - 1];  // a point exactly at t_hi uses the last interval at f = 1
  res.pose_ok = true;

  // Per-frame constants of the variance model (docs/mapping.md):
  //   σ² = A + σ_r² (n·p)²/r² + σ_a² (r² − (n·p)²) + [ℓ_y, −ℓ_x] Σ_att [ℓ_y, −ℓ_x]ᵀ + cross terms
  const NoiseParams& nz = p_.noise;
  const Knot& mid = knots[kKnots / 2];
  const Eigen::Vector3d n_mid(mid.n[0], mid.n[1], mid.n[2]);
  const Eigen::Vector3d g_V = X_VS_.linear() * n_mid;  // R_IVᵀ e_z: I's vertical in V
  double calib_pos = 0.0;
  for (int i = 0; i < 3; ++i) calib_pos += g_V[i] * g_V[i] * nz.sigma_calib_pos[i] * nz.sigma_calib_pos[i];
  const auto A = static_cast<float>(cov(2, 2) + calib_pos);
  const auto c_y = static_cast<float>(2.0 * cov(2, 3));
  const auto c_x = static_cast<float>(-2.0 * cov(2, 4));
  const auto c_yy = static_cast<float>(cov(3, 3));
  const auto c_xy = static_cast<float>(-2.0 * cov(3, 4));
  const auto c_xx = static_cast<float>(cov(4, 4));
  const auto sr2 = static_cast<float>(nz.sigma_range * nz.sigma_range);
  const auto sa2 = static_cast<float>(nz.sigma_angle * nz.sigma_angle + nz.sigma_calib_angle * nz.sigma_calib_angle);
  const auto var_max = static_cast<float>(nz.variance_max);

  // Filters.
  const FilterParams& fp = p_.filter;
  const auto r2_min = static_cast<float>(fp.range_min * fp.range_min);
  const auto r2_max = static_cast<float>(fp.range_max * fp.range_max);
  const auto jump = static_cast<float>(fp.outlier_jump);
  const auto jump_rel = static_cast<float>(fp.outlier_jump_rel);
  std::array<BoxF, 8> boxes_V{};
  std::array<BoxF, 8> boxes_E{};
  const std::size_t nbV = std::min<std::size_t>(fp.boxes_V.size(), boxes_V.size());
  const std::size_t nbE = std::min<std::size_t>(fp.boxes_E.size(), boxes_E.size());
  for (std::size_t i = 0; i < nbV; ++i) boxes_V[i] = to_f(fp.boxes_V[i]);
  for (std::size_t i = 0; i < nbE; ++i) boxes_E[i] = to_f(fp.boxes_E[i]);
  float RVS[9];
  float pVS[3];
  float REV[9];  // R_VE^T: V → e
  float pEV[3];  // −R_VEᵀ p_VE
  {
    const Eigen::Isometry3d X_EV = X_VE.inverse();
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) {
        RVS[3 * r + q] = static_cast<float>(X_VS_.linear()(r, q));
        REV[3 * r + q] = static_cast<float>(X_EV.linear()(r, q));
      }
      pVS[r] = static_cast<float>(X_VS_.translation()[r]);
      pEV[r] = static_cast<float>(X_EV.translation()[r]);
    }
  }
  const bool self_filter = !prefiltered && nbV + nbE > 0;
  const Prefilter* PF = prefiltered ? cloud.prefilter.data() : nullptr;

  const ObstacleParams& op = p_.obstacle;
  const bool collect = obstacles != nullptr && op.enabled;
  const auto h_obst = static_cast<float>(op.height_above_ground);
  const auto r2_obst = static_cast<float>(op.max_range * op.max_range);
  const auto stride = static_cast<std::uint64_t>(std::max(1.0, op.clear_stride));
  std::uint64_t ground_seen = 0;
  if (collect) obstacles->clear();

  // Pass 1: ranges (the outlier test needs both neighbours).
  range_.resize(n);
  const float* X = cloud.x.data();
  const float* Y = cloud.y.data();
  const float* Z = cloud.z.data();
  const float* T = timed ? cloud.t.data() : nullptr;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const float r2 = X[i] * X[i] + Y[i] * Y[i] + Z[i] * Z[i];
    range_[i] = std::isfinite(r2) ? std::sqrt(r2) : nan;
  }

  const float inv_res = static_cast<float>(map.inv_resolution());
  const float t_stamp = map.map_time(cloud.stamp);
  const ForgetParams& fg = map.forget();
  TileKey cur_key{std::numeric_limits<std::int32_t>::min(), 0};
  Tile* cur = nullptr;

  // Pass 2: the per-point pipeline.
  for (std::size_t i = 0; i < n; ++i) {
    const float r = range_[i];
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
    const float px = X[i];
    const float py = Y[i];
    const float pz = Z[i];
    if (self_filter) {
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
      if (inside) {
        ++c.self;
        continue;
      }
    }
    // Adjacent-point outlier test (scan order): isolated in range from its neighbours. A
    // neighbour without a return (NaN, or beyond the frame's ends) is left out of the test; a
    // return with no neighbour at all is isolated by definition (dust against the sky).
    {
      const float ra = i > 0 ? range_[i - 1] : nan;
      const float rb = i + 1 < n ? range_[i + 1] : nan;
      const bool has_a = ra == ra;
      const bool has_b = rb == rb;
      const float thr = std::max(jump, jump_rel * r);
      const float da = r - ra;
      const float db = r - rb;
      const bool nearer = (!has_a || da < -thr) && (!has_b || db < -thr);
      const bool farther = (!has_a || da > thr) && (!has_b || db > thr);
      if (nearer || farther) {
        ++c.outlier;
        continue;
      }
    }
    // Pose at the point's time: knot j, fraction f.
    const float tp = T != nullptr ? T[i] : 0.0F;
    float u = (tp - t_lo) * inv_dt;
    u = u < 0.0F ? 0.0F : (u > static_cast<float>(kKnots) ? static_cast<float>(kKnots) : u);
    int j = static_cast<int>(u);
    if (j >= kKnots) j = kKnots - 1;
    const float f = u - static_cast<float>(j);
    const Knot& K = knots[static_cast<std::size_t>(j)];
    const float R0 = K.R[0] + f * K.dR[0], R1 = K.R[1] + f * K.dR[1], R2 = K.R[2] + f * K.dR[2];
    const float R3 = K.R[3] + f * K.dR[3], R4 = K.R[4] + f * K.dR[4], R5 = K.R[5] + f * K.dR[5];
    const float R6 = K.R[6] + f * K.dR[6], R7 = K.R[7] + f * K.dR[7], R8 = K.R[8] + f * K.dR[8];
    const float ix = R0 * px + R1 * py + R2 * pz + K.p[0] + f * K.dp[0];
    const float iy = R3 * px + R4 * py + R5 * pz + K.p[1] + f * K.dp[1];
    const float h = R6 * px + R7 * py + R8 * pz + K.p[2] + f * K.dp[2];
    // Elevation variance (Kolu et al. 2015; first-order propagation, docs/mapping.md).
    const float np = R6 * px + R7 * py + R8 * pz;  // (R_IS p_s)·e_z = n·p_s
    const float np2 = np * np;
    const float lx = ix - K.v[0];
    const float ly = iy - K.v[1];
    const float var = A + sr2 * np2 / r2 + sa2 * (r2 - np2) + c_y * ly + c_x * lx + c_yy * ly * ly +
                      c_xy * lx * ly + c_xx * lx * lx;
    if (!(var <= var_max)) {
      ++c.variance;
      continue;
    }
    // Cell lookup: integer arithmetic, tile cached.
    const CellIndex ci{fast_floor(ix * inv_res), fast_floor(iy * inv_res)};
    const TileKey key = tile_of(ci);
    if (!(key == cur_key)) {
      cur = map.tile_for_update(key);
      cur_key = key;
    }
    if (cur == nullptr) {
      ++c.no_tile;
      continue;
    }
    Cell& cell = cur->cells[static_cast<std::size_t>(offset_in_tile(ci))];
    if (cell.count != 0 && h - cell.z > h_obst) {
      // Stands above the known terrain: a person, a machine. Not terrain.
      ++c.obstacle;
      if (collect && r2 <= r2_obst) obstacles->push_back(ObstaclePoint{Eigen::Vector3f(ix, iy, h), true});
      continue;
    }
    if (collect && r2 <= r2_obst && (ground_seen++ % stride) == 0) {
      obstacles->push_back(ObstaclePoint{Eigen::Vector3f(ix, iy, h), false});
    }
    const float tm = t_stamp + tp;
    if (!ElevationMap::fuse_gated(cell, h, var, tm, fg)) {
      ++c.gated;
      ElevationMap::mark_dirty(*cur, tm);
      continue;
    }
    ElevationMap::mark_dirty(*cur, tm);
    ++c.fused;
  }
  totals_ += c;
  return res;
}

}  // namespace dozer::mapping
