#include "dozer/mapping/nominal_path.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "dozer/spline/fit.hpp"

namespace dozer::mapping {
namespace {

double wrap(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

}  // namespace

const NominalPath& NominalPathFitter::fit(const ElevationMap& map,
                                          double t,
                                          const Eigen::Vector3d& p_IE_I,
                                          double heading,
                                          bool obstacle_in_path,
                                          double newest_data_t) {
  NominalPath out;
  out.t = t;
  out.seq = ++seq_;
  out.start_I = p_IE_I;
  out.heading = heading;
  out.obstacle = obstacle_in_path;
  const Eigen::Vector2d p0 = p_IE_I.head<2>();

  std::optional<spline::Sample> start = previous_at(t, p0, heading);
  Profile profile = sample_profile(map, t, p0, heading);
  fill_gaps(profile, t, p0, heading);
  out.outlier_cells = profile.outlier_cells;
  out.interpolated = profile.interpolated;
  out.held = profile.held;
  // Incremental refit first: keep the path in use around e, fit only beyond the join.
  const bool kept = start && p_.keep_ahead > 0.0 && keep_previous(profile, p0, heading);
  if (!kept && start && !agrees_with_map(profile, start->z)) start.reset();
  if (kept) {
    out.start_z = start->z;
    out.start_dzds = start->dzds;
    out.keep_end = kept_.join;
  } else if (start) {
    out.start_z = start->z;
    out.start_dzds = start->dzds;
    out.blend_end = blend_end(p0, heading);
    clamp_start(profile, start->z, out.blend_end);
  }
  out.coverage = static_cast<double>(profile.observed) / (profile.points + 1);
  out.mean_variance = profile.observed > 0 ? profile.var_sum / profile.observed : 0.0;
  out.s_data_end = profile.used > 0 ? profile.s[profile.used - 1] : 0.0;

  char why[kReasonSize] = "";
  check(profile, t - newest_data_t, why);
  if (why[0] == '\0') {
    if (kept) {
      fit_kept(profile, out.curve, why);
    } else {
      fit_curve(profile, start, out.curve, why);
    }
  }
  out.valid = why[0] == '\0';
  out.invalid_reason = why;
  out.clamped = start.has_value() && out.valid;
  if (out.valid && !start) {
    const spline::Sample v = out.curve.evaluate(0.0);
    out.start_z = v.z;
    out.start_dzds = v.dzds;
  }
  const double vr = p_.variance_ref;
  const double known = (profile.observed + p_.interpolated_weight * profile.interpolated +
                        p_.held_weight * profile.held) /
                       (profile.points + 1);
  out.confidence = out.valid && !obstacle_in_path
                       ? static_cast<float>(known * vr / (vr + out.mean_variance))
                       : 0.0F;
  if (confirms(out, t)) {
    // The path in use stays; it goes out again, confirmed by the frames this fit read.
    const std::uint64_t seq = out.seq;
    path_ = previous_;
    path_.seq = seq;
    path_.confirmed = true;
    ++confirmed_;
    return path_;
  }
  path_ = std::move(out);
  if (path_.valid) {
    previous_ = path_;
    has_previous_ = true;
  }
  return path_;
}

bool NominalPathFitter::confirms(const NominalPath& fit, double t) const {
  if (!(p_.confirm_tolerance > 0.0 && has_previous_ && fit.valid && previous_.valid &&
        fit.obstacle == previous_.obstacle && t - previous_.t < p_.confirm_max_age &&
        std::fabs(wrap(fit.heading - previous_.heading)) <= p_.clamp_max_heading)) {
    return false;
  }
  const Eigen::Vector2d dir(std::cos(fit.heading), std::sin(fit.heading));
  const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
  const Eigen::Vector2d p0 = fit.start_I.head<2>();
  const Eigen::Vector2d q0 = previous_.start_I.head<2>();
  const double prev_end = std::min(previous_.curve.s_end(), previous_.s_data_end);
  const double fit_end = std::min(fit.curve.s_end(), fit.s_data_end);
  const int n = static_cast<int>(std::ceil(p_.confirm_ahead / p_.step - 1e-9));
  for (int k = 0; k <= n; ++k) {
    const double s = std::min(k * p_.step, p_.confirm_ahead);
    const double s_prev = (p0 + s * dir - q0).dot(dprev);
    if (s > fit_end || s_prev < previous_.curve.s_begin() || s_prev > prev_end) return false;
    const double dz = fit.curve.evaluate(s).z - previous_.curve.evaluate(s_prev).z;
    if (!(std::fabs(dz) <= p_.confirm_tolerance)) return false;
  }
  return true;
}

// The previous path's z and dz/ds at the new start p0 when the start may be clamped to it:
// the previous path is recent, has about the same heading, and covers p0.
std::optional<spline::Sample> NominalPathFitter::previous_at(double t,
                                                             const Eigen::Vector2d& p0,
                                                             double heading) const {
  if (!(has_previous_ && t - previous_.t <= p_.clamp_max_age &&
        std::fabs(wrap(heading - previous_.heading)) <= p_.clamp_max_heading)) {
    return std::nullopt;
  }
  const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
  const double s_prev = (p0 - previous_.start_I.head<2>()).dot(dprev);
  if (!(s_prev >= previous_.curve.s_begin() && s_prev <= previous_.curve.s_end()))
    return std::nullopt;
  return previous_.curve.evaluate(s_prev);
}

// Points every `step` from p0 along the heading up to d_L: each the mean of its window's
// observed cells (window_mean), kept when enough of the window's offsets along hold one.
NominalPathFitter::Profile NominalPathFitter::sample_profile(const ElevationMap& map,
                                                             double t,
                                                             const Eigen::Vector2d& p0,
                                                             double heading) {
  Profile pr;
  pr.points = std::min<int>(static_cast<int>(std::lround(p_.d_L / p_.step)),
                            static_cast<int>(kMaxPoints) - 1);
  const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
  const float tm = map.has_time_origin() ? map.map_time(t) : 0.0F;
  const double cells = p_.step / map.resolution();
  const auto per_step = static_cast<int>(std::lround(cells));
  if (sampling_ == WindowSampling::kRows && per_step >= 1 && std::fabs(cells - per_step) < 1e-9) {
    sample_rows(map, p0, dir, per_step, tm, pr);
    return pr;
  }
  for (int k = 0; k <= pr.points; ++k) {
    const WindowMean w = window_mean(map, p0, dir, k * p_.step, tm);
    pr.outlier_cells += w.outliers;
    if (!w.enough) continue;
    ++pr.observed;
    pr.vk[static_cast<std::size_t>(k)] = w.variance;
    pr.kind[static_cast<std::size_t>(k)] = Source::kObserved;
    pr.zk[static_cast<std::size_t>(k)] = w.z;
  }
  return pr;
}

namespace {

// Fritsch–Carlson slope at a knot between secants d0 and d1: 0 at an extremum (signs differ),
// else their harmonic mean, ≤ 2·min(|d0|, |d1|), which keeps the cubic monotone.
double monotone_slope(double d0, double d1) {
  if (!(d0 * d1 > 0.0)) return 0.0;
  return 2.0 / (1.0 / d0 + 1.0 / d1);
}

}  // namespace

// Unobserved points (docs/mapping.md "Occlusion"), in three passes over the sampled points:
// 1. a run of unobserved points between two observed ones, at most max_gap long, is filled by
//    the monotone cubic Hermite between them (end slopes from the neighbouring secants,
//    Fritsch–Carlson), so it stays between the two known elevations: never a crest or trough the
//    data do not show;
// 2. what is still unknown takes the previous valid path's shape where that path covers it (no
//    older than clamp_max_age, heading within clamp_max_heading), shifted to meet the observed
//    point next to the run; a run whose shift exceeds clamp_tolerance is not held (the map and
//    the previous path disagree);
// 3. the path ends before the first point still unknown after the first known one; a leading
//    unknown stretch stays (check() bounds it by max_gap).
void NominalPathFitter::fill_gaps(Profile& pr,
                                  double t,
                                  const Eigen::Vector2d& p0,
                                  double heading) const {
  const int n = pr.points + 1;
  const auto at = [](int k) { return static_cast<std::size_t>(k); };
  const auto known = [&](int k) { return k >= 0 && k < n && pr.kind[at(k)] != Source::kNone; };
  // 1. Short interior gaps.
  for (int k = 0; k < n; ++k) {
    if (known(k)) continue;
    int b = k;
    while (b < n && !known(b)) ++b;
    const int a = k - 1;
    if (a >= 0 && b < n && (b - a - 1) * p_.step <= p_.max_gap + 1e-9) {
      const double h = (b - a) * p_.step;
      const double za = pr.zk[at(a)], zb = pr.zk[at(b)];
      const double d = (zb - za) / h;
      const double d0 = known(a - 1) ? (za - pr.zk[at(a - 1)]) / p_.step : d;
      const double d1 = known(b + 1) ? (pr.zk[at(b + 1)] - zb) / p_.step : d;
      const double ma = monotone_slope(d0, d), mb = monotone_slope(d, d1);
      for (int j = a + 1; j < b; ++j) {
        const double u = (j - a) * p_.step / h;
        const double u2 = u * u, u3 = u2 * u;
        pr.zk[at(j)] = (2 * u3 - 3 * u2 + 1) * za + (u3 - 2 * u2 + u) * h * ma +
                       (-2 * u3 + 3 * u2) * zb + (u3 - u2) * h * mb;
        pr.kind[at(j)] = Source::kInterpolated;
        ++pr.interpolated;
      }
    }
    k = b;
  }
  // 2. Held from the previous path.
  const bool can_hold = has_previous_ && t - previous_.t <= p_.clamp_max_age &&
                        std::fabs(wrap(heading - previous_.heading)) <= p_.clamp_max_heading &&
                        !previous_.curve.empty();
  if (can_hold) {
    const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    const auto s_prev = [&](int k) { return (p0 + k * p_.step * dir - previous_.start_I.head<2>()).dot(dprev); };
    const auto covered = [&](int k) {
      const double sp = s_prev(k);
      return sp >= previous_.curve.s_begin() - 1e-9 && sp <= previous_.curve.s_end() + 1e-9;
    };
    for (int k = 0; k < n; ++k) {
      if (known(k)) continue;
      int b = k;
      while (b < n && !known(b)) ++b;
      // The observed point the run meets: before it, else after it (a leading run).
      const int ref = k > 0 ? k - 1 : (b < n ? b : -1);
      if (ref >= 0 && covered(ref)) {
        const double shift = pr.zk[at(ref)] - previous_.curve.evaluate(s_prev(ref)).z;
        if (std::fabs(shift) <= p_.clamp_tolerance) {
          // Contiguous from the reference point: a leading run backwards from b, else forwards.
          if (k == 0) {
            for (int j = b - 1; j >= 0 && covered(j); --j) {
              pr.zk[at(j)] = previous_.curve.evaluate(s_prev(j)).z + shift;
              pr.kind[at(j)] = Source::kHeld;
              ++pr.held;
            }
          } else {
            for (int j = k; j < b && covered(j); ++j) {
              pr.zk[at(j)] = previous_.curve.evaluate(s_prev(j)).z + shift;
              pr.kind[at(j)] = Source::kHeld;
              ++pr.held;
            }
          }
        }
      }
      k = b;
    }
  }
  // 3. Compact: the leading unknown stretch, then known points up to the first unknown one.
  int k = 0;
  while (k < n && !known(k)) ++k;
  pr.lead = k * p_.step;
  int observed = 0, interpolated = 0, held = 0;
  for (; k < n && known(k); ++k) {
    pr.s[pr.used] = k * p_.step;
    pr.z[pr.used] = pr.zk[at(k)];
    ++pr.used;
    pr.end = k;
    switch (pr.kind[at(k)]) {
      case Source::kObserved:
        ++observed;
        pr.var_sum += pr.vk[at(k)];
        break;
      case Source::kInterpolated: ++interpolated; break;
      case Source::kHeld: ++held; break;
      case Source::kNone: break;
    }
  }
  // What ends the path: the unknown run after it (to the next observed point or d_L).
  int next = k;
  while (next < n && pr.kind[at(next)] != Source::kObserved) ++next;
  pr.gap_after = k < n ? (next - k) * p_.step : 0.0;
  pr.beyond_observed = pr.observed - observed;  // observed points the path does not reach
  pr.observed = observed;
  pr.interpolated = interpolated;
  pr.held = held;
}

// The windows of sample_profile from shared rows: with `step` = n cells, offset j along the motion
// of point k is row m = n·k + j, a line of 2·lateral + 1 cells across at p0 + m·res·dir. Each
// row is read once (instead of once per window holding it, N times) and each window is its N rows'
// cells in window_mean's order, so the means are window_mean's.
void NominalPathFitter::sample_rows(const ElevationMap& map,
                                    const Eigen::Vector2d& p0,
                                    const Eigen::Vector2d& dir,
                                    int cells_per_step,
                                    float tm,
                                    Profile& pr) {
  const int half = (p_.neighbours - 1) / 2;
  const double res = map.resolution();
  const int lateral = static_cast<int>(std::floor(p_.lateral_half_width / res + 1e-9));
  const Eigen::Vector2d across(-dir.y(), dir.x());
  row_pitch_ = res;
  const int m0 = -half;
  const int m1 = cells_per_step * pr.points + half;
  row_cells_.clear();
  row_begin_.resize(static_cast<std::size_t>(m1 - m0 + 2));
  for (int m = m0; m <= m1; ++m) {
    row_begin_[static_cast<std::size_t>(m - m0)] = row_cells_.size();
    for (int l = -lateral; l <= lateral; ++l) {
      const Eigen::Vector2d q = p0 + (m * res) * dir + (l * res) * across;
      const Cell* c = map.find_cell(index_of(q, res));
      if (c != nullptr && c->observed()) {
        row_cells_.push_back({static_cast<double>(c->z),
                              static_cast<double>(ElevationMap::variance_at(*c, tm, map.forget()))});
      }
    }
  }
  row_begin_[static_cast<std::size_t>(m1 - m0 + 1)] = row_cells_.size();
  for (int k = 0; k <= pr.points; ++k) {
    window_.clear();
    int along = 0;
    for (int j = -half; j <= half; ++j) {
      const auto r = static_cast<std::size_t>(cells_per_step * k + j - m0);
      const auto b = row_cells_.begin() + static_cast<std::ptrdiff_t>(row_begin_[r]);
      const auto e = row_cells_.begin() + static_cast<std::ptrdiff_t>(row_begin_[r + 1]);
      along += e > b ? 1 : 0;
      const std::size_t first = window_.size();
      window_.insert(window_.end(), b, e);
      for (std::size_t i = first; i < window_.size(); ++i) window_[i].row = j;
    }
    const WindowMean w = window_stats(along);
    pr.outlier_cells += w.outliers;
    if (!w.enough) continue;
    ++pr.observed;
    pr.vk[static_cast<std::size_t>(k)] = w.variance;
    pr.kind[static_cast<std::size_t>(k)] = Source::kObserved;
    pr.zk[static_cast<std::size_t>(k)] = w.z;
  }
}

// Mean z and variance of the observed cells of the window centred on p0 + s·dir (N offsets along
// `dir`, ± lateral_half_width across), leaving out those farther than outlier_tolerance from the
// window's median (with three or more cells; the median itself always stays). Enough when
// ⌈N/2⌉ of the N offsets along hold an observed cell.
NominalPathFitter::WindowMean NominalPathFitter::window_mean(const ElevationMap& map,
                                                             const Eigen::Vector2d& p0,
                                                             const Eigen::Vector2d& dir,
                                                             double s,
                                                             float tm) {
  const int half = (p_.neighbours - 1) / 2;
  const double res = map.resolution();
  const int lateral = static_cast<int>(std::floor(p_.lateral_half_width / res + 1e-9));
  const Eigen::Vector2d across(-dir.y(), dir.x());
  row_pitch_ = res;
  window_.clear();
  int along = 0;  // offsets along the motion with at least one observed cell across
  for (int j = -half; j <= half; ++j) {
    bool any = false;
    for (int l = -lateral; l <= lateral; ++l) {
      const Eigen::Vector2d q = p0 + (s + j * res) * dir + (l * res) * across;
      const Cell* c = map.find_cell(index_of(q, res));
      if (c != nullptr && c->observed()) {
        window_.push_back({static_cast<double>(c->z),
                           static_cast<double>(ElevationMap::variance_at(*c, tm, map.forget())),
                           j});
        any = true;
      }
    }
    along += any ? 1 : 0;
  }
  return window_stats(along);
}

NominalPathFitter::WindowMean NominalPathFitter::window_stats(int along) {
  const int need = (p_.neighbours + 1) / 2;
  WindowMean mean;
  double zsum = 0.0;
  double vsum = 0.0;
  int m = 0;  // cells in the mean
  double median = 0.0;
  const bool robust = p_.outlier_tolerance > 0.0 && window_.size() >= 3;
  if (robust) {  // the window's order does not matter to the mean
    const auto mid = window_.begin() + static_cast<std::ptrdiff_t>(window_.size() / 2);
    std::nth_element(window_.begin(), mid, window_.end(),
                     [](const WindowCell& a, const WindowCell& b) { return a.z < b.z; });
    median = mid->z;
  }
  const int half = (p_.neighbours - 1) / 2;
  const bool curved = p_.curvature_t > 0.0;
  if (curved) {
    row_sum_.assign(static_cast<std::size_t>(2 * half + 1), 0.0);
    row_count_.assign(static_cast<std::size_t>(2 * half + 1), 0);
  }
  for (const WindowCell& w : window_) {
    if (robust && std::fabs(w.z - median) > p_.outlier_tolerance) {
      ++mean.outliers;
      continue;
    }
    zsum += w.z;
    vsum += w.variance;
    ++m;
    if (curved) {
      row_sum_[static_cast<std::size_t>(w.row + half)] += w.z;
      ++row_count_[static_cast<std::size_t>(w.row + half)];
    }
  }
  mean.enough = along >= need;
  if (mean.enough) {
    mean.z = zsum / m;
    mean.variance = vsum / m;
    if (curved) mean.z = curvature_corrected(mean.z, mean.variance, m);
  }
  return mean;
}

// The window's local quadratic (least squares through its rows' means, the rows at u = j·res
// along the motion, j = −half..half): z(u) = a + b·u + c·u². The paper averages each point of
// eq. 5 over N neighbours along the motion (§III.C); over a window as long as a wave the
// mean flattens the wave (13 cells of 0.2 m keep 15 % of a 3 m wave's amplitude) while the
// quadratic's centre value a keeps most of it (86 %, docs/mapping.md "Curved ground"); on flat
// ground a carries 1.5× the mean's noise. So a replaces the mean only as far as the curvature is
// beyond the noise: w = clamp((|t| − t0)/t0, 0, 1) with t = c / σ_c, σ_c from the rows' residual
// scatter (real roughness counts as noise) but at least the cells' own variance, t0 =
// curvature_t; z = (1 − w)·mean + w·a, a clamped to the rows' range (no crest beyond the data).
// Needs five rows with two on each side of the point (else the mean stays).
double NominalPathFitter::curvature_corrected(double mean_z, double mean_variance, int cells) const {
  const int half = (p_.neighbours - 1) / 2;
  std::array<double, 5> s{};  // Σ u^k over the rows, k = 0..4
  std::array<double, 3> t{};  // Σ y u^k, k = 0..2
  int rows = 0, below = 0, above = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int j = -half; j <= half; ++j) {
    const int n = row_count_[static_cast<std::size_t>(j + half)];
    if (n == 0) continue;
    const double y = row_sum_[static_cast<std::size_t>(j + half)] / n;
    const double u = j * row_pitch_;
    double uk = 1.0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      s[k] += uk;
      if (k < t.size()) t[k] += y * uk;
      uk *= u;
    }
    ++rows;
    below += j < 0 ? 1 : 0;
    above += j > 0 ? 1 : 0;
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  if (rows < 5 || below < 2 || above < 2) return mean_z;
  // Normal equations [s0 s1 s2; s1 s2 s3; s2 s3 s4] (a b c)ᵀ = (t0 t1 t2)ᵀ, by the adjugate.
  const double m00 = s[2] * s[4] - s[3] * s[3];
  const double m01 = s[2] * s[3] - s[1] * s[4];
  const double m02 = s[1] * s[3] - s[2] * s[2];
  const double m11 = s[0] * s[4] - s[2] * s[2];
  const double m12 = s[1] * s[2] - s[0] * s[3];
  const double m22 = s[0] * s[2] - s[1] * s[1];
  const double det = s[0] * m00 + s[1] * m01 + s[2] * m02;
  if (!(det > 1e-12 * s[0] * s[2] * s[4])) return mean_z;
  const double a = (m00 * t[0] + m01 * t[1] + m02 * t[2]) / det;
  const double b = (m01 * t[0] + m11 * t[1] + m12 * t[2]) / det;
  const double c = (m02 * t[0] + m12 * t[1] + m22 * t[2]) / det;
  double rss = 0.0;
  for (int j = -half; j <= half; ++j) {
    const int n = row_count_[static_cast<std::size_t>(j + half)];
    if (n == 0) continue;
    const double u = j * row_pitch_;
    const double r = row_sum_[static_cast<std::size_t>(j + half)] / n - (a + u * (b + u * c));
    rss += r * r;
  }
  // Residual variance of a row mean, at least the cells' variance over the cells per row.
  const double var_row = std::max(rss / (rows - 3), mean_variance * rows / cells);
  const double var_c = var_row * m22 / det;
  const double tc = var_c > 0.0 ? std::fabs(c) / std::sqrt(var_c) : (c != 0.0 ? 1e300 : 0.0);
  const double w = std::clamp((tc - p_.curvature_t) / p_.curvature_t, 0.0, 1.0);
  if (w <= 0.0) return mean_z;
  return (1.0 - w) * mean_z + w * std::clamp(a, lo, hi);
}

// The clamp holds only while the previous path agrees with the map at the new start (the first
// observed point within clamp_blend): otherwise the junction would carry the previous path's
// error forward, and the start is natural. With no observed point there but the start held from
// the previous path (the blade's own shadow, the pile), the previous path is all that is known.
bool NominalPathFitter::agrees_with_map(const Profile& pr, double start_z) const {
  const double near = std::max(p_.clamp_blend, p_.step);
  for (int k = 0; k <= pr.points && k * p_.step < near - 1e-9; ++k) {
    const Source src = pr.kind[static_cast<std::size_t>(k)];
    if (src == Source::kObserved) return std::fabs(pr.zk[static_cast<std::size_t>(k)] - start_z) <= p_.clamp_tolerance;
  }
  return pr.kind[0] == Source::kHeld;
}

// Where the blend of a start clamped to the previous path ends. Each fit used to blend over
// clamp_blend from its own start; at 20 Hz e then never left the first 2.25 cm of a blend, and
// the chain of clamps (each start slope the previous path's slope 2.25 cm on, inside its blend)
// relaxed to the map's slope only over ~0.25 m of travel: the feedforward slope lagged the 1 Hz
// one by 0.10–0.15 m (docs/performance.md "Path latency"). Held fixed in I, the blend is the same
// cubic from fit to fit while the data agree, and e passes through it as at 1 Hz.
double NominalPathFitter::blend_end(const Eigen::Vector2d& p0, double heading) const {
  if (p_.clamp_blend_hold > 0.0 && previous_.clamped && previous_.blend_end > 0.0) {
    const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
    const Eigen::Vector2d end_I = previous_.start_I.head<2>() + previous_.blend_end * dprev;
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    const double ahead = (end_I - p0).dot(dir);
    const double hold = std::min(p_.clamp_blend_hold, p_.clamp_blend);
    if (ahead >= p_.clamp_blend - hold - 1e-9 && ahead <= p_.clamp_blend + 1e-9)
      return ahead;
  }
  return p_.clamp_blend;
}

// A clamped start: (0, start_z), then the points from `blend_end` on.
void NominalPathFitter::clamp_start(Profile& pr, double start_z, double blend_end) const {
  std::size_t w = 1;
  for (std::size_t r = 0; r < pr.used; ++r) {
    if (pr.s[r] < blend_end - 1e-9 || pr.s[r] <= 0.0) continue;
    pr.s[w] = pr.s[r];
    pr.z[w] = pr.z[r];
    ++w;
  }
  pr.s[0] = 0.0;
  pr.z[0] = start_z;
  pr.used = w;
}

// The incremental refit's kept part. The previous path, re-based: a point at s along the new
// heading from p0 is at s_prev = d + c·s on the previous path (d: the new start's s there, c: the
// cosine between the headings), so segment z = Σ g_i u^i with u = s_prev − s0 becomes, cut at a
// new knot a, Σ h_i c^i (s − a)^i with h_i the previous cubic's Taylor coefficients at a (eq. 5,
// re-expanded; eq. 6 scales by c). On the new heading through p0 the kept curve is the previous
// one exactly: the same z and dz/ds at e as the path in use, C1 at the join by construction.
bool NominalPathFitter::keep_previous(const Profile& pr,
                                      const Eigen::Vector2d& p0,
                                      double heading) {
  const spline::PiecewiseCubic& pc = previous_.curve;
  if (pc.empty()) return false;
  const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
  const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
  const double c = dir.dot(dprev);
  if (!(c > 0.5)) return false;
  const double d = (p0 - previous_.start_I.head<2>()).dot(dprev);
  const auto to_new = [&](double s_prev) { return (s_prev - d) / c; };
  const auto to_prev = [&](double s) { return d + c * s; };
  const double half = 0.5 * p_.step;
  double join = p_.keep_ahead;
  if (to_new(pc.s_end()) < join) return false;  // the path in use does not reach the join
  // A kept knot less than half a step below the join becomes the join (no sliver segments: at
  // 20 Hz e moves 2.25 cm between fits, and control refuses knots closer than min_knot_spacing).
  const double knot_below = to_new(pc.segment(pc.find(to_prev(join))).s0);
  if (join - knot_below < half) join = knot_below;
  const double begin = std::max(-p_.keep_behind, to_new(pc.s_begin()));
  if (!(join - begin >= half)) return false;
  // The map must agree with the path in use just beyond the join (the first observed point within
  // the blend, against the path in use at the same place), else the terrain there is news the
  // whole path should take: the clamp at e decides then (agrees_with_map).
  const double blend = std::max(p_.clamp_blend, half);
  for (int k = 0; k <= pr.points; ++k) {
    const double s = k * p_.step;
    if (s < join - 1e-9) continue;
    if (s >= join + blend - 1e-9) break;
    if (pr.kind[static_cast<std::size_t>(k)] != Source::kObserved) continue;
    const double z_prev = pc.evaluate(to_prev(s)).z;
    if (std::fabs(pr.zk[static_cast<std::size_t>(k)] - z_prev) > p_.clamp_tolerance) return false;
    break;
  }
  // Something to fit beyond the blend.
  bool beyond = false;
  for (std::size_t r = 0; r < pr.used && !beyond; ++r) beyond = pr.s[r] >= join + blend - 1e-9;
  if (!beyond) return false;
  std::size_t n = 0;
  for (std::size_t i = pc.find(to_prev(begin)); i < pc.size(); ++i) {
    const spline::Segment& g = pc.segment(i);
    const double a = std::max(begin, to_new(g.s0));
    if (a >= join - 1e-9) break;
    if (n == kept_.segs.size()) return false;
    const double w = to_prev(a) - g.s0;
    const double h0 = g.g0 + w * (g.g1 + w * (g.g2 + w * g.g3));
    const double h1 = g.g1 + w * (2.0 * g.g2 + 3.0 * w * g.g3);
    const double h2 = g.g2 + 3.0 * w * g.g3;
    kept_.segs[n++] = spline::Segment{a, h0, c * h1, c * c * h2, c * c * c * g.g3};
  }
  // A first segment cut to less than half a step (begin just before a knot) is left out.
  if (n >= 2 && kept_.segs[1].s0 - kept_.segs[0].s0 < half) {
    std::copy(kept_.segs.begin() + 1, kept_.segs.begin() + static_cast<std::ptrdiff_t>(n),
              kept_.segs.begin());
    --n;
  }
  if (n == 0) return false;
  const spline::Sample at_join = pc.evaluate(to_prev(join));
  kept_.n = n;
  kept_.join = join;
  kept_.z = at_join.z;
  kept_.dzds = c * at_join.dzds;
  return true;
}

// The kept segments, then the spline through (join, z) and the profile's points from the join's
// blend on: clamped to the kept z and dz/ds at the join (the paper's C1 constraint, §III.C, moved
// from s = 0 to the join), natural at the end; the blend leaves out the points in (join,
// join + clamp_blend) for the reason it does at e (no overshoot from a slope the next point
// disagrees with).
void NominalPathFitter::fit_kept(const Profile& pr,
                                 spline::PiecewiseCubic& curve,
                                 char (&why)[kReasonSize]) const {
  std::array<double, kMaxPoints> s{};
  std::array<double, kMaxPoints> z{};
  std::size_t m = 0;
  s[m] = kept_.join;
  z[m++] = kept_.z;
  const double from = kept_.join + std::max(p_.clamp_blend, 0.5 * p_.step);
  for (std::size_t r = 0; r < pr.used && m < kMaxPoints; ++r) {
    if (pr.s[r] < from - 1e-9) continue;
    s[m] = pr.s[r];
    z[m++] = pr.z[r];
  }
  spline::FitOptions o;
  o.start = spline::StartCondition::kClamped;
  o.start_z = kept_.z;
  o.start_dzds = kept_.dzds;
  spline::PiecewiseCubic fitted;
  const spline::FitError e = spline::fit(std::span<const double>(s.data(), m),
                                         std::span<const double>(z.data(), m), o, fitted);
  if (e != spline::FitError::kNone) {
    std::snprintf(why, sizeof why, "fit beyond the join: %.*s",
                  static_cast<int>(spline::to_string(e).size()), spline::to_string(e).data());
    return;
  }
  if (kept_.n + fitted.size() > spline::PiecewiseCubic::kMaxSegments) {
    std::snprintf(why, sizeof why, "%zu kept + %zu fitted segments (> %zu)", kept_.n,
                  fitted.size(), spline::PiecewiseCubic::kMaxSegments);
    return;
  }
  std::array<spline::Segment, spline::PiecewiseCubic::kMaxSegments> all{};
  std::copy(kept_.segs.begin(), kept_.segs.begin() + static_cast<std::ptrdiff_t>(kept_.n), all.begin());
  for (std::size_t k = 0; k < fitted.size(); ++k) all[kept_.n + k] = fitted.segment(k);
  if (!curve.assign(all.data(), kept_.n + fitted.size(), fitted.s_end()))
    std::snprintf(why, sizeof why, "kept segments do not join the fit at %.3f m", kept_.join);
}

// Why the profile cannot make a path (the first reason that applies), or nothing.
void NominalPathFitter::check(const Profile& pr, double data_age, char (&why)[kReasonSize]) const {
  const double s_end = pr.end >= 0 ? pr.end * p_.step : 0.0;
  // The share observed counts within min_length (what the blade uses before the next path);
  // beyond it interpolated and held points only lower the confidence.
  int kept = 0, observed = 0;
  for (int k = 0; k <= pr.end && k * p_.step <= p_.min_length + 1e-9; ++k) {
    const Source src = pr.kind[static_cast<std::size_t>(k)];
    kept += src != Source::kNone ? 1 : 0;
    observed += src == Source::kObserved ? 1 : 0;
  }
  if (p_.max_data_age > 0.0 && std::isinf(data_age) && data_age > 0.0) {
    std::snprintf(why, sizeof why, "no lidar frame integrated yet");
  } else if (p_.max_data_age > 0.0 && data_age > p_.max_data_age) {
    std::snprintf(why, sizeof why, "newest lidar frame %.1f s old (> %.1f s)", data_age,
                  p_.max_data_age);
  } else if (pr.end < 0) {
    std::snprintf(why, sizeof why, "0 of %d points ahead observed", pr.points + 1);
  } else if (pr.lead > p_.max_gap + 1e-9) {
    std::snprintf(why, sizeof why, "nothing observed within %.1f m of the blade (> %.1f m)",
                  pr.lead, p_.max_gap);
  } else if (s_end < p_.min_length - 1e-9) {
    std::snprintf(why, sizeof why, "known only to %.1f m ahead (< %.1f m): %s %.1f m follows",
                  s_end, p_.min_length, pr.beyond_observed > 0 ? "a gap of" : "nothing observed in",
                  pr.gap_after);
  } else if (observed < p_.min_coverage * kept - 1e-9) {
    std::snprintf(why, sizeof why, "%d of %d points within %.1f m observed (< %.0f %%)", observed,
                  kept, p_.min_length, 100.0 * p_.min_coverage);
  } else if (pr.used < 3) {
    std::snprintf(why, sizeof why, "%zu points to fit", pr.used);
  }
}

// The C2 spline through the profile: clamped at s = 0 to `start`, natural otherwise.
void NominalPathFitter::fit_curve(const Profile& pr,
                                  const std::optional<spline::Sample>& start,
                                  spline::PiecewiseCubic& curve,
                                  char (&why)[kReasonSize]) const {
  spline::FitOptions o;
  if (start) {
    o.start = spline::StartCondition::kClamped;
    o.start_z = start->z;
    o.start_dzds = start->dzds;
  }
  const spline::FitError e = spline::fit(std::span<const double>(pr.s.data(), pr.used),
                                         std::span<const double>(pr.z.data(), pr.used), o, curve);
  if (e != spline::FitError::kNone) {
    std::snprintf(why, sizeof why, "fit: %.*s", static_cast<int>(spline::to_string(e).size()),
                  spline::to_string(e).data());
  }
}

}  // namespace dozer::mapping
