// Simulated Hokuyo YVT-35LX lidar on the cabin roof (mount X_VS: the machine description's
// mounts.lidar, the one the mapper uses), 20 Hz frames of 2590 points.
//
// Each beam of the scan pattern (scan_pattern.hpp) is cast at its own firing time with the
// plant state of the step that reached it, so a frame shows the machine's motion like the real
// sensor does. A beam leaves the optical centre p_IS_I along R_IS·d_s, perturbed by angle noise
// (the sensor still reports it at the nominal angle), and returns from the nearest of
//   terrain (Terrain::intersect_ray), blade plate, masts, push arms, pile faces
//   (machine_silhouette), the scene's objects present at the state's time (set_objects:
//   upright boxes and cylinders standing on the surface), or airborne dust in a box in front of
//   the blade;
// beyond range_max or into the sky it returns nothing (label kNone, coordinates NaN). The
// reported range is r_true + range_bias + N(0, sigma_range²); the point is that range along the
// nominal beam direction, in frame s. Dust: per frame a Poisson number of returns with mean
// dust_rate_hz · frame_period, on beams (chosen uniformly among those that cross the dust box at
// the frame start) at a uniform point of the beam's free path inside the box.
//
// Random numbers: the per-frame dust draw takes the lidar's stream (the Rng given); every
// per-beam draw (the two angle jitters, the range noise, the dust point) is counter-based
// (noise.hpp counter_normal / counter_uniform), keyed by the stream's first value and the counter
// (frame index · beams per frame + beam) · kDrawsPerBeam + draw, so a beam's noise depends on
// (seed, frame, beam) only, not on the order or the thread in which the beams are cast.
// Intensity [0, 1] (arbitrary units): reflectivity · |cos incidence| · min(1, (r_ref/r)²).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dozer/sim/machine.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/noise.hpp"
#include "dozer/sim/sensors/scan_pattern.hpp"
#include "dozer/sim/terrain.hpp"

namespace dozer::sim::sensors {

// Ground truth of what a point hit (for tests and evaluation only; the real sensor has none).
enum class LidarLabel : std::uint8_t { kNone = 0, kGround = 1, kBlade = 2, kMast = 3, kPushArm = 4, kPile = 5, kDust = 6, kObject = 7 };

struct LidarPoint {
  Eigen::Vector3f p_s = Eigen::Vector3f::Zero();  // [m] position in s (NaN without a return)
  float intensity = 0.0F;                         // [0, 1]
  float t = 0.0F;                                 // [s] since the frame start
  LidarLabel label = LidarLabel::kNone;
};

struct LidarFrame {
  double t0 = 0.0;               // [s] frame start (stamp of the cloud)
  std::int64_t index = 0;        // frame counter since start
  std::vector<LidarPoint> points;  // one per beam, in firing order (2590 for the YVT-35LX)
  int returns = 0;               // points with a return
};

// Box of airborne dust in front of the blade, in frame e (x ahead of the edge, z up the blade).
struct DustParams {
  double rate_hz = 100.0;        // [1/s] mean dust returns per second (0: none)
  double x_min = 0.3;            // [m] box extent ahead of the cutting edge, in e
  double x_max = 4.0;
  double z_min = 0.3;            // [m] above the cutting edge, in e
  double z_max = 2.5;
  double margin_y = 0.5;         // [m] beyond each end of the blade
};

struct LidarParams {
  ScanPatternParams pattern;
  double range_min = 0.3;        // [m]
  double range_max = 35.0;       // [m]
  double sigma_range = 0.015;    // [m] (YVT-35LX accuracy ±15 mm class)
  double range_bias = 0.0;       // [m]
  double sigma_angle = 0.0005;   // [rad] beam pointing jitter, per axis
  DustParams dust;
  double reflectivity_ground = 0.35;
  double reflectivity_blade = 0.6;
  double reflectivity_dust = 0.05;
  double intensity_range_ref = 5.0;  // [m]
  std::vector<Outage> outages;   // frames starting inside are not delivered
};

// The direction d(azimuth + d_azimuth, elevation + d_elevation) of a beam jittered by small
// angles [rad] from its unit direction d_s (frame s), to first order and normalized: d_s plus
// the two tangent steps, over its norm, with no trigonometric call. Its angle from the exact
// direction is O(d_azimuth² + d_elevation²): ≈ 1.4·10⁻⁶ rad at 5σ of sigma_angle = 0.5 mrad on
// both axes, 0.05 mm at 35 m (σ_range is 15 mm).
Eigen::Vector3d jittered(const Eigen::Vector3d& d_s, double d_azimuth, double d_elevation);

namespace detail {
// A ball that holds a shape, to skip the exact intersection of beams that miss it (lidar.cpp).
struct CullBall {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // [m] centre in I
  double r2 = 0.0;                              // [m²] squared radius
};
}  // namespace detail

class Lidar {
 public:
  // Throws std::invalid_argument on an invalid pattern or ranges. X_VS = machine.mounts.lidar.
  Lidar(const LidarParams& params, const MachineParams& machine, Rng rng);

