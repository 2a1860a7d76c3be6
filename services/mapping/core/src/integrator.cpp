#include "dozer/mapping/integrator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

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

// X_IS at one point time: R_IS and p_IS = p + fdp blended between two knots (FramePoses::blend).
struct BlendedPose {
  float R[9] = {};
  float p[3] = {};    // the earlier knot's p_IS_I
  float fdp[3] = {};  // f · (its step to the next knot), added after p as the blend always did
  float v[2] = {};    // p_IV_I (x, y) of the earlier knot
  float tp = std::numeric_limits<float>::quiet_NaN();  // [s] the time blended for (NaN: none)

  // p_I = X_IS(t)·p_s.
  [[gnu::always_inline]] PointI to_world(float px, float py, float pz) const {
    PointI q;
    q.x = R[0] * px + R[1] * py + R[2] * pz + p[0] + fdp[0];
    q.y = R[3] * px + R[4] * py + R[5] * pz + p[1] + fdp[1];
    q.h = R[6] * px + R[7] * py + R[8] * pz + p[2] + fdp[2];
    q.np = R[6] * px + R[7] * py + R[8] * pz;  // (R_IS p_s)·e_z = n·p_s
    q.lx = q.x - v[0];
    q.ly = q.y - v[1];
    return q;
  }
};

// The frame's poses: X_IS sampled at kKnots + 1 instants across the points' time span, each
// point's pose blended linearly between the two knots around its time (integrator.hpp), and
// the vehicle's state at the frame middle.
struct CloudIntegrator::FramePoses {
  std::array<Knot, kKnots + 1> knots{};
  float t_lo = 0.0F;    // [s] offset of the first knot from the stamp
  float inv_dt = 0.0F;  // [1/s] knots per second of point time (0 for a frame without a span)
  // [s] the point times a pose is given for: the span and one span more on each side (the
  // first or last knot interval extrapolated); a point outside has no usable time (PointFilter).
  float t_ok_lo = 0.0F;
  float t_ok_hi = 0.0F;
  Matrix6d pose_covariance = Matrix6d::Zero();  // at the middle knot
  Eigen::Isometry3d X_VE = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_IE = Eigen::Isometry3d::Identity();  // the blade edge at the frame middle
  Eigen::Vector3d p_IS_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();

  const Knot& middle() const { return knots[kKnots / 2]; }

  // X_IS at point time offset tp [s], blended between the two knots around it, or beyond the
  // span (a frame whose ends are not its earliest and latest points) the first or last interval
  // extrapolated, by at most one span (t_ok_lo .. t_ok_hi; the clamp only guards callers that
  // did not filter). Kept apart from its use (BlendedPose::to_world), so the points of one
  // firing time — a spinning lidar's column, 128 points — blend it once; the arithmetic per
  // point is the same either way.
  [[gnu::always_inline]] void blend(float tp, BlendedPose& b) const {
    constexpr auto kK = static_cast<float>(kKnots);
    float u = (tp - t_lo) * inv_dt;
    u = u < -kK ? -kK : (u > 2.0F * kK ? 2.0F * kK : u);
    int j = u < 0.0F ? 0 : static_cast<int>(u);
    if (j >= kKnots) j = kKnots - 1;
    const float f = u - static_cast<float>(j);
    const Knot& K = knots[static_cast<std::size_t>(j)];
    for (int i = 0; i < 9; ++i) b.R[i] = K.R[i] + f * K.dR[i];
    for (int i = 0; i < 3; ++i) {
      b.p[i] = K.p[i];
      b.fdp[i] = f * K.dp[i];
    }
    b.v[0] = K.v[0];
    b.v[1] = K.v[1];
    b.tp = tp;
  }
};

std::optional<CloudIntegrator::FramePoses> CloudIntegrator::sample_poses(
    double stamp, const FrameSpan& fs, const PoseHistory& history) const {
  FramePoses fp;
  const float span = fs.t_hi - fs.t_lo;
  fp.t_lo = fs.t_lo;
  fp.inv_dt = span > 0.0F ? static_cast<float>(kKnots) / span : 0.0F;
  // A span too short for float (a denormal: kKnots / span overflows) is no span: every point
  // then takes the first knot, instead of a point at t_lo blending at 0 · ∞ = NaN (found by
  // fuzz_mapping_intake under UBSan once the registration blended poses before the fusion).
  if (!std::isfinite(fp.inv_dt)) fp.inv_dt = 0.0F;
  fp.t_ok_lo = fs.ok_lo();
  fp.t_ok_hi = fs.ok_hi();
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
      fp.X_IE = s->X_IE();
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

  BoxF bound{};  // in V: holds every box of both lists (boxes_E through X_VE), grown by a margin
  BoxF bound_s{};  // in s: holds `bound` (its corners through X_SV), grown by a margin

  bool any() const { return nbV + nbE > 0; }

  // contains(), first testing bound_s on p_s itself (the fast loop): a point outside bound_s
  // is outside `bound` (and so in no box) without the transform into V. The answer is
  // contains()'s: bound_s holds `bound` with 1 cm to spare, far more than the float error of
  // the transform at the range gate's distances (< 1e-5 m at 100 m).
  [[gnu::always_inline]] bool contains_prefiltered(float px, float py, float pz) const {
    if (!bound_s.contains(px, py, pz)) return false;
    return contains(px, py, pz);
  }

  // Whether p_s [m] lies inside one of the boxes.
  [[gnu::always_inline]] bool contains(float px, float py, float pz) const {
    const float vx = RVS[0] * px + RVS[1] * py + RVS[2] * pz + pVS[0];
    const float vy = RVS[3] * px + RVS[4] * py + RVS[5] * pz + pVS[1];
    const float vz = RVS[6] * px + RVS[7] * py + RVS[8] * pz + pVS[2];
    // Most points lie far from the machine: one test of the bound instead of every box.
    if (!bound.contains(vx, vy, vz)) return false;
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
  // The bound, in double and then grown by 1 cm (far more than the float rounding of the
  // per-box tests), so it never excludes a point that a box test would take.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (std::size_t i = 0; i < sf.nbV; ++i) {
    lo = lo.cwiseMin(fp.boxes_V[i].min);
    hi = hi.cwiseMax(fp.boxes_V[i].max);
  }
  for (std::size_t i = 0; i < sf.nbE; ++i) {
    const Box& b = fp.boxes_E[i];
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? b.max.x() : b.min.x(), (c & 2) ? b.max.y() : b.min.y(),
                                   (c & 4) ? b.max.z() : b.min.z());
      const Eigen::Vector3d q = X_VE * corner;
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  constexpr double kMargin = 0.01;  // [m]
  for (int k = 0; k < 3; ++k) {
    sf.bound.lo[k] = static_cast<float>(lo[k] - kMargin);
    sf.bound.hi[k] = static_cast<float>(hi[k] + kMargin);
  }
  // The same bound seen from s: the corners of the grown V bound through X_SV, grown again.
  const Eigen::Isometry3d X_SV = X_VS.inverse();
  Eigen::Vector3d lo_s = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi_s = -lo_s;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? hi.x() + kMargin : lo.x() - kMargin,
                                 (c & 2) ? hi.y() + kMargin : lo.y() - kMargin,
                                 (c & 4) ? hi.z() + kMargin : lo.z() - kMargin);
    const Eigen::Vector3d q = X_SV * corner;
    lo_s = lo_s.cwiseMin(q);
    hi_s = hi_s.cwiseMax(q);
  }
  for (int k = 0; k < 3; ++k) {
    sf.bound_s.lo[k] = static_cast<float>(lo_s[k] - kMargin);
    sf.bound_s.hi[k] = static_cast<float>(hi_s[k] + kMargin);
  }
  return sf;
}

// The filters a point meets before its pose, in the order the counters report them
// (docs/mapping.md "Per-point pipeline"): no return, or a time the frame's poses do not cover;
// the adapter's prefilter or, when there is none, the range gate; the self filter. One verdict for the reference loop, the fast
// loop's one-point steps and the registration, so that they cannot drift apart (the fast loop's
// 4-wide path repeats it lane-wise and is held to it by IntegratorParity).
enum class Verdict : std::uint8_t { kNotFinite, kRange, kSelf, kPass };

