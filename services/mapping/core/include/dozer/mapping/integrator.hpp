// Per-frame lidar integration into the elevation map (DESIGN §6, paper §III.B):
//   NaN/Inf → range gate → self filter (boxes in V and in e) → adjacent-point outlier test in
//   scan order (neighbours the self filter took do not vouch for a point) → pose at the
//   point's own time → p_I = X_IS(t)·p_s with X_IS = X_IV(t)·X_VS →
//   elevation variance σ² (range/angle noise, calibration, pose covariance; docs/mapping.md) →
//   drop σ² > variance_max → points standing above an observed cell go to the obstacle list →
//   forgetfulness + Kalman fusion into the cell.
//
// Input is a plain view of the cloud in frame s (the lidar), in scan order, SoA: no DDS, no
// PCL, so the in-process simulation feeds it directly (adapters: pointcloud.hpp).
//
// Speed: per frame, X_IS is evaluated (slerp) at kKnots + 1 times across the frame's span;
// per point the pose is blended linearly between the two bracketing knots (an error below
// θ²/8 for a knot-to-knot rotation θ, < 1e-8 rad here). Scratch memory grows to the largest
// frame once; integrate() does not allocate afterwards (except when a tile is created).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <unordered_set>
#include <vector>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/params.hpp"
#include "dozer/mapping/pose_history.hpp"

namespace dozer::mapping {

// Verdict of an adapter that filtered the cloud before the core (the PCL path,
// services/mapping/pcl): per point, kept or the first filter that rejected it.
enum class Prefilter : std::uint8_t { kKeep = 0, kNotFinite = 1, kRange = 2, kSelf = 3 };

// One float32 field of a cloud, read where it lies: element i at data + i·stride bytes. A SoA
// vector is stride 4; a PointCloud2's byte buffer, read in place (cloud_msg.hpp view_msg), is
// its point_step. Unaligned reads are fine (memcpy, one load on x86-64 and arm64).
class FieldView {
 public:
  FieldView() = default;
  FieldView(std::span<const float> s)  // NOLINT(google-explicit-constructor): SoA callers
      : data_(reinterpret_cast<const unsigned char*>(s.data())), size_(s.size()), stride_(sizeof(float)) {}
  FieldView(const std::vector<float>& v) : FieldView(std::span<const float>(v)) {}  // NOLINT
  FieldView(const unsigned char* data, std::size_t size, std::size_t stride)
      : data_(data), size_(size), stride_(stride) {}
  [[gnu::always_inline]] float operator[](std::size_t i) const {
    float v;
    std::memcpy(&v, data_ + i * stride_, sizeof v);
    return v;
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t stride() const { return stride_; }  // [byte]
  const unsigned char* data() const { return data_; }

 private:
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t stride_ = sizeof(float);
};

struct CloudView {
  double stamp = 0.0;  // [s] frame time (the clock of PoseHistory)
  FieldView x;         // [m] in s
  FieldView y;
  FieldView z;
  FieldView t;         // [s] per-point offset from stamp; empty: all at stamp
  // Empty: the core runs its own NaN, range and self tests (the fast path). Otherwise one
  // Prefilter per point, and the core takes those three decisions from it; all points stay in
  // the view so the adjacent-point outlier test sees the same scan neighbours either way.
  std::span<const Prefilter> prefilter;
  std::size_t size() const { return x.size(); }
};

// Time span of the frame's point offsets [s] ({0, 0} without per-point times). From the frame's
// ends: the offsets of its first and last point with a finite time in storage order, the
// smaller as t_lo — for a spinning lidar, and any lidar whose points come in time order, the
// span of all its points, found with two reads and a sample of at most 2048 times instead of a
// pass over every time. If a sampled time lies outside ok_lo() .. ok_hi() (the span and one
// more on each side), the span of every finite time instead. The integrator poses points up to
// one span beyond the span by extrapolation and counts a point outside ok_lo .. ok_hi as not
// finite (docs/mapping.md "Per-point pipeline", step 5). middle(): stamp + (lo + hi)/2, where
// the integrator takes X_VE for the blade boxes.
struct FrameSpan {
  float t_lo = 0.0F;
  float t_hi = 0.0F;
  float ok_lo() const { return t_lo - (t_hi - t_lo); }
  float ok_hi() const { return t_hi + (t_hi - t_lo); }
  double middle(double stamp) const { return stamp + static_cast<double>(t_lo) + 0.5 * static_cast<double>(t_hi - t_lo); }
};
FrameSpan frame_span(const CloudView& cloud);

// Why points were not fused, counted per frame and in total.
struct PointCounters {
  std::uint64_t in = 0;
  std::uint64_t fused = 0;
  std::uint64_t not_finite = 0;
  std::uint64_t range = 0;
  std::uint64_t self = 0;
  std::uint64_t outlier = 0;
  std::uint64_t variance = 0;
  std::uint64_t obstacle = 0;   // routed to the obstacle layer instead of the map
  std::uint64_t gated = 0;      // above its cell beyond the fusion's outlier gate (ForgetParams)
  std::uint64_t no_pose = 0;    // no vehicle state covering the point's time
  std::uint64_t no_tile = 0;    // tile pool exhausted
  PointCounters& operator+=(const PointCounters& o);
};

// A point for the obstacle layer, in I, with the sensor origin it was seen from.
struct ObstaclePoint {
  Eigen::Vector3f p_I;
  bool above_ground;  // true: stands above the terrain (occupied); false: ground (clears its ray)
};

struct FrameResult {
  PointCounters counters;
  Eigen::Vector3d p_IS_I = Eigen::Vector3d::Zero();  // [m] sensor origin at the frame middle
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();  // [m] vehicle at the frame middle
  double t_first = 0.0;                              // [s] stamp + FrameSpan::t_lo (frame_span)
  double t_last = 0.0;                               // [s] stamp + FrameSpan::t_hi
  bool pose_ok = false;
  // Registration (RegistrationParams): whether the frame's poses were corrected, with how many
  // points, and the correction (δz [m], δrx, δry [rad] about V, in I).
  bool registered = false;
  int registration_points = 0;
  Eigen::Vector3d correction = Eigen::Vector3d::Zero();
};

class CloudIntegrator {
 public:
  static constexpr int kKnots = 8;

