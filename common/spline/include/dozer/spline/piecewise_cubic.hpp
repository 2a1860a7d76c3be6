// dozer::spline — a piecewise cubic curve z(s) along a path, as the nominal blade path z_G(s)
// of the paper's §III.C (eq. 5–6) is published in dozer_msgs::msg::NominalPath.segments.
//
// Segment k covers s0_k <= s < s0_{k+1} (the last one up to s_end) and reads
//   z(s) = g0 + g1 (s - s0) + g2 (s - s0)^2 + g3 (s - s0)^3          (eq. 5, shifted to its knot)
//   dz/ds = g1 + 2 g2 (s - s0) + 3 g3 (s - s0)^2                      (eq. 6)
// s [m] is the arc length from the path's start along its heading; z [m] is elevation in I.
//
// Outside [s0_0, s_end] the curve is extended linearly from the end value and gradient
// (d2z/ds2 = 0 there): the extension is C1 and bounded in slope, which is what a blade
// reference integrated through eq. 7 wants when it runs a little past either end.
// `Sample::extrapolated` tells a caller that cares.
//
// Storage is a fixed std::array of kMaxSegments (= NominalPath MAX_SEGMENTS): evaluation never
// allocates, locks or throws, so dozer-control calls it in its 5 ms loop.
#pragma once

#include <array>
#include <cstddef>

namespace dozer::spline {

struct Segment {
  double s0 = 0.0;  // [m] knot
  double g0 = 0.0;  // [m]
  double g1 = 0.0;  // [1]
  double g2 = 0.0;  // [1/m]
  double g3 = 0.0;  // [1/m^2]
};

struct Sample {
  double z = 0.0;       // [m]
  double dzds = 0.0;    // [1]
  double d2zds2 = 0.0;  // [1/m]
  bool extrapolated = false;  // s outside [s_begin(), s_end()]
};

class PiecewiseCubic {
 public:
  static constexpr std::size_t kMaxSegments = 256;

  PiecewiseCubic() = default;

  // Replaces the curve. Returns false (and leaves the curve empty) unless 1 <= n <=
  // kMaxSegments, the knots strictly increase and s_end > the last knot, all values finite.
  bool assign(const Segment* segments, std::size_t n, double s_end);
  void clear() { n_ = 0; }

  bool empty() const { return n_ == 0; }
  std::size_t size() const { return n_; }
  const Segment& segment(std::size_t k) const { return segs_[k]; }
  double s_begin() const { return n_ ? segs_[0].s0 : 0.0; }  // [m]
  double s_end() const { return s_end_; }                    // [m]

  // z, dz/ds, d2z/ds2 at s. An empty curve returns zeros with extrapolated = true.
  // Real-time safe: O(log n) binary search, no allocation.
  Sample evaluate(double s) const {
    if (n_ == 0) return Sample{0.0, 0.0, 0.0, true};
    if (s < segs_[0].s0) {
      const Segment& a = segs_[0];
      return Sample{a.g0 + a.g1 * (s - a.s0), a.g1, 0.0, true};
    }
    if (s > s_end_) {
      const Sample e = at(segs_[n_ - 1], s_end_);
      return Sample{e.z + e.dzds * (s - s_end_), e.dzds, 0.0, true};
    }
    return at(segs_[find(s)], s);
  }

  // Index of the segment that holds s (clamped to [0, size() - 1]).
  std::size_t find(double s) const {
    std::size_t lo = 0;
    std::size_t hi = n_;  // invariant: segs_[lo].s0 <= s (or lo == 0), answer in [lo, hi)
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      if (segs_[mid].s0 <= s) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return lo;
  }

 private:
  static Sample at(const Segment& g, double s) {
    const double d = s - g.s0;
    return Sample{g.g0 + d * (g.g1 + d * (g.g2 + d * g.g3)), g.g1 + d * (2.0 * g.g2 + 3.0 * d * g.g3),
                  2.0 * g.g2 + 6.0 * g.g3 * d, false};
  }

  std::array<Segment, kMaxSegments> segs_{};
  std::size_t n_ = 0;
  double s_end_ = 0.0;
};

}  // namespace dozer::spline