struct PointFilter {
  float r2_min;           // [m²] range gate
  float r2_max;           // [m²]
  float t_lo;             // [s] point times the frame's poses cover (FramePoses::t_ok_lo/hi);
  float t_hi;             //     NaN and ±∞ are outside
  const Prefilter* PF;    // the adapter's verdicts, one per point, or null
  SelfFilter self;        // the machine's boxes (not used when the adapter prefiltered)
  bool self_test;         // PF == null and there are boxes

  // Point i's verdict before the self filter: r2 [m²] its squared range (NaN: no return), tp
  // [s] its time offset (outside t_lo .. t_hi: no usable time, counted as not finite).
  [[gnu::always_inline]] Verdict gate(std::size_t i, float r2, float tp) const {
    if (!(r2 == r2) || !(tp >= t_lo && tp <= t_hi)) return Verdict::kNotFinite;
    if (PF != nullptr) {
      if (PF[i] == Prefilter::kKeep) return Verdict::kPass;
      // The adapter's NaN test already agreed with ours; a finite point it calls not-finite
      // cannot occur, so anything but self counts as range (the counters still sum up).
      return PF[i] == Prefilter::kSelf ? Verdict::kSelf : Verdict::kRange;
    }
    if (r2 < r2_min || r2 > r2_max) return Verdict::kRange;
    return Verdict::kPass;
  }

  // Point i's full verdict; x, y, z [m] the point in the sensor frame s.
  [[gnu::always_inline]] Verdict operator()(std::size_t i, float r2, float tp, float x, float y, float z) const {
    const Verdict v = gate(i, r2, tp);
    if (v == Verdict::kPass && self_test && self.contains(x, y, z)) return Verdict::kSelf;
    return v;
  }
};

// Counts a point the filters took (v: not kPass) in its counter.
[[gnu::always_inline]] inline void count(PointCounters& c, Verdict v) {
  switch (v) {
    case Verdict::kNotFinite: ++c.not_finite; break;
    case Verdict::kRange: ++c.range; break;
    case Verdict::kSelf: ++c.self; break;
    case Verdict::kPass: break;
  }
}

PointFilter point_filter(const FilterParams& fp, const CloudView& cloud, const Eigen::Isometry3d& X_VS,
                         const Eigen::Isometry3d& X_VE, float t_lo, float t_hi) {
  PointFilter f{static_cast<float>(fp.range_min * fp.range_min), static_cast<float>(fp.range_max * fp.range_max),
                t_lo, t_hi, cloud.prefilter.empty() ? nullptr : cloud.prefilter.data(), self_filter(fp, X_VS, X_VE),
                false};
  f.self_test = f.PF == nullptr && f.self.any();
  return f;
}

// Adjacent-point outlier test in scan order (paper §III.B): isolated in range from its
// neighbours. A neighbour without a return (NaN, or beyond the frame's ends) or one the self
// filter took (the blade, the masts: the machine cannot vouch for a return beside it) is left
// out of the test; a return with no neighbour at all is isolated by definition (dust against
// the sky, dust beside the blade's end). ra, rb: the neighbours' ranges [m], NaN when left out.
struct OutlierTest {
  float jump;      // [m]
  float jump_rel;  // [1]

