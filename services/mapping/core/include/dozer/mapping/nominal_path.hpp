// Nominal blade path z_G(s) (paper §III.C, eq. 5–6), fitted every PathParams::period [s].
//
// From the blade edge e along the heading ψ (s = distance from e's xy, the paper's
// s = √((x_e − x_0)² + (y_e − y_0)²)), points every `step` up to d_L; each is the mean of the
// observed cells of the window centred on it (without cells beyond outlier_tolerance of the
// window median): N along the direction of motion, ±
// lateral_half_width across it (needs ⌈N/2⌉ of the N offsets along to hold an observed cell).
// With curvature_t > 0 a point moves from that mean towards the centre value of the window's local
// quadratic where the window's curvature is beyond its noise (docs/mapping.md "Curved ground").
// Points the lidar did not see (behind a crest, under the pile, beyond its reach) are handled
// explicitly (docs/mapping.md "Occlusion"): a run of at most max_gap between two known points is
// filled by a monotone cubic between them (never a crest or trough the data do not show); a
// longer or open-ended run takes the previous valid path's shape where it covers it (recent, about
// the same heading, level-matched to the adjacent observed point: "held"); what is left ends the
// path before it. A C2 cubic spline passes through the points (common/spline): clamped at s = 0
// to the previous path's z and dz/ds there when that path is recent and has about the same
// heading, natural otherwise; natural at the end (eq. 5; eq. 6 its slope). With a clamped start
// the points before the blend's end are left out (one cubic blends the previous path into the
// map); that end stays put in I while e travels clamp_blend_hold into it, so at any fit rate the
// blade passes through the blend as at 1 Hz (docs/performance.md "Path latency").
// Incremental refit (keep_ahead > 0): the path in use is kept unchanged from keep_behind behind e
// to a join keep_ahead ahead of it, and only the curve beyond is fitted, clamped C1 to the path in
// use at the join (its z and dz/ds there), with the blend after the join; so the handover changes
// nothing around the blade while each fit brings the map's newest frames in beyond the join.
// Falls back to the clamped start at e when the path in use does not reach the join, disagrees
// with the map there (clamp_tolerance), or too little data lies beyond it.
// Confirmation (confirm_tolerance > 0): a valid fit that agrees with the path in use within
// confirm_tolerance from e to confirm_ahead (same obstacle verdict, that path younger than
// confirm_max_age) returns the path in use unchanged, marked confirmed, with a new seq; the path
// in use stays the previous path. docs/mapping.md "Confirmed paths".
// Confidence = (observed + interpolated_weight·interpolated + held_weight·held) / points ·
// v_ref / (v_ref + mean cell variance), 0 with an obstacle in the blade's corridor. valid = false,
// with a reason, only when the path honestly has nothing: no known point within max_gap of e, a
// path shorter than min_length, or fewer than min_coverage of its points observed.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/spline/piecewise_cubic.hpp"

namespace dozer::mapping {

struct NominalPath {
  double t = 0.0;                                    // [s] fit time
  std::uint64_t seq = 0;
  Eigen::Vector3d start_I = Eigen::Vector3d::Zero(); // [m] e where s = 0
  double heading = 0.0;                              // [rad] yaw in I of the direction of s
  spline::PiecewiseCubic curve;                      // z_G(s) [m]
  bool clamped = false;                              // START_CLAMPED vs START_FREE
  double start_z = 0.0;                              // [m]
  double start_dzds = 0.0;                           // [1]
  // [m] a clamped start's blend reaches from s = 0 to the first point at or beyond this s; the
  // point start_I + blend_end · (cos, sin)(heading) stays fixed in I over the next fits while e
  // travels up to PathParams::clamp_blend_hold into the blend (0: natural start, no blend).
  double blend_end = 0.0;
  // [m] incremental refit: the curve on [first knot, keep_end] is the previous path's, re-based
  // to this start (s may be negative behind e); beyond it the fit, C1 at keep_end. 0: not kept.
  double keep_end = 0.0;
  double coverage = 0.0;                             // [0, 1] observed points / points to d_L
  int interpolated = 0;                              // points filled across a short gap
  int held = 0;                                      // points taken from the previous path
  double s_data_end = 0.0;  // [m] the last point the curve passes through (≤ d_L; beyond it the
                            // curve continues linearly and nothing is known)
  double mean_variance = 0.0;                        // [m²] of the cells used
  int outlier_cells = 0;  // window cells left out (beyond PathParams::outlier_tolerance of the median)
  float confidence = 0.0F;                           // [0, 1]
  bool obstacle = false;                             // something stands in the corridor
  // PathParams::confirm_tolerance > 0: this is the path in use sent again (its t, start and curve;
  // a new seq) because the fit at this call agreed with it (NominalPathFitter::fit).
  bool confirmed = false;
  bool valid = false;
  std::string invalid_reason;
};

// How the points' windows are gathered (the result is the same, docs/performance.md "Path
// latency"): kRows reads each line of cells across the motion once and shares it between the N
// windows that overlap on it (when `step` is a whole number of cells, as by default); kWindows
// reads every window's N × (2·lateral + 1) cells afresh (the reference, and any other step).
enum class WindowSampling : std::uint8_t { kRows, kWindows };

class NominalPathFitter {
 public:
  explicit NominalPathFitter(const PathParams& params,
                             WindowSampling sampling = WindowSampling::kRows)
      : p_(params), sampling_(sampling) {}

