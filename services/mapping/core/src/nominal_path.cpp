#include "dozer/mapping/nominal_path.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "dozer/spline/fit.hpp"

namespace dozer::mapping {
namespace {

double wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace

const NominalPath& NominalPathFitter::fit(const ElevationMap& map, double t,
                                          const Eigen::Vector3d& p_IE_I, double heading,
                                          bool obstacle_in_path, double newest_data_t) {
  constexpr std::size_t kMax = spline::PiecewiseCubic::kMaxSegments + 1;
  NominalPath out;
  out.t = t;
  out.seq = ++seq_;
  out.start_I = p_IE_I;
  out.heading = heading;
  out.obstacle = obstacle_in_path;
  const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d p0 = p_IE_I.head<2>();
  const int points = std::min<int>(static_cast<int>(std::lround(p_.d_L / p_.step)), static_cast<int>(kMax) - 1);
  const int half = (p_.neighbours - 1) / 2;
  const int need = (p_.neighbours + 1) / 2;
  const double res = map.resolution();
  const int lateral = static_cast<int>(std::floor(p_.lateral_half_width / res + 1e-9));
  const Eigen::Vector2d across(-dir.y(), dir.x());
  const float tm = map.has_time_origin() ? map.map_time(t) : 0.0F;

  std::array<double, kMax> s{};
  std::array<double, kMax> z{};
  std::size_t used = 0;
  int observed_points = 0;
  double var_sum = 0.0;
  int var_n = 0;
  double max_gap = 0.0;
  double last_s = 0.0;

  // Clamp to the previous path at this start?
  bool clamp = false;
  if (has_previous_ && t - previous_.t <= p_.clamp_max_age &&
      std::fabs(wrap(heading - previous_.heading)) <= p_.clamp_max_heading) {
    const Eigen::Vector2d dprev(std::cos(previous_.heading), std::sin(previous_.heading));
    const double s_prev = (p0 - previous_.start_I.head<2>()).dot(dprev);
    if (s_prev >= previous_.curve.s_begin() && s_prev <= previous_.curve.s_end()) {
      const spline::Sample v = previous_.curve.evaluate(s_prev);
      clamp = true;
      out.start_z = v.z;
      out.start_dzds = v.dzds;
    }
  }

  for (int k = 0; k <= points; ++k) {
    const double sk = k * p_.step;
    window_.clear();
    int along = 0;   // offsets along the motion with at least one observed cell across
    for (int j = -half; j <= half; ++j) {
      bool any = false;
      for (int l = -lateral; l <= lateral; ++l) {
        const Eigen::Vector2d q = p0 + (sk + j * res) * dir + (l * res) * across;
        const Cell* c = map.find_cell(index_of(q, res));
        if (c != nullptr && c->observed()) {
          window_.push_back({static_cast<double>(c->z),
                             static_cast<double>(ElevationMap::variance_at(*c, tm, map.forget()))});
          any = true;
        }
      }
      along += any ? 1 : 0;
    }
    // Mean of the window's cells, leaving out those farther than outlier_tolerance from its
    // median (with three or more cells; the median itself always stays).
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
        ++out.outlier_cells;
        continue;
      }
      zsum += w.z;
      vsum += w.variance;
      ++m;
    }
    const bool ok = along >= need;
    if (ok) {
      ++observed_points;
      var_sum += vsum / m;
      ++var_n;
      max_gap = std::max(max_gap, sk - last_s - p_.step);
      last_s = sk;
    }
    if (ok) {
      s[used] = sk;
      z[used] = zsum / m;
      ++used;
    }
  }
  max_gap = std::max(max_gap, points * p_.step - last_s);
  // The clamp holds only while the previous path agrees with the map at the new start (the
  // first observed point within clamp_blend): otherwise the junction would carry the previous
  // path's error forward, and the start is natural.
  if (clamp) {
    const double near = std::max(p_.clamp_blend, p_.step);
    const bool agrees = used > 0 && s[0] < near - 1e-9 && std::fabs(z[0] - out.start_z) <= p_.clamp_tolerance;
    if (!agrees) {
      clamp = false;
      out.start_z = 0.0;
      out.start_dzds = 0.0;
    }
  }
  if (clamp) {  // (0, start_z), then the points from clamp_blend on
    std::size_t w = 1;
    for (std::size_t r = 0; r < used; ++r) {
      if (s[r] < p_.clamp_blend - 1e-9 || s[r] <= 0.0) continue;
      s[w] = s[r];
      z[w] = z[r];
      ++w;
    }
    s[0] = 0.0;
    z[0] = out.start_z;
    used = w;
  }
  out.coverage = static_cast<double>(observed_points) / (points + 1);
  out.mean_variance = var_n > 0 ? var_sum / var_n : 0.0;

  char why[128] = "";
  const double data_age = t - newest_data_t;
  if (p_.max_data_age > 0.0 && std::isinf(data_age) && data_age > 0.0) {
    std::snprintf(why, sizeof why, "no lidar frame integrated yet");
  } else if (p_.max_data_age > 0.0 && data_age > p_.max_data_age) {
    std::snprintf(why, sizeof why, "newest lidar frame %.1f s old (> %.1f s)", data_age, p_.max_data_age);
  } else if (out.coverage < p_.min_coverage) {
    std::snprintf(why, sizeof why, "%d of %d points ahead observed (< %.0f %%)", observed_points,
                  points + 1, 100.0 * p_.min_coverage);
  } else if (max_gap > p_.max_gap + 1e-9) {
    std::snprintf(why, sizeof why, "gap of %.1f m without observed cells (> %.1f m)", max_gap, p_.max_gap);
  } else if (used < 3) {
    std::snprintf(why, sizeof why, "%zu points to fit", used);
  }
  if (why[0] == '\0') {
    spline::FitOptions o;
    if (clamp) {
      o.start = spline::StartCondition::kClamped;
      o.start_z = out.start_z;
      o.start_dzds = out.start_dzds;
    }
    const spline::FitError e = spline::fit(std::span<const double>(s.data(), used),
                                           std::span<const double>(z.data(), used), o, out.curve);
    if (e != spline::FitError::kNone) {
      std::snprintf(why, sizeof why, "fit: %.*s", static_cast<int>(spline::to_string(e).size()),
                    spline::to_string(e).data());
    }
  }
  out.valid = why[0] == '\0';
  out.invalid_reason = why;
  out.clamped = clamp && out.valid;
  if (out.valid && !clamp) {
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

}  // namespace dozer::mapping