  // The scene's objects (Scenario::objects, frame I); none by default. Not real-time: call
  // before stepping.
  void set_objects(std::vector<SceneObject> objects) { objects_ = std::move(objects); }

  // Casts the beams whose firing time fell due up to state.t. When a frame is complete, swaps
  // it into `out` and returns true (at most one frame per call; a later call catches up).
  bool step(const PlantState& state, const Terrain& terrain, LidarFrame& out);

  // What step() would return at plant time t, without casting (no state, terrain or random
  // draw): a second Lidar with the same params advanced this way tells the stepping thread in
  // which step the casting one completes a frame (sim::Runner's threaded lidar).
  bool step_schedule(double t);

  // A whole frame at one frozen state (tests, benchmarks): no motion within the frame.
  void generate_frame(const PlantState& state, const Terrain& terrain, double t0, LidarFrame& out);

  const Eigen::Isometry3d& X_VS() const { return X_VS_; }
  std::size_t points_per_frame() const { return beams_->size(); }

 private:
  // Where the beams of one step start, and what they may hit besides the terrain.
  using Ball = detail::CullBall;
  struct StepGeometry {
    Eigen::Isometry3d X_IS;
    MachineSilhouette sil;
    Eigen::Isometry3d X_IB;  // dust box
    Ball balls[7];           // bounding balls: blade, pile face, pile top, masts, arms
  };
  // state / terrain null: advance the schedule only.
  bool advance(double t, const PlantState* state, const Terrain* terrain, LidarFrame* out);
  void begin_frame(double t0, const PlantState* state);
  void cast_until(double t, const PlantState* state, const Terrain* terrain);
  static constexpr std::uint64_t kDrawsPerBeam = 4;  // azimuth, elevation, range, dust point
  LidarPoint cast(std::size_t i, bool dust, const StepGeometry& g, const Terrain& terrain,
                  double t) const;
  Eigen::Isometry3d dust_box(const PlantState& state, Eigen::Vector3d* half_extent) const;

  LidarParams params_;
  MachineParams machine_;
  Rng rng_;                   // per frame: the dust draw
  std::uint64_t noise_key_;  // per beam: key of the counter-based draws
  Eigen::Isometry3d X_VS_;
  RateClock clock_;
  std::vector<std::vector<Beam>> patterns_;  // one per interlace phase
  const std::vector<Beam>* beams_ = nullptr; // current frame's pattern (one of patterns_)
  std::vector<std::uint8_t> dust_;           // per beam: return dust this frame
  std::vector<std::size_t> candidates_;      // scratch for the dust draw
  Eigen::Vector3d dust_half_ = Eigen::Vector3d::Zero();
  std::vector<SceneObject> objects_;
  LidarFrame frame_;
  bool in_frame_ = false;
  bool deliver_ = true;
  std::size_t next_beam_ = 0;
  std::int64_t frame_count_ = 0;
};

}  // namespace dozer::sim::sensors
