#include "dozer/spline/fit.hpp"

#include <array>
#include <cmath>

namespace dozer::spline {

bool PiecewiseCubic::assign(const Segment* segments, std::size_t n, double s_end) {
  n_ = 0;
  if (n == 0 || n > kMaxSegments || !std::isfinite(s_end)) return false;
  for (std::size_t k = 0; k < n; ++k) {
    const Segment& g = segments[k];
    if (!std::isfinite(g.s0) || !std::isfinite(g.g0) || !std::isfinite(g.g1) ||
        !std::isfinite(g.g2) || !std::isfinite(g.g3)) {
      return false;
    }
    if (k > 0 && !(g.s0 > segments[k - 1].s0)) return false;
  }
  if (!(s_end > segments[n - 1].s0)) return false;
  for (std::size_t k = 0; k < n; ++k) segs_[k] = segments[k];
  n_ = n;
  s_end_ = s_end;
  return true;
}

std::string_view to_string(FitError e) {
  switch (e) {
    case FitError::kNone: return "ok";
    case FitError::kTooFewPoints: return "too few points";
    case FitError::kTooManyPoints: return "too many points";
    case FitError::kSizeMismatch: return "s and z differ in length";
    case FitError::kNotIncreasing: return "s not strictly increasing";
    case FitError::kNotFinite: return "non-finite input";
  }
  return "?";
}

FitError fit(std::span<const double> s, std::span<const double> z, const FitOptions& o,
             PiecewiseCubic& out) {
  constexpr std::size_t kMaxPoints = PiecewiseCubic::kMaxSegments + 1;
  out.clear();
  if (s.size() != z.size()) return FitError::kSizeMismatch;
  const std::size_t np = s.size();
  if (np < 2 || (o.end == EndCondition::kNotAKnot && np < 3)) return FitError::kTooFewPoints;
  if (np > kMaxPoints) return FitError::kTooManyPoints;
  if (o.start == StartCondition::kClamped &&
      (!std::isfinite(o.start_z) || !std::isfinite(o.start_dzds))) {
    return FitError::kNotFinite;
  }
  std::array<double, kMaxPoints> zz{};
  std::array<double, kMaxPoints> h{};
  for (std::size_t i = 0; i < np; ++i) {
    if (!std::isfinite(s[i]) || !std::isfinite(z[i])) return FitError::kNotFinite;
    zz[i] = z[i];
    if (i > 0) {
      h[i - 1] = s[i] - s[i - 1];
      if (!(h[i - 1] > 0.0)) return FitError::kNotIncreasing;
    }
  }
  const bool clamped = o.start == StartCondition::kClamped;
  if (clamped) zz[0] = o.start_z;
  const std::size_t n = np - 1;  // intervals; unknowns M_0..M_n (second derivatives at knots)

  // Rows i = 0..n of a_i M_{i-1} + b_i M_i + c_i M_{i+1} = r_i.
  std::array<double, kMaxPoints> a{};
  std::array<double, kMaxPoints> b{};
  std::array<double, kMaxPoints> c{};
  std::array<double, kMaxPoints> r{};
  auto slope = [&](std::size_t i) { return (zz[i + 1] - zz[i]) / h[i]; };
  if (clamped) {  // z'(s_0) = d0:  2 h0 M0 + h0 M1 = 6 (slope0 - d0)
    b[0] = 2.0 * h[0];
    c[0] = h[0];
    r[0] = 6.0 * (slope(0) - o.start_dzds);
  } else {
    b[0] = 1.0;
  }
  for (std::size_t i = 1; i < n; ++i) {
    a[i] = h[i - 1];
    b[i] = 2.0 * (h[i - 1] + h[i]);
    c[i] = h[i];
    r[i] = 6.0 * (slope(i) - slope(i - 1));
  }
  const bool not_a_knot = o.end == EndCondition::kNotAKnot;  // implies n >= 2
  if (not_a_knot) {
    // M_n = M_{n-1} + (h_{n-1}/h_{n-2}) (M_{n-1} - M_{n-2}) substituted into row n-1; row n
    // then decouples and M_n is recovered after the solve.
    const double q = h[n - 1] / h[n - 2];
    a[n - 1] -= h[n - 1] * q;
    b[n - 1] += h[n - 1] * (1.0 + q);
    c[n - 1] = 0.0;
  }
  b[n] = 1.0;  // natural end, or placeholder for not-a-knot (recomputed below)
  a[n] = 0.0;
  r[n] = 0.0;

  // Thomas algorithm (diagonally dominant for these rows).
  for (std::size_t i = 1; i <= n; ++i) {
    const double w = a[i] / b[i - 1];
    b[i] -= w * c[i - 1];
    r[i] -= w * r[i - 1];
  }
  std::array<double, kMaxPoints> M{};
  M[n] = r[n] / b[n];
  for (std::size_t i = n; i-- > 0;) M[i] = (r[i] - c[i] * M[i + 1]) / b[i];
  if (not_a_knot) M[n] = M[n - 1] + (h[n - 1] / h[n - 2]) * (M[n - 1] - M[n - 2]);

  std::array<Segment, PiecewiseCubic::kMaxSegments> seg{};
  for (std::size_t i = 0; i < n; ++i) {
    seg[i].s0 = s[i];
    seg[i].g0 = zz[i];
    seg[i].g1 = slope(i) - h[i] * (2.0 * M[i] + M[i + 1]) / 6.0;
    seg[i].g2 = 0.5 * M[i];
    seg[i].g3 = (M[i + 1] - M[i]) / (6.0 * h[i]);
  }
  if (!out.assign(seg.data(), n, s[n])) return FitError::kNotFinite;
  return FitError::kNone;
}

}  // namespace dozer::spline
