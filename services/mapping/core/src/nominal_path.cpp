#include "dozer/mapping/nominal_path.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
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
  out.outlier_cells = profile.outlier_cells;
  if (start && !agrees_with_map(profile, start->z)) start.reset();
  if (start) {
    out.start_z = start->z;
    out.start_dzds = start->dzds;
    clamp_start(profile, start->z);
  }
  out.coverage = static_cast<double>(profile.observed) / (profile.points + 1);
  out.mean_variance = profile.observed > 0 ? profile.var_sum / profile.observed : 0.0;

  char why[kReasonSize] = "";
  check(profile, out.coverage, t - newest_data_t, why);
  if (why[0] == '\0') fit_curve(profile, start, out.curve, why);
  out.valid = why[0] == '\0';
  out.invalid_reason = why;
  out.clamped = start.has_value() && out.valid;
  if (out.valid && !start) {
    const spline::Sample v = out.curve.evaluate(0.0);
    out.start_z = v.z;
    out.start_dzds = v.dzds;
  }
  const double vr = p_.variance_ref;
  out.confidence = out.valid && !obstacle_in_path
                       ? static_cast<float>(out.coverage * vr / (vr + out.mean_variance))
                       : 0.0F;
  path_ = std::move(out);
  if (path_.valid) {
    previous_ = path_;
    has_previous_ = true;
  }
  return path_;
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
  double last_s = 0.0;
  for (int k = 0; k <= pr.points; ++k) {
    const double sk = k * p_.step;
    const WindowMean w = window_mean(map, p0, dir, sk, tm);
    pr.outlier_cells += w.outliers;
    if (!w.enough) continue;
    ++pr.observed;
    pr.var_sum += w.variance;
    pr.max_gap = std::max(pr.max_gap, sk - last_s - p_.step);
    last_s = sk;
    pr.s[pr.used] = sk;
    pr.z[pr.used] = w.z;
    ++pr.used;
  }
  pr.max_gap = std::max(pr.max_gap, pr.points * p_.step - last_s);
  return pr;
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
  const int need = (p_.neighbours + 1) / 2;
  const double res = map.resolution();
  const int lateral = static_cast<int>(std::floor(p_.lateral_half_width / res + 1e-9));
  const Eigen::Vector2d across(-dir.y(), dir.x());
  window_.clear();
  int along = 0;  // offsets along the motion with at least one observed cell across
  for (int j = -half; j <= half; ++j) {
    bool any = false;
    for (int l = -lateral; l <= lateral; ++l) {
      const Eigen::Vector2d q = p0 + (s + j * res) * dir + (l * res) * across;
      const Cell* c = map.find_cell(index_of(q, res));
      if (c != nullptr && c->observed()) {
        window_.push_back({static_cast<double>(c->z),
                           static_cast<double>(ElevationMap::variance_at(*c, tm, map.forget()))});
        any = true;
      }
    }
    along += any ? 1 : 0;
  }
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
  for (const WindowCell& w : window_) {
    if (robust && std::fabs(w.z - median) > p_.outlier_tolerance) {
      ++mean.outliers;
      continue;
    }
    zsum += w.z;
    vsum += w.variance;
    ++m;
  }
  mean.enough = along >= need;
  if (mean.enough) {
    mean.z = zsum / m;
    mean.variance = vsum / m;
  }
  return mean;
}

// The clamp holds only while the previous path agrees with the map at the new start (the first
// observed point within clamp_blend): otherwise the junction would carry the previous path's
// error forward, and the start is natural.
bool NominalPathFitter::agrees_with_map(const Profile& pr, double start_z) const {
  const double near = std::max(p_.clamp_blend, p_.step);
  return pr.used > 0 && pr.s[0] < near - 1e-9 && std::fabs(pr.z[0] - start_z) <= p_.clamp_tolerance;
}

// A clamped start: (0, start_z), then the points from clamp_blend on.
void NominalPathFitter::clamp_start(Profile& pr, double start_z) const {
  std::size_t w = 1;
  for (std::size_t r = 0; r < pr.used; ++r) {
    if (pr.s[r] < p_.clamp_blend - 1e-9 || pr.s[r] <= 0.0) continue;
    pr.s[w] = pr.s[r];
    pr.z[w] = pr.z[r];
    ++w;
  }
  pr.s[0] = 0.0;
  pr.z[0] = start_z;
  pr.used = w;
}

// Why the profile cannot make a path (the first reason that applies), or nothing.
void NominalPathFitter::check(const Profile& pr,
                              double coverage,
                              double data_age,
                              char (&why)[kReasonSize]) const {
  if (p_.max_data_age > 0.0 && std::isinf(data_age) && data_age > 0.0) {
    std::snprintf(why, sizeof why, "no lidar frame integrated yet");
  } else if (p_.max_data_age > 0.0 && data_age > p_.max_data_age) {
    std::snprintf(why, sizeof why, "newest lidar frame %.1f s old (> %.1f s)", data_age,
                  p_.max_data_age);
  } else if (coverage < p_.min_coverage) {
    std::snprintf(why, sizeof why, "%d of %d points ahead observed (< %.0f %%)", pr.observed,
                  pr.points + 1, 100.0 * p_.min_coverage);
  } else if (pr.max_gap > p_.max_gap + 1e-9) {
    std::snprintf(why, sizeof why, "gap of %.1f m without observed cells (> %.1f m)", pr.max_gap,
                  p_.max_gap);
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