  explicit CloudIntegrator(const MappingParams& params);

  // Integrates one frame. `obstacles` (optional) receives above-ground points and every
  // clear_stride-th ground point within obstacle.max_range. Real-time-ish: no allocation once
  // the scratch has grown to the largest frame (and obstacles' capacity suffices).
  FrameResult integrate(const CloudView& cloud, const PoseHistory& history, ElevationMap& map,
                        std::vector<ObstaclePoint>* obstacles = nullptr);

  const PointCounters& totals() const { return totals_; }
  const Eigen::Isometry3d& X_VS() const { return X_VS_; }

  // Which per-point loop integrate() runs. kFast (the default): points in blocks of
  // kBlock, first the filters, the pose, the variance and the cell of each (its cache line
  // prefetched), then the cells fused in scan order. kReference: the original one-point-at-a-
  // time loop, kept as the specification the fast loop is tested against (integrator_test:
  // the same cells bit for bit, the same counters, the same obstacle list on random frames).
  enum class Loop { kFast, kReference };
  static constexpr std::size_t kBlock = 128;
  void set_loop(Loop l) { loop_ = l; }
  Loop loop() const { return loop_; }

 private:
  struct FramePoses;  // X_IS across the frame (integrator.cpp)

  // The frame's pose table; nothing when the history does not cover the frame's time span.
  std::optional<FramePoses> sample_poses(double stamp,
                                         const FrameSpan& fs,
                                         const PoseHistory& history) const;
  // The per-point pipeline of a frame whose poses are known: filters (counted in `c`), the
  // point in I, its variance, its cell, the obstacle test, fusion. Uses range_ (computed).
  void fuse_points(const CloudView& cloud,
                   const FramePoses& poses,
                   ElevationMap& map,
                   std::vector<ObstaclePoint>* obstacles,
                   PointCounters& c);
  void fuse_points_fast(const CloudView& cloud,
                        const FramePoses& poses,
                        ElevationMap& map,
                        std::vector<ObstaclePoint>* obstacles,
                        PointCounters& c);

  // Fits the registration's correction against the map and applies it to `poses` (the knots).
  void register_frame(const CloudView& cloud, FramePoses& poses, const ElevationMap& map, FrameResult& res);
  // Marks the cells the blade works at this frame (worked_*): never a registration reference.
  void mark_worked(const FramePoses& poses, double resolution);

  MappingParams p_;
  Eigen::Isometry3d X_VS_;
  std::unordered_set<std::uint64_t> worked_;  // cells the blade and its pile have been over (bounded: prune_worked)
  struct RegSample {
    float d, lx, ly, w;  // cell height − point height [m], lever arm from V in I [m], weight
  };
  std::vector<RegSample> reg_;  // scratch
  std::vector<float> reg_tmp_;  // scratch
  std::vector<float> range_;  // scratch of Loop::kReference: range per point, NaN when not finite (kFast takes ranges block by block)
  std::vector<std::uint64_t> clear_columns_;  // scratch: ObstacleParams::clear_cell columns of a frame
  std::uint64_t clear_tag_ = 0;               // frame tag in clear_columns_
  PointCounters totals_;
  Loop loop_ = Loop::kFast;
};


}  // namespace dozer::mapping