  // Fits a path at time t [s] (PoseHistory clock) from e at p_IE_I heading `heading`.
  // `obstacle_in_path` comes from the obstacle layer; `newest_data_t` [s, same clock] is the
  // stamp of the newest lidar frame in the map (invalid when older than max_data_age; −∞: no
  // frame yet, invalid; the default +∞: not checked). Keeps the result as the previous path (when valid) for the next clamp,
  // unless it is a confirmation of the previous path (then that path is returned, `confirmed`).
  const NominalPath& fit(const ElevationMap& map, double t, const Eigen::Vector3d& p_IE_I,
                         double heading, bool obstacle_in_path = false,
                         double newest_data_t = std::numeric_limits<double>::infinity());

  const NominalPath& last() const { return path_; }
  // Fits that confirmed the path in use instead of replacing it (confirm_tolerance > 0).
  std::uint64_t confirmed() const { return confirmed_; }
  void reset() { has_previous_ = false; }

 private:
  static constexpr std::size_t kMaxPoints = spline::PiecewiseCubic::kMaxSegments + 1;
  static constexpr std::size_t kReasonSize = 128;
  struct WindowCell {
    double z;         // [m]
    double variance;  // [m²] with forgetfulness at the fit's time
    int row = 0;      // offset along the motion from the point, in cells (−half..half)
  };
  // Where a point's elevation comes from.
  enum class Source : std::uint8_t { kNone, kObserved, kInterpolated, kHeld };
  // The points ahead: sampled at k·step (k = 0..points, `kind`/`zk`), then compacted into the
  // points the spline passes through (s, z, used).
  struct Profile {
    std::array<Source, kMaxPoints> kind{};  // per sampled point k
    std::array<double, kMaxPoints> zk{};    // [m] per sampled point k (kind != kNone)
    std::array<double, kMaxPoints> vk{};    // [m²] mean cell variance per observed point k
    std::array<double, kMaxPoints> s{};     // [m] along the heading from the start
    std::array<double, kMaxPoints> z{};     // [m]
    std::size_t used = 0;                   // points in s, z
    int points = 0;                         // points asked for: k = 0..points
    // Sampled, then (after fill_gaps) of the points kept up to the end:
    int observed = 0;                       // with enough observed cells
    int interpolated = 0;                   // filled across a gap ≤ max_gap
    int held = 0;                           // from the previous path
    int end = -1;                           // last sampled point kept (−1: none)
    double lead = 0.0;                      // [m] from s = 0 to the first known point
    double gap_after = 0.0;                 // [m] unknown run after the end (to the next observed)
    int beyond_observed = 0;                // observed points beyond the end
    double var_sum = 0.0;                   // [m²] sum of the observed points' mean cell variance
    int outlier_cells = 0;                  // window cells left out (outlier_tolerance)
  };
  // One point's window: the mean of its observed cells without the outliers.
  struct WindowMean {
    bool enough = false;    // ⌈N/2⌉ of the N offsets along hold an observed cell
    double z = 0.0;         // [m]
    double variance = 0.0;  // [m²]
    int outliers = 0;       // cells left out
  };