  [[gnu::always_inline]] bool isolated(float r, float ra, float rb) const {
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

// The obstacle layer's share of the points (ObstacleParams): above-ground points and, of the
// ground points within max_range, every stride-th, or (clear_cell > 0) the first of each
// clear_cell column this frame, go to the list.
struct ObstacleRouting {
  std::vector<ObstaclePoint>* out;  // null: nothing is collected
  float h_obst;                     // [m] above an observed cell: an obstacle, not terrain
  float r2_obst;                    // [m²] range² limit of collected points
  std::uint64_t stride;
  float inv_clear_cell;             // [1/m] 0: the stride
  std::vector<std::uint64_t>* columns;  // clear_cell: the columns of this frame (hash set, tagged)
  std::uint64_t tag;                // this frame's tag in `columns` (top 16 bits)
  std::uint64_t ground_seen = 0;

  bool is_obstacle(const Cell& cell, float h) const {
    return cell.count != 0 && h - cell.z > h_obst;
  }
  void obstacle(const PointI& q, float r2) {
    if (out != nullptr && r2 <= r2_obst)
      out->push_back(ObstaclePoint{Eigen::Vector3f(q.x, q.y, q.h), true});
  }
  void ground(const PointI& q, float r2) {
    if (out == nullptr || r2 > r2_obst) return;
    if (inv_clear_cell > 0.0F ? first_in_column(q) : (ground_seen++ % stride) == 0) {
      out->push_back(ObstaclePoint{Eigen::Vector3f(q.x, q.y, q.h), false});
    }
  }
  // Open addressing over 2^k slots holding (tag << 48 | column code); a slot of another frame
  // counts as empty. At most ~1/4 full (sized in obstacle_routing).
  bool first_in_column(const PointI& q) {
    const auto cx = static_cast<std::uint64_t>(static_cast<std::uint32_t>(fast_floor(q.x * inv_clear_cell)) & 0xFFFFFFU);
    const auto cy = static_cast<std::uint64_t>(static_cast<std::uint32_t>(fast_floor(q.y * inv_clear_cell)) & 0xFFFFFFU);
    const std::uint64_t code = (cy << 24) | cx;
    const std::uint64_t entry = (tag << 48) | code;
    std::vector<std::uint64_t>& slots = *columns;
    const std::size_t mask = slots.size() - 1;
    for (std::size_t i = static_cast<std::size_t>((code * 0x9E3779B97F4A7C15ULL) >> 40) & mask;; i = (i + 1) & mask) {
      if (slots[i] == entry) return false;
      if ((slots[i] >> 48) != tag) {
        slots[i] = entry;
        return true;
      }
    }
  }
};

ObstacleRouting obstacle_routing(const ObstacleParams& op, std::vector<ObstaclePoint>* obstacles,
                                 std::vector<std::uint64_t>& columns, std::uint64_t& frame_tag) {
  const bool collect = obstacles != nullptr && op.enabled;
  if (collect) obstacles->clear();
  ObstacleRouting r{collect ? obstacles : nullptr, static_cast<float>(op.height_above_ground),
                    static_cast<float>(op.max_range * op.max_range),
                    static_cast<std::uint64_t>(std::max(1.0, op.clear_stride)), 0.0F, &columns, 0};
  if (collect && op.clear_cell > 0.0) {
    // Columns within max_range: at most π·(max_range/clear_cell)²; 4× that many slots.
    const double side = op.max_range / op.clear_cell;
    std::size_t want = 1024;
    while (static_cast<double>(want) < 4.0 * 3.15 * side * side && want < (std::size_t{1} << 24)) want *= 2;
    if (columns.size() < want) columns.assign(want, 0);  // grows once (tag 0 is no frame's)
    if (++frame_tag > 0xFFFF) {  // tags 1..0xFFFF; at the wrap the slots are cleared
      frame_tag = 1;
      std::fill(columns.begin(), columns.end(), 0);
    }
    r.inv_clear_cell = static_cast<float>(1.0 / op.clear_cell);
    r.tag = frame_tag;
  }
  return r;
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
  const TileKey& key() const { return key_; }
  Tile* tile() const { return tile_; }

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

// The ranges of the frame's points (Loop::kReference; NaN: no return), one per point.
void fill_ranges(const CloudView& cloud, std::vector<float>& range) {
  const std::size_t n = cloud.size();
  range.resize(n);
  const FieldView& X = cloud.x;
  const FieldView& Y = cloud.y;
  const FieldView& Z = cloud.z;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const float x = X[i], y = Y[i], z = Z[i];
    const float r2 = x * x + y * y + z * z;
    range[i] = std::isfinite(r2) ? std::sqrt(r2) : nan;
  }
}


// Four floats as one SIMD register (GCC/Clang vector extensions: SSE on x86-64, NEON on arm64),
// element-wise IEEE arithmetic; comparisons give lanes of 0 or −1.
using V4 = float __attribute__((vector_size(16)));
using V4i = std::int32_t __attribute__((vector_size(16)));
[[gnu::always_inline]] inline V4 load4(const float* p) {
  V4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// Masks (lanes of 0 or −1): whether no lane or every lane is set, in one instruction or two
// (SSE's movemask, NEON's across-lane max/min) instead of four lane extractions.
[[gnu::always_inline]] inline bool none4(const V4i& m) {
#if defined(__SSE2__)
  return _mm_movemask_ps(reinterpret_cast<__m128>(m)) == 0;
#elif defined(__aarch64__)
  return vmaxvq_u32(vreinterpretq_u32_s32(m)) == 0;
#else
  return (m[0] | m[1] | m[2] | m[3]) == 0;
#endif
}
[[gnu::always_inline]] inline bool all4(const V4i& m) {
#if defined(__SSE2__)
  return _mm_movemask_ps(reinterpret_cast<__m128>(m)) == 0xF;
#elif defined(__aarch64__)
  return vminvq_u32(vreinterpretq_u32_s32(m)) != 0;
#else
  return (m[0] & m[1] & m[2] & m[3]) != 0;
#endif
}
[[gnu::always_inline]] inline bool all_nan(const V4& v) { return none4(v == v); }
[[gnu::always_inline]] inline bool all_equal(const V4& v, float s) { return all4(v == s); }

// x, y, z of points i .. i + 3 as three vectors, read in one of three ways with the same values:
// a PointCloud2's usual layout (x, y, z adjacent in points of 16 bytes or more: four 16-byte
// loads, one per point, and a 4 × 4 transpose), SoA (four floats apart: one load per field),
// or any other stride (a load per point and field).
struct Xyz4 {
  V4 x, y, z;
};
enum class Layout { kStrided, kPacked, kSoA };
Layout layout_of(const CloudView& c) {
  const std::size_t s = c.x.stride();
  if (c.y.stride() != s || c.z.stride() != s) return Layout::kStrided;
  if (s == sizeof(float)) return Layout::kSoA;
  if (s >= 4 * sizeof(float) && c.y.data() == c.x.data() + 4 && c.z.data() == c.x.data() + 8) {
    return Layout::kPacked;
  }
  return Layout::kStrided;
}
[[gnu::always_inline]] inline Xyz4 load_xyz4(const CloudView& c, Layout layout, std::size_t i) {
  if (layout == Layout::kPacked) {
    const std::size_t s = c.x.stride();
    const unsigned char* p = c.x.data() + i * s;
    const V4 a = load4(reinterpret_cast<const float*>(p));  // x0 y0 z0 (next field)
    const V4 b = load4(reinterpret_cast<const float*>(p + s));
    const V4 d = load4(reinterpret_cast<const float*>(p + 2 * s));
    const V4 e = load4(reinterpret_cast<const float*>(p + 3 * s));
    const V4 ab_lo = __builtin_shufflevector(a, b, 0, 4, 1, 5);  // x0 x1 y0 y1
    const V4 de_lo = __builtin_shufflevector(d, e, 0, 4, 1, 5);  // x2 x3 y2 y3
    const V4 ab_hi = __builtin_shufflevector(a, b, 2, 6, 3, 7);  // z0 z1 . .
    const V4 de_hi = __builtin_shufflevector(d, e, 2, 6, 3, 7);  // z2 z3 . .
    return {__builtin_shufflevector(ab_lo, de_lo, 0, 1, 4, 5), __builtin_shufflevector(ab_lo, de_lo, 2, 3, 6, 7),
            __builtin_shufflevector(ab_hi, de_hi, 0, 1, 4, 5)};
  }
  if (layout == Layout::kSoA) {
    return {load4(reinterpret_cast<const float*>(c.x.data()) + i), load4(reinterpret_cast<const float*>(c.y.data()) + i),
            load4(reinterpret_cast<const float*>(c.z.data()) + i)};
  }
  const FieldView& X = c.x;
  const FieldView& Y = c.y;
  const FieldView& Z = c.z;
  return {V4{X[i], X[i + 1], X[i + 2], X[i + 3]}, V4{Y[i], Y[i + 1], Y[i + 2], Y[i + 3]},
          V4{Z[i], Z[i + 1], Z[i + 2], Z[i + 3]}};
}


// ElevationMap::fuse_gated and mark_dirty with the same arithmetic, their data-dependent
// branches (the gate's h > z, the forgetting's t > t_c, the tile's newest time) as selects: a
// point's height against its cell's is a coin toss, a branch on it mispredicts every other time.
[[gnu::always_inline]] inline float select(bool c, float a, float b) {
  std::uint32_t ua, ub;
  std::memcpy(&ua, &a, sizeof ua);
  std::memcpy(&ub, &b, sizeof ub);
  const std::uint32_t m = 0U - static_cast<std::uint32_t>(c);
  const std::uint32_t u = (ua & m) | (ub & ~m);
  float v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}
[[gnu::always_inline]] inline bool fuse_gated_fast(Cell& cell, float h, float var, float t,
                                                   const ElevationMap::ForgetF& f) {
  const float z = cell.z;
  const float P = cell.variance;
  const std::uint32_t n = cell.count;
  const float d = h - z;
  const float g = f.gate_sigma;
  // All four terms evaluated (none has side effects), combined without short-circuit.
  const bool gated = f.gate & (n >= f.gate_min_count) & (h > z) & (d * d > g * g * (P + var));
  if (gated) [[unlikely]] {
    cell.variance += f.reject_inflation * d * d;
    return false;
  }
  if (n == 0) [[unlikely]] {
    cell.z = h;
    cell.variance = var;
  } else {
    const float tc = cell.t;
    const float dt = select(t > tc, t - tc, 0.0F);
    const float grown = P + f.rate * dt;
    const float bound = P > f.variance_cap ? P : f.variance_cap;
    const float prior = grown < bound ? grown : bound;
    const float k = prior / (prior + var);
    cell.z = z + k * (h - z);
    cell.variance = (1.0F - k) * prior;
  }
  cell.t = t;
  cell.count = n + 1;
  return true;
}
[[gnu::always_inline]] inline void mark_dirty_fast(Tile& tile, float time) {
  if (!tile.dirty) [[unlikely]] {
    tile.dirty = true;
    ++tile.revision;
  }
  tile.newest_t = select(time > tile.newest_t, time, tile.newest_t);
}


[[gnu::always_inline]] inline V4 sqrt4(const V4& v) {
#if defined(__SSE2__)
  return _mm_sqrt_ps(v);
#elif defined(__aarch64__)
  return vsqrtq_f32(v);
#else
  return V4{std::sqrt(v[0]), std::sqrt(v[1]), std::sqrt(v[2]), std::sqrt(v[3])};
#endif
}

// The fast loop's constants as vectors, each float in all four lanes, made once per frame (the
// pose: once per firing time). The loop's arithmetic takes them as memory operands instead of
// broadcasting a float into a register for every use; each lane holds the same float, so the
// results are those of the scalar operands.
[[gnu::always_inline]] inline V4 splat(float v) { return V4{v, v, v, v}; }
struct Box4 {
  V4 lo[3], hi[3];
};
Box4 splat(const BoxF& b) {
  Box4 o;
  for (int k = 0; k < 3; ++k) {
    o.lo[k] = splat(b.lo[k]);
    o.hi[k] = splat(b.hi[k]);
  }
  return o;
}
struct SelfFilter4 {
  V4 RVS[9], pVS[3], REV[9], pEV[3];
  Box4 bound, bound_s;
  std::array<Box4, 8> boxes_V, boxes_E;
  std::size_t nbV = 0, nbE = 0;
};
SelfFilter4 splat(const SelfFilter& s) {
  SelfFilter4 o;
  for (int k = 0; k < 9; ++k) {
    o.RVS[k] = splat(s.RVS[k]);
    o.REV[k] = splat(s.REV[k]);
  }
  for (int k = 0; k < 3; ++k) {
    o.pVS[k] = splat(s.pVS[k]);
    o.pEV[k] = splat(s.pEV[k]);
  }
  o.bound = splat(s.bound);
  o.bound_s = splat(s.bound_s);
  o.nbV = s.nbV;
  o.nbE = s.nbE;
  for (std::size_t b = 0; b < s.nbV; ++b) o.boxes_V[b] = splat(s.boxes_V[b]);
  for (std::size_t b = 0; b < s.nbE; ++b) o.boxes_E[b] = splat(s.boxes_E[b]);
  return o;
}
struct Pose4 {  // BlendedPose
  V4 R[9], p[3], fdp[3], v[2];
};
void splat(const BlendedPose& b, Pose4& o) {
  for (int k = 0; k < 9; ++k) o.R[k] = splat(b.R[k]);
  for (int k = 0; k < 3; ++k) {
    o.p[k] = splat(b.p[k]);
    o.fdp[k] = splat(b.fdp[k]);
  }
  o.v[0] = splat(b.v[0]);
  o.v[1] = splat(b.v[1]);
}
struct Variance4 {  // VarianceModel
  V4 A, c_y, c_x, c_yy, c_xy, c_xx, sr2, sa2, var_max;
};
Variance4 splat(const VarianceModel& m) {
  return {splat(m.A),    splat(m.c_y), splat(m.c_x), splat(m.c_yy),   splat(m.c_xy),
          splat(m.c_xx), splat(m.sr2), splat(m.sa2), splat(m.var_max)};
}

// SelfFilter::contains on four points at once (the fast loop's window pass): the same float
// operations per lane, the boxes' tests combined without short-circuit (they have no side
// effects), so each lane's answer is contains()'s. Lanes of 0 or −1.
[[gnu::always_inline]] inline V4i box_contains4(const Box4& b, const V4& x, const V4& y, const V4& z) {
  return (x >= b.lo[0]) & (x <= b.hi[0]) & (y >= b.lo[1]) & (y <= b.hi[1]) & (z >= b.lo[2]) & (z <= b.hi[2]);
}
[[gnu::always_inline]] inline V4i self_contains4(const SelfFilter4& s, const V4& px, const V4& py, const V4& pz) {
  const V4* R = s.RVS;
  const V4 vx = R[0] * px + R[1] * py + R[2] * pz + s.pVS[0];
  const V4 vy = R[3] * px + R[4] * py + R[5] * pz + s.pVS[1];
  const V4 vz = R[6] * px + R[7] * py + R[8] * pz + s.pVS[2];
  const V4i in_bound = box_contains4(s.bound, vx, vy, vz);
  if (none4(in_bound)) return in_bound;
  V4i inside = in_bound & 0;
  for (std::size_t b = 0; b < s.nbV; ++b) inside |= box_contains4(s.boxes_V[b], vx, vy, vz);
  if (s.nbE > 0) {
    const V4* Q = s.REV;
    const V4 ex = Q[0] * vx + Q[1] * vy + Q[2] * vz + s.pEV[0];
    const V4 ey = Q[3] * vx + Q[4] * vy + Q[5] * vz + s.pEV[1];
    const V4 ez = Q[6] * vx + Q[7] * vy + Q[8] * vz + s.pEV[2];
    for (std::size_t b = 0; b < s.nbE; ++b) inside |= box_contains4(s.boxes_E[b], ex, ey, ez);
  }
  return in_bound & inside;
}
}  // namespace

namespace {
// The span of every finite time (a pass over the time field): frame_span's answer for a frame
// whose ends do not bound its times.
FrameSpan exact_span(const FieldView& T) {
  FrameSpan fs;
  float lo = std::numeric_limits<float>::infinity();
  float hi = -lo;
  for (std::size_t i = 0; i < T.size(); ++i) {
    if (const float t = T[i]; std::isfinite(t)) {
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
}  // namespace

FrameSpan frame_span(const CloudView& cloud) {
  FrameSpan fs;
  const FieldView& T = cloud.t;
  const std::size_t n = T.size();
  std::size_t i = 0;
  while (i < n && !std::isfinite(T[i])) ++i;
  if (i == n) return fs;
  std::size_t j = n - 1;
  while (!std::isfinite(T[j])) --j;  // stops at i at the latest
  const float a = T[i];
  const float b = T[j];
  fs.t_lo = b < a ? b : a;
  fs.t_hi = b < a ? a : b;
  // Whether the ends bound the frame: at most kSpanProbes times, evenly spread, must lie in the
  // window the poses cover (the span and one more on each side). If one does not (points stored
  // out of time order: sorted by azimuth across the rotation's start, shuffled), the span is
  // every time's, as it was before the ends were used.
  constexpr std::size_t kSpanProbes = 2048;
  const std::size_t stride = std::max<std::size_t>(1, n / kSpanProbes);
  const float ok_lo = fs.ok_lo();
  const float ok_hi = fs.ok_hi();
  for (std::size_t k = 0; k < n; k += stride) {
    const float t = T[k];
    if (std::isfinite(t) && !(t >= ok_lo && t <= ok_hi)) return exact_span(T);
  }
  return fs;
}

namespace {
std::uint64_t cell_key(std::int32_t ix, std::int32_t iy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) | static_cast<std::uint32_t>(iy);
}
}  // namespace

void CloudIntegrator::mark_worked(const FramePoses& poses, double resolution) {
  const RegistrationParams& rp = p_.registration;
  const Eigen::Vector3d e = poses.X_IE.translation();
  // The state's edge is a field of its own (VehicleState.p_IE_I), finite but not otherwise bounded
  // by the pose gate: an edge farther from V than any blade can be (a forged or corrupt state;
  // the fuzzer's 1.4e174 m) marks nothing, instead of overflowing the cell index.
  constexpr double kMaxEdgeLever = 50.0;  // [m]
  if (!e.allFinite() || !((e - poses.p_IV_I).norm() <= kMaxEdgeLever)) return;
  // Bounded memory over a working day: past max_worked_cells, the cells farther than
  // worked_keep from the edge are forgotten (about 130 cells per metre of pass at 0.2 m cells:
  // the default 1 M is several kilometres of passes). A forgotten cell can be a reference again
  // only once the machine is back within lidar range of it, where the fit's median/MAD trimming
  // and the min_age rule still stand between a stale cell and the correction.
  if (worked_.size() > static_cast<std::size_t>(rp.max_worked_cells)) {
    const double keep2 = rp.worked_keep * rp.worked_keep;
    for (auto it = worked_.begin(); it != worked_.end();) {
      const auto ix = static_cast<std::int32_t>(static_cast<std::uint32_t>(*it >> 32));
      const auto iy = static_cast<std::int32_t>(static_cast<std::uint32_t>(*it & 0xFFFFFFFFU));
      const Eigen::Vector2d d = center_of({ix, iy}, resolution) - e.head<2>();
      it = d.squaredNorm() > keep2 ? worked_.erase(it) : std::next(it);
    }
  }
  Eigen::Vector2d y_E = (poses.X_IE.linear() * Eigen::Vector3d::UnitY()).head<2>();
  if (!(y_E.norm() > 1e-6)) return;
  y_E.normalize();
  const Eigen::Vector2d x_E(y_E.y(), -y_E.x());  // ahead of the edge, level
  const double reach = std::max({rp.worked_half_width, rp.worked_behind, rp.worked_ahead});
  const auto lo = index_of(Position(e.x() - reach, e.y() - reach), resolution);
  const auto hi = index_of(Position(e.x() + reach, e.y() + reach), resolution);
  for (std::int32_t iy = lo.iy; iy <= hi.iy; ++iy) {
    for (std::int32_t ix = lo.ix; ix <= hi.ix; ++ix) {
      const Eigen::Vector2d d = center_of({ix, iy}, resolution) - e.head<2>();
      const double ahead = d.dot(x_E);
      if (ahead < -rp.worked_behind || ahead > rp.worked_ahead || std::abs(d.dot(y_E)) > rp.worked_half_width) continue;
      worked_.insert(cell_key(ix, iy));
    }
  }
}

// The registration's fit (RegistrationParams): the frame's points through the range gate and the
// self filter, into I with the frame's poses, against the cells the map knows well and the blade
// has not worked. Unknowns c = (δz, δrx, δry): a point at lever arm l = p_I − p_IV_I (in I) moves
// by δz + δrx·l_y − δry·l_x in height; d = z_cell − h. Robust: the differences farther than
// 3·1.4826·MAD (at least 1 cm) from their median are left out (ground the lidar sees changed:
// soil the blade spilled, the pile's foot). Normal equations Σ w·J·Jᵀ + P⁻¹ with the pose
// covariance's (z, rx, ry) block as the prior P, w = 1/(P_cell + σ_range²).
void CloudIntegrator::register_frame(const CloudView& cloud, FramePoses& poses, const ElevationMap& map,
                                     FrameResult& res) {
  const RegistrationParams& rp = p_.registration;
  const FilterParams& fp = p_.filter;
  const std::size_t n = cloud.size();
  const PointFilter filter = point_filter(fp, cloud, X_VS_, poses.X_VE, poses.t_ok_lo, poses.t_ok_hi);
  const FieldView* T = cloud.t.empty() ? nullptr : &cloud.t;
  const float inv_res = static_cast<float>(map.inv_resolution());
  const auto noise2 = static_cast<float>(p_.noise.sigma_range * p_.noise.sigma_range);
  // A reference cell was last updated at least min_age before the frame: ground the map knew
  // before this run of frames, never what the frames just before this one put there (against
  // those, a small systematic difference between near and far returns would be handed on from
  // frame to frame and grow: 4 mrad and 2 cm over one 25 m pass on multipass seed 1).
  const float t_ref = map.map_time(cloud.stamp) - static_cast<float>(rp.min_age);
  reg_.clear();
  BlendedPose pose;
  // At most max_points points are tried, evenly spread over the frame (a 128-beam frame of 131k
  // points is tried every 32nd point; the YVT-35LX's 2590 every one), so the fit's cost per frame
  // is bounded whatever the lidar: the map update's per-point cost stays the fusion's.
  const std::size_t cap = static_cast<std::size_t>(rp.max_points);
  const std::size_t stride =
      std::max(static_cast<std::size_t>(rp.stride), cap > 0 ? (n + cap - 1) / cap : std::size_t{1});
  for (std::size_t i = 0; i < n; i += stride) {
    // The range is taken here: the fast loop takes its ranges block by block, after this fit.
    // (An infinite coordinate gives r2 = ∞: out of the range gate, as in the fusion loops.)
    const float px = cloud.x[i], py = cloud.y[i], pz = cloud.z[i];
    const float tp = T != nullptr ? (*T)[i] : 0.0F;
    if (filter(i, px * px + py * py + pz * pz, tp, px, py, pz) != Verdict::kPass) continue;
    if (!(tp == pose.tp)) poses.blend(tp, pose);
    const PointI q = pose.to_world(px, py, pz);
    const CellIndex ci{fast_floor(q.x * inv_res), fast_floor(q.y * inv_res)};
    const Cell* cell = map.find_cell(ci);
    if (cell == nullptr || cell->count < static_cast<std::uint32_t>(rp.min_count) ||
        !(cell->variance <= static_cast<float>(rp.max_cell_variance)) || !(cell->t <= t_ref)) {
      continue;
    }
    const float d = cell->z - q.h;
    if (!(std::abs(d) <= static_cast<float>(rp.max_residual))) continue;
    if (worked_.count(cell_key(ci.ix, ci.iy)) != 0) continue;
    reg_.push_back(RegSample{d, q.lx, q.ly, 1.0F / (cell->variance + noise2)});
  }
  if (reg_.size() < static_cast<std::size_t>(rp.min_points)) return;
  // Prior: the pose covariance over (z, rx, ry), floored (a pose without a covariance is not
  // taken as exact).
  Eigen::Matrix3d P;
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) P(r, q) = poses.pose_covariance(2 + r, 2 + q);
  }
  P(0, 0) += 1e-6;  // (1 mm)²
  P(1, 1) += 1e-8;  // (0.1 mrad)²
  P(2, 2) += 1e-8;
  const Eigen::Matrix3d Pinv = P.inverse();
  if (!Pinv.allFinite()) return;
  // Fit, then the points whose residual after the fit is farther than 3·1.4826·MAD (at least
  // 1 cm) from the median residual are left out and the fit is repeated (ground the lidar sees
  // changed: soil the blade spilled, the pile's foot). Trimming before a fit would cut the
  // far points, whose differences the tilt makes large, and bias the tilt small.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  std::vector<float>& tmp = reg_tmp_;
  int used = 0;
  float med = 0.0F;
  float keep = std::numeric_limits<float>::infinity();
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::Matrix3d A = Pinv;
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    used = 0;
    for (const RegSample& g : reg_) {
      const auto e = static_cast<float>(static_cast<double>(g.d) - (c[0] + c[1] * static_cast<double>(g.ly) -
                                                                     c[2] * static_cast<double>(g.lx)));
      if (!(std::abs(e - med) <= keep)) continue;
      const Eigen::Vector3d J(1.0, static_cast<double>(g.ly), -static_cast<double>(g.lx));
      A.noalias() += static_cast<double>(g.w) * J * J.transpose();
      b.noalias() += static_cast<double>(g.w) * static_cast<double>(g.d) * J;
      ++used;
    }
    if (used < rp.min_points) return;
    c = A.ldlt().solve(b);
    if (!c.allFinite()) return;
    if (pass == 2) break;
    // The residuals after this fit: their median and MAD set the next pass's band.
    tmp.resize(reg_.size());
    for (std::size_t k = 0; k < reg_.size(); ++k) {
      const RegSample& g = reg_[k];
      tmp[k] = static_cast<float>(static_cast<double>(g.d) -
                                  (c[0] + c[1] * static_cast<double>(g.ly) - c[2] * static_cast<double>(g.lx)));
    }
    const auto mid = tmp.begin() + static_cast<std::ptrdiff_t>(tmp.size() / 2);
    std::nth_element(tmp.begin(), mid, tmp.end());
    med = *mid;
    for (float& v : tmp) v = std::abs(v - med);
    std::nth_element(tmp.begin(), mid, tmp.end());
    keep = std::max(3.0F * 1.4826F * *mid, 0.01F);
  }
  for (int k = 0; k < 3; ++k) {
    if (std::abs(c[k]) > rp.max_sigma * std::sqrt(P(k, k))) return;
  }
  // Apply: X_IS ← (rotation by (δrx, δry, 0) about p_IV_I, then up by δz) · X_IS, at every knot.
  const Eigen::Matrix3f dR =
      Eigen::AngleAxisd(std::hypot(c[1], c[2]), std::hypot(c[1], c[2]) > 0.0 ? Eigen::Vector3d(c[1], c[2], 0.0).normalized()
                                                                           : Eigen::Vector3d::UnitX())
          .toRotationMatrix()
          .cast<float>();
  // One pivot (V at the frame middle) for every knot, so the blend's steps rotate with them:
  // R' = D·R, dR' = D·dR, p' = D·(p − v) + v + δz, dp' = D·dp.
  const Eigen::Vector3f v0 = poses.p_IV_I.cast<float>();
  const Eigen::Vector3f up(0.0F, 0.0F, static_cast<float>(c[0]));
  for (Knot& kn : poses.knots) {
    Eigen::Matrix3f R, S;
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) {
        R(r, q) = kn.R[3 * r + q];
        S(r, q) = kn.dR[3 * r + q];
      }
    }
    const Eigen::Vector3f p = dR * (Eigen::Vector3f(kn.p[0], kn.p[1], kn.p[2]) - v0) + v0 + up;
    const Eigen::Vector3f dp = dR * Eigen::Vector3f(kn.dp[0], kn.dp[1], kn.dp[2]);
    R = dR * R;
    S = dR * S;
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) {
        kn.R[3 * r + q] = R(r, q);
        kn.dR[3 * r + q] = S(r, q);
      }
      kn.p[r] = p[r];
      kn.dp[r] = dp[r];
      kn.n[r] = R(2, r);
    }
  }
  poses.p_IS_I = dR.cast<double>() * (poses.p_IS_I - poses.p_IV_I) + poses.p_IV_I + Eigen::Vector3d(0.0, 0.0, c[0]);
  res.registered = true;
  res.registration_points = used;
  res.correction = c;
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
  // The poses' span from the frame's ends: two reads, not a pass over every time.
  const FrameSpan fs = frame_span(cloud);
  if (loop_ == Loop::kReference) fill_ranges(cloud, range_);
  res.t_first = cloud.stamp + static_cast<double>(fs.t_lo);
  res.t_last = cloud.stamp + static_cast<double>(fs.t_hi);
  map.set_time_origin(cloud.stamp);

  std::optional<FramePoses> poses = sample_poses(cloud.stamp, fs, history);
  if (!poses) {
    c.no_pose = n;
    totals_ += c;
    return res;
  }
  if (p_.registration.enabled) {
    mark_worked(*poses, map.resolution());
    register_frame(cloud, *poses, map, res);
  }
  res.p_IS_I = poses->p_IS_I;
  res.p_IV_I = poses->p_IV_I;
  res.pose_ok = true;

  if (loop_ == Loop::kFast) {
    fuse_points_fast(cloud, *poses, map, obstacles, c);
  } else {
    fuse_points(cloud, *poses, map, obstacles, c);
  }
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
  const PointFilter filter = point_filter(fp, cloud, X_VS_, poses.X_VE, poses.t_ok_lo, poses.t_ok_hi);
  const OutlierTest outlier{static_cast<float>(fp.outlier_jump),
                            static_cast<float>(fp.outlier_jump_rel)};
  const VarianceModel variance =
      variance_model(p_.noise, poses.middle(), poses.pose_covariance, X_VS_);
  ObstacleRouting routing = obstacle_routing(p_.obstacle, obstacles, clear_columns_, clear_tag_);

  const FieldView& X = cloud.x;
  const FieldView& Y = cloud.y;
  const FieldView& Z = cloud.z;
  const FieldView* T = cloud.t.empty() ? nullptr : &cloud.t;
  const float* range = range_.data();
  BlendedPose pose;  // of the previous point's time; reblended when the time changes
  const float inv_res = static_cast<float>(map.inv_resolution());
  const float t_stamp = map.map_time(cloud.stamp);
  const ElevationMap::ForgetF fg(map.forget());
  TileCursor tiles;
  auto verdict = [&](std::size_t j) {
    const float r = range[j];
    return filter(j, r * r, T != nullptr ? (*T)[j] : 0.0F, X[j], Y[j], Z[j]);
  };
  // A neighbour the self filter took does not vouch for a point in the outlier test.
  auto self_filtered = [&](std::size_t j) { return verdict(j) == Verdict::kSelf; };
  const float nan = std::numeric_limits<float>::quiet_NaN();

  for (std::size_t i = 0; i < n; ++i) {
    // Filters, in the order the counters report them.
    const Verdict v = verdict(i);
    if (v != Verdict::kPass) {
      count(c, v);
      continue;
    }
    const float r = range[i];
    const float r2 = r * r;
    const float tp = T != nullptr ? (*T)[i] : 0.0F;
    const float px = X[i], py = Y[i], pz = Z[i];
    const float ra = i > 0 && !self_filtered(i - 1) ? range[i - 1] : nan;
    const float rb = i + 1 < n && !self_filtered(i + 1) ? range[i + 1] : nan;
    if (outlier.isolated(r, ra, rb)) {
      ++c.outlier;
      continue;
    }
    // Into I at the point's own time; its elevation variance.
    if (!(tp == pose.tp)) poses.blend(tp, pose);
    const PointI q = pose.to_world(px, py, pz);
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


// The fast loop (Loop::kFast): fuse_points' per-point steps, in blocks of kBlock points, in one
// pass over the frame's points (the time span is the frame's ends: frame_span). For each block, first the
// window pass: x, y, z, t, the range and the outlier test's view of each point (its range, or
// NaN: no return, or the self filter took it) into a small window, four points at a time — for
// the block's points and kAhead points beyond, because a point's outlier test reads its next
// neighbour's; the window's tail is carried into the next block, whose first points it holds.
// Then phase A takes each point of the block through the filters, the pose, the variance and the
// tile lookup — none of which reads a cell — and prefetches its cell; phase B then runs, in
// scan order, what reads and writes the cells: the obstacle test, the obstacle routing, the
// gated fusion and the dirty marking. Every point meets the same arithmetic as in fuse_points,
// in the same order per point and per cell, and tiles are looked up (and created) in the same
// order, so the map, the counters and the obstacle list are fuse_points' own; only the
// memory latency of the cells now overlaps with the arithmetic of the points before them.
void CloudIntegrator::fuse_points_fast(const CloudView& cloud,
                                       const FramePoses& poses,
                                       ElevationMap& map,
                                       std::vector<ObstaclePoint>* obstacles,
                                       PointCounters& c) {
  const std::size_t n = cloud.size();
  const FilterParams& fp = p_.filter;
  const PointFilter filter = point_filter(fp, cloud, X_VS_, poses.X_VE, poses.t_ok_lo, poses.t_ok_hi);
  const Prefilter* PF = filter.PF;  // the 4-wide path's lane-wise filters read filter's fields
  const OutlierTest outlier{static_cast<float>(fp.outlier_jump),
                            static_cast<float>(fp.outlier_jump_rel)};
  const VarianceModel variance =
      variance_model(p_.noise, poses.middle(), poses.pose_covariance, X_VS_);
  ObstacleRouting routing = obstacle_routing(p_.obstacle, obstacles, clear_columns_, clear_tag_);

  const FieldView& X = cloud.x;
  const FieldView& Y = cloud.y;
  const FieldView& Z = cloud.z;
  const FieldView* T = cloud.t.empty() ? nullptr : &cloud.t;
  BlendedPose pose;
  const float inv_res = static_cast<float>(map.inv_resolution());
  const float t_stamp = map.map_time(cloud.stamp);
  const ElevationMap::ForgetF fg(map.forget());
  TileCursor tiles;

  // The points past phase A, in scan order: their cells and what phase B needs of them (x, y
  // and r2 only for the obstacle list), one array per field; 3 spare entries for the 4-wide
  // path's stores of lanes that do not count.
  struct alignas(16) Pending {
    Cell* cell[kBlock + 3];
    Tile* tile[kBlock + 3];
    float h[kBlock + 3];    // [m] p_I's elevation
    float var[kBlock + 3];  // [m²]
    float tm[kBlock + 3];   // [s] map time
    float x[kBlock + 3];    // [m] p_I
    float y[kBlock + 3];
    float r2[kBlock + 3];   // [m²]
  };
  Pending pending;
  const bool collect = routing.out != nullptr;
  auto add_pending = [&](std::size_t k, Cell* cell, Tile* tile, float x, float y, float h, float var, float tm, float r2) {
    pending.cell[k] = cell;
    pending.tile[k] = tile;
    pending.h[k] = h;
    pending.var[k] = var;
    pending.tm[k] = tm;
    if (collect) {
      pending.x[k] = x;
      pending.y[k] = y;
      pending.r2[k] = r2;
    }
  };
  // The 4-wide path needs the core's own filters (no prefilter) and per-point times (or none).
  const bool vector_ok = PF == nullptr;
  const Layout layout = layout_of(cloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const V4 nan4{nan, nan, nan, nan};
  const SelfFilter4 self4 = splat(filter.self);
  const Variance4 var4 = splat(variance);
  struct {
    V4 r2_min, r2_max, jump, jump_rel, inv_res, t_stamp, t_lo, t_hi;
  } const k4{splat(filter.r2_min), splat(filter.r2_max),  splat(outlier.jump), splat(outlier.jump_rel),
             splat(inv_res),    splat(t_stamp), splat(filter.t_lo),  splat(filter.t_hi)};
  Pose4 pose4{};                 // `pose` in vectors, as of blend number pose4_blend
  std::uint64_t blends = 0;      // poses blended so far
  std::uint64_t pose4_blend = ~std::uint64_t{0};

  // The window of the block i0 .. i1: points i0 − kAhead .. i0 + kBlock + kAhead at w(j) =
  // j + kAhead − i0. Per point: x, y, z in s, its time offset (0 without times), its range
  // (fill_ranges': NaN when x² + y² + z² is not finite) and `vouch`, the range as the outlier
  // test sees it: NaN for a point without a return, beyond the frame's ends, or whose verdict is
  // `self` (fuse_points' self_filtered); for a point with a return in the range gate and a
  // finite time, NaN here is its own self verdict. Block starts and the look-ahead are
  // multiples of four, so each block's points lie four-aligned in the window.
  constexpr std::size_t kAhead = 4;
  constexpr std::size_t kWin = kBlock + 2 * kAhead;
  static_assert(kBlock % 4 == 0 && kAhead % 4 == 0 && kAhead >= 1);
  struct alignas(16) Window {
    float x[kWin], y[kWin], z[kWin], t[kWin], r[kWin], v[kWin];
  };
  Window W;
  // A PointCloud2's points are read ahead of the window pass, two blocks ahead (the hardware
  // prefetcher alone left the pass waiting on the frame's reads: ≈ 1-2 % of the update).
  constexpr std::size_t kPrefetchAhead = 2 * kBlock;
  const bool prefetch_frame = layout == Layout::kPacked;
  std::size_t filled = 0;  // points 0 .. filled − 1 have been through the window pass
  auto store4 = [](float* dst, const V4& v) { std::memcpy(dst, &v, sizeof v); };
  auto win4 = [](const float* src) { return load4(src); };

  // The 4-wide path's verdicts, counted per lane (lanes are 0 or −1: minus their sum counts
  // them), added to the counters after the frame: int32 lanes hold any frame.
  V4i n_nf{0, 0, 0, 0}, n_rg{0, 0, 0, 0}, n_self{0, 0, 0, 0}, n_out{0, 0, 0, 0}, n_var{0, 0, 0, 0};

  for (std::size_t i0 = 0; i0 < n; i0 += kBlock) {
    const std::size_t i1 = std::min(n, i0 + kBlock);
    const std::size_t base = i0 - kAhead;  // w(j) = j − base (unsigned wrap-around for i0 = 0)
    auto w = [&](std::size_t j) { return j - base; };
    if (i0 > 0) {
      // Carry the tail: points i0 − kAhead .. i0 + kAhead, at the end of the previous window.
      for (float* a : {W.x, W.y, W.z, W.t, W.r, W.v}) {
        std::memcpy(a, a + kBlock, 2 * kAhead * sizeof(float));
      }
    } else {
      W.v[kAhead - 1] = nan;  // point −1: beyond the frame's start
    }
    // The window pass over points filled .. min(n, i1 + kAhead).
    const std::size_t fill_to = std::min(n, i1 + kAhead);
    std::size_t j = filled;
    for (; j + 4 <= fill_to; j += 4) {
      const std::size_t q = w(j);
      if (prefetch_frame && j + kPrefetchAhead < n) __builtin_prefetch(X.data() + (j + kPrefetchAhead) * X.stride());
      const auto [x, y, z] = load_xyz4(cloud, layout, j);
      const V4 t = T != nullptr ? V4{(*T)[j], (*T)[j + 1], (*T)[j + 2], (*T)[j + 3]} : V4{0, 0, 0, 0};
      const V4 rr = x * x + y * y + z * z;
      const V4i finite = rr < inf;  // rr ≥ 0: false for NaN and +inf, as !isfinite
      const bool any_finite = !none4(finite);
      const V4 r = any_finite ? (finite ? sqrt4(rr) : nan4) : nan4;  // sky: no square root
      store4(W.x + q, x);
      store4(W.y + q, y);
      store4(W.z + q, z);
      store4(W.t + q, t);
      store4(W.r + q, r);
      V4 v = r;
      if (any_finite) {
        const V4i tf = (t >= k4.t_lo) & (t <= k4.t_hi);  // a time the poses cover (PointFilter::gate)
        if (PF != nullptr) {
          for (std::size_t k = 0; k < 4; ++k) {
            if ((finite[k] & tf[k]) != 0 && PF[j + k] == Prefilter::kSelf) v[k] = nan;
          }
        } else if (filter.self_test) {
          const V4 r2 = r * r;
          V4i cand = finite & tf & (r2 >= k4.r2_min) & (r2 <= k4.r2_max);
          if (!none4(cand)) cand &= box_contains4(self4.bound_s, x, y, z);  // contains_prefiltered
          if (!none4(cand)) {
            cand &= self_contains4(self4, x, y, z);
            v = cand ? nan4 : r;
          }
        }
      }
      store4(W.v + q, v);
    }
    for (; j < fill_to; ++j) {  // the frame's last points, one at a time
      const std::size_t q = w(j);
      const float x = X[j], y = Y[j], z = Z[j];
      const float tp = T != nullptr ? (*T)[j] : 0.0F;
      const float rr = x * x + y * y + z * z;
      const float r = std::isfinite(rr) ? std::sqrt(rr) : nan;
      W.x[q] = x;
      W.y[q] = y;
      W.z[q] = z;
      W.t[q] = tp;
      W.r[q] = r;
      W.v[q] = r;
      if (filter(j, r * r, tp, x, y, z) == Verdict::kSelf) W.v[q] = nan;
    }
    filled = fill_to;
    if (i1 == n) W.v[w(n)] = nan;  // point n: beyond the frame's end
    std::size_t np = 0;
    auto vr = [&](std::size_t k) -> float { return W.v[w(k)]; };  // k in i0 − 1 .. i1
    // Phase A: filters, pose, variance, cell (in the order the counters report them).
    // One point at a time (fuse_points' steps):
    auto one = [&](std::size_t i) {
      const std::size_t q = w(i);
      const float r = W.r[q];
      const float tp = W.t[q];
      const float r2 = r * r;
      const Verdict v = filter.gate(i, r2, tp);
      if (v != Verdict::kPass) {
        count(c, v);
        return;
      }
      const float px = W.x[q], py = W.y[q], pz = W.z[q];
      if (!(vr(i) == vr(i))) {  // r is finite: the self filter took it (the window pass)
        ++c.self;
        return;
      }
      if (outlier.isolated(r, vr(i - 1), vr(i + 1))) {
        ++c.outlier;
        return;
      }
      if (!(tp == pose.tp)) {
        poses.blend(tp, pose);
        ++blends;
      }
      const PointI pi = pose.to_world(px, py, pz);
      const float var = variance(pi, r2);
      if (!(var <= variance.var_max)) {
        ++c.variance;
        return;
      }
      const CellIndex ci{fast_floor(pi.x * inv_res), fast_floor(pi.y * inv_res)};
      Tile* tile = tiles.at(map, tile_of(ci));
      if (tile == nullptr) {
        ++c.no_tile;
        return;
      }
      Cell* cell = &tile->cells[static_cast<std::size_t>(offset_in_tile(ci))];
      __builtin_prefetch(cell, 1);
      add_pending(np++, cell, tile, pi.x, pi.y, pi.h, var, t_stamp + tp, r2);
    };
    std::size_t i = i0;
    // Four points at a time where fuse_points would take all four through the same pose (their
    // time equals that of the pose in use) and each has both scan neighbours: the filters, the
    // transform and the variance as 4-wide vectors, the same operations in the same order per
    // lane as one() (IEEE arithmetic is exact per lane); then each lane's verdict in the
    // counters' order, and the survivors' cells one by one.
    for (; vector_ok && i + 4 <= i1; i += 4) {
      const std::size_t q = w(i);
      const V4 r = win4(W.r + q);
      if (all_nan(r)) {  // sky: no return in any of the four
        c.not_finite += 4;
        continue;
      }
      const V4 tp = win4(W.t + q);
      // The pose: fuse_points' own (the four times equal its time), or blended here for their
      // common time when that is neither zero nor follows a zero. fuse_points would blend it at
      // the first of the four that passes the filters; blending it before changes nothing
      // because the blend is a function of the time alone, and equal non-zero floats are one
      // and the same float: only the sign of a zero time could tell whose time the pose holds.
      const float t0 = tp[0];
      if (i == 0 || i + 4 >= n || !all_equal(tp, t0) || !(t0 >= filter.t_lo && t0 <= filter.t_hi) ||
          (!(t0 == pose.tp) && (t0 == 0.0F || pose.tp == 0.0F))) {
        for (std::size_t k = 0; k < 4; ++k) one(i + k);
        continue;
      }
      if (!(t0 == pose.tp)) {
        poses.blend(t0, pose);
        ++blends;
      }
      if (pose4_blend != blends) {  // the pose was blended since it was splatted
        splat(pose, pose4);
        pose4_blend = blends;
      }
      const V4i finite = r == r;
      const V4 r2 = r * r;
      const V4i in_range = (r2 >= k4.r2_min) & (r2 <= k4.r2_max);  // !(r2 < min || r2 > max) for finite r
      {
        if (none4(finite & in_range)) {  // none passes the range gate
          n_nf += ~finite;
          n_rg += finite & ~in_range;
          continue;
        }
      }
      const V4 px = win4(W.x + q);
      const V4 py = win4(W.y + q);
      const V4 pz = win4(W.z + q);
      // OutlierTest::isolated, on the neighbours as it sees them (vouch)
      const V4 ra = load4(W.v + q - 1);
      const V4 rv = win4(W.v + q);
      const V4 rb = load4(W.v + q + 1);
      const V4i no_a = ~(ra == ra);
      const V4i no_b = ~(rb == rb);
      const V4 jr = k4.jump_rel * r;
      const V4 thr = k4.jump < jr ? jr : k4.jump;  // std::max(jump, jump_rel·r)
      const V4 da = r - ra;
      const V4 db = r - rb;
      const V4i nearer = (no_a | (da < -thr)) & (no_b | (db < -thr));
      const V4i farther = (no_a | (da > thr)) & (no_b | (db > thr));
      const V4i isolated = nearer | farther;
      // Each lane's verdict, the first filter that rejects it (the counters' order).
      const V4i live = finite & in_range;
      const V4i self_hit = ~(rv == rv);  // for live lanes: the self filter took it
      const V4i after_self = live & ~self_hit;
      const V4i after_outlier = after_self & ~isolated;
      n_nf += ~finite;
      n_rg += finite & ~in_range;
      n_self += self_hit & live;
      n_out += after_self & isolated;
      if (none4(after_outlier)) continue;  // none left for the pose (the machine, dust)
      // BlendedPose::to_world
      const V4* R = pose4.R;
      const V4 qx = R[0] * px + R[1] * py + R[2] * pz + pose4.p[0] + pose4.fdp[0];
      const V4 qy = R[3] * px + R[4] * py + R[5] * pz + pose4.p[1] + pose4.fdp[1];
      const V4 qh = R[6] * px + R[7] * py + R[8] * pz + pose4.p[2] + pose4.fdp[2];
      const V4 qnp = R[6] * px + R[7] * py + R[8] * pz;
      const V4 lx = qx - pose4.v[0];
      const V4 ly = qy - pose4.v[1];
      // VarianceModel::operator()
      const Variance4& vm = var4;
      const V4 np2 = qnp * qnp;
      const V4 var = vm.A + vm.sr2 * np2 / r2 + vm.sa2 * (r2 - np2) + vm.c_y * ly + vm.c_x * lx +
                     vm.c_yy * ly * ly + vm.c_xy * lx * ly + vm.c_xx * lx * lx;
      const V4i var_ok = var <= vm.var_max;
      // fast_floor, per lane: truncation, minus one where that rounded up.
      const V4 sx = qx * k4.inv_res;
      const V4 sy = qy * k4.inv_res;
      const V4i tx = __builtin_convertvector(sx, V4i);
      const V4i ty = __builtin_convertvector(sy, V4i);
      const V4i fx = tx + (sx < __builtin_convertvector(tx, V4));  // true lanes are −1
      const V4i fy = ty + (sy < __builtin_convertvector(ty, V4));
      const V4i keep = after_outlier & var_ok;
      const V4 tm = k4.t_stamp + tp;  // map time
      n_var += after_outlier & ~var_ok;
      if (none4(keep)) continue;
      // The cells: tile_of and offset_in_tile per lane, as vectors. Where every kept lane lies
      // in the tile in use (the cursor's: no lookup, as TileCursor::at would do none), the
      // lanes go to `pending` without a branch each: all four stored, the count advanced by
      // the kept ones; otherwise lane by lane through the cursor.
      const V4i ktx = fx >> kTileShift;
      const V4i kty = fy >> kTileShift;
      const V4i off = ((fy & kTileMask) << kTileShift) | (fx & kTileMask);
      const TileKey& cur = tiles.key();
      Tile* const cur_tile = tiles.tile();
      const V4i in_cur = (ktx == cur.tx) & (kty == cur.ty);
      if (cur_tile != nullptr && none4(keep & ~in_cur)) {
        Cell* const cells = cur_tile->cells.data();
        if (all4(keep)) {
          std::memcpy(pending.h + np, &qh, sizeof qh);
          std::memcpy(pending.var + np, &var, sizeof var);
          std::memcpy(pending.tm + np, &tm, sizeof tm);
          if (collect) {
            std::memcpy(pending.x + np, &qx, sizeof qx);
            std::memcpy(pending.y + np, &qy, sizeof qy);
            std::memcpy(pending.r2 + np, &r2, sizeof r2);
          }
          for (std::size_t k = 0; k < 4; ++k) {
            Cell* cell = cells + off[k];
            __builtin_prefetch(cell, 1);
            pending.cell[np + k] = cell;
            pending.tile[np + k] = cur_tile;
          }
          np += 4;
        } else {
          for (std::size_t k = 0; k < 4; ++k) {
            Cell* cell = cells + off[k];  // in the tile for any lane: off is masked
            __builtin_prefetch(cell, 1);
            add_pending(np, cell, cur_tile, qx[k], qy[k], qh[k], var[k], tm[k], r2[k]);
            np += static_cast<std::size_t>(keep[k] & 1);
          }
        }
        continue;
      }
      for (std::size_t k = 0; k < 4; ++k) {
        if (keep[k] == 0) continue;
        const CellIndex ci{fx[k], fy[k]};
        Tile* tile = tiles.at(map, tile_of(ci));
        if (tile == nullptr) {
          ++c.no_tile;
          continue;
        }
        Cell* cell = &tile->cells[static_cast<std::size_t>(offset_in_tile(ci))];
        __builtin_prefetch(cell, 1);
        add_pending(np++, cell, tile, qx[k], qy[k], qh[k], var[k], tm[k], r2[k]);
      }
    }
    for (; i < i1; ++i) one(i);
    // Phase B: the cells, in scan order. The tile's newest time is kept in a register while
    // the points stay in one tile (mark_dirty_fast on each point, the same running maximum) and
    // stored when the tile changes: one store per run of points instead of a load-compare-
    // store chain through memory per point.
    Tile* run_tile = nullptr;
    float run_newest = 0.0F;
    std::size_t n_obstacle = 0, n_fused = 0;  // of this block's survivors
    for (std::size_t k = 0; k < np; ++k) {
      Cell& cell = *pending.cell[k];
      const float h = pending.h[k];
      const float tm = pending.tm[k];
      Tile* const tile = pending.tile[k];
      if (routing.is_obstacle(cell, h)) {
        ++n_obstacle;
        if (collect) routing.obstacle(PointI{pending.x[k], pending.y[k], h, 0, 0, 0}, pending.r2[k]);
        continue;
      }
      if (collect) routing.ground(PointI{pending.x[k], pending.y[k], h, 0, 0, 0}, pending.r2[k]);
      const bool fused = fuse_gated_fast(cell, h, pending.var[k], tm, fg);
      if (tile != run_tile) [[unlikely]] {
        if (run_tile != nullptr) run_tile->newest_t = run_newest;
        run_tile = tile;
        mark_dirty_fast(*run_tile, tm);
        run_newest = run_tile->newest_t;
      } else {
        run_newest = select(tm > run_newest, tm, run_newest);
      }
      n_fused += fused;
    }
    if (run_tile != nullptr) run_tile->newest_t = run_newest;
    c.obstacle += n_obstacle;
    c.fused += n_fused;
    c.gated += np - n_obstacle - n_fused;  // every survivor is an obstacle, fused or gated
  }
  auto count = [](const V4i& m) {
    return static_cast<std::uint64_t>(-(static_cast<std::int64_t>(m[0]) + m[1] + m[2] + m[3]));
  };
  c.not_finite += count(n_nf);
  c.range += count(n_rg);
  c.self += count(n_self);
  c.outlier += count(n_out);
  c.variance += count(n_var);
}

}  // namespace dozer::mapping