  // The steps of fit(), in order.
  std::optional<spline::Sample> previous_at(double t,
                                            const Eigen::Vector2d& p0,
                                            double heading) const;
  Profile sample_profile(const ElevationMap& map,
                         double t,
                         const Eigen::Vector2d& p0,
                         double heading);
  WindowMean window_mean(const ElevationMap& map,
                         const Eigen::Vector2d& p0,
                         const Eigen::Vector2d& dir,
                         double s,
                         float tm);
  // kRows: every row's observed cells once, then each point's window from its N rows.
  void sample_rows(const ElevationMap& map,
                   const Eigen::Vector2d& p0,
                   const Eigen::Vector2d& dir,
                   int cells_per_step,
                   float tm,
                   Profile& pr);
  // The mean of window_ (its cells, in window order) without its outliers; `along` offsets
  // along the motion held an observed cell.
  WindowMean window_stats(int along);
  // curvature_t > 0: the mean moved towards the centre value of the window's local quadratic as
  // far as the window's curvature is beyond its noise (from the rows' sums in row_sum_/row_count_).
  double curvature_corrected(double mean_z, double mean_variance, int cells) const;
  void fill_gaps(Profile& pr, double t, const Eigen::Vector2d& p0, double heading) const;
  bool agrees_with_map(const Profile& pr, double start_z) const;
  // The blend's end [m, s from p0] for a start clamped to the previous path: the previous
  // path's blend end while e is at most clamp_blend_hold into it, else clamp_blend.
  double blend_end(const Eigen::Vector2d& p0, double heading) const;
  void clamp_start(Profile& pr, double start_z, double blend_end) const;
  // Incremental refit: the previous path's segments on [−keep_behind, join] re-based to the new
  // start p0/heading into kept_, and its z, dz/ds at the join; false when it cannot be kept (see
  // the header comment), then the clamp at e applies.
  bool keep_previous(const Profile& pr, const Eigen::Vector2d& p0, double heading);
  // kept_ followed by the spline through the profile's points beyond the join's blend, clamped to
  // kept_'s z and dz/ds at the join (eq. 5–6, C1 there).
  void fit_kept(const Profile& pr, spline::PiecewiseCubic& curve, char (&why)[kReasonSize]) const;
  void check(const Profile& pr, double data_age, char (&why)[kReasonSize]) const;
  // Whether `fit` (valid, at time t) agrees with the previous path so that it is kept (the
  // confirmation rule above): |z_fit − z_previous| ≤ confirm_tolerance at every step from e to
  // confirm_ahead, both curves holding data there.
  bool confirms(const NominalPath& fit, double t) const;
  void fit_curve(const Profile& pr,
                 const std::optional<spline::Sample>& start,
                 spline::PiecewiseCubic& curve,
                 char (&why)[kReasonSize]) const;

  PathParams p_;
  WindowSampling sampling_;
  // Scratch for one point's window (grows to the window's size on the first fits, then reused).
  std::vector<WindowCell> window_;
  // curvature_t > 0 scratch: per row of the window (offset j along, index j + half) the sum and
  // count of its cells in the mean; rows are row_pitch_ [m] (the map's resolution) apart.
  std::vector<double> row_sum_;
  std::vector<int> row_count_;
  double row_pitch_ = 0.2;
  // kRows scratch: the observed cells of every row ahead, row r's in [row_begin_[r], row_begin_[r+1]).
  std::vector<WindowCell> row_cells_;
  std::vector<std::size_t> row_begin_;
  // The part of the previous path kept by keep_previous (re-based segments on [s0_0, join]).
  struct Kept {
    std::array<spline::Segment, spline::PiecewiseCubic::kMaxSegments> segs{};
    std::size_t n = 0;
    double join = 0.0;  // [m] s of the join
    double z = 0.0;     // [m] at the join
    double dzds = 0.0;  // [1] at the join
  };
  Kept kept_;
  NominalPath path_;
  NominalPath previous_;
  bool has_previous_ = false;
  std::uint64_t seq_ = 0;
  std::uint64_t confirmed_ = 0;
};

}  // namespace dozer::mapping
