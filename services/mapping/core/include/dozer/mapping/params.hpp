// Parameters of the mapping core, in SI units (config/mapping.yaml `mapping:`, docs/mapping.md
// lists each with its default and tuning advice). The machine's part — the lidar mount and the
// self-filter boxes — comes from the machine description (mapping::apply, machine_model.hpp).
#pragma once

#include <Eigen/Core>

#include "dozer/machine/machine.hpp"

#include <string>
#include <vector>

namespace dozer::mapping {

struct GridParams {
  double resolution = 0.2;       // [m/cell] (paper §III.B)
  int max_tiles = 256;           // tiles resident in memory (16 B · 4096 cells = 64 KiB each)
  double evict_distance = 60.0;  // [m] tiles whose centre is farther from V go to the store
};

// Forgetfulness (paper §III.B): before a cell is updated its variance grows by rate · Δt, Δt
// the time since its last update, but never above max(variance, variance_cap). The elevation
// itself is never changed by forgetting, so an unobserved cell keeps its estimate forever.
struct ForgetParams {
  double rate = 1e-4;          // [m²/s] variance growth
  double variance_cap = 0.01;  // [m²] forgetting stops here ((0.1 m)²)
  // Outlier gate of the fusion (ElevationMap::fuse_gated): a point above a cell observed at
  // least gate_min_count times by more than gate_sigma·√(P + σ²) is not fused; the cell's
  // variance grows by reject_inflation·(h − z)² instead, so one dust return is dropped and
  // lets the next ground return through, while a real change (soil moved) wins within a frame
  // or two. Points below the cell are always fused (a cut must show at once). gate_sigma 0: off.
  double gate_sigma = 3.0;
  int gate_min_count = 3;
  double reject_inflation = 0.1;
};

// Frame-to-map registration of the pose's height and tilt (docs/mapping.md "Registration").
// The localization's roll and pitch are uncertain by ~2 mrad (1σ; a horizontal accelerometer
// bias cannot be told from a tilt while driving straight), and the error is the same for every
// point of a frame and wanders over tens of seconds: ×range, it puts a whole frame's far ground
// centimetres low or high, and the forgetting lets such a frame override the cell it sees. Before
// the points are fused, a small correction (δz, δroll, δpitch about V, in I) is fitted by weighted
// least squares to the differences between the frame's points and the map's well-known cells
// (observed at least min_count times, stored variance ≤ max_cell_variance, last updated at least
// min_age before the frame, |difference| ≤
// max_residual, outside the strip the blade has worked), with the pose covariance as its prior,
// and applied to the frame's poses.
struct RegistrationParams {
  bool enabled = true;
  int min_count = 5;                  // a reference cell was fused at least this often
  double max_cell_variance = 4e-4;    // [m²] and its stored variance is at most this ((2 cm)²)
  double min_age = 2.0;               // [s] and it was last updated at least this long before the frame
                                      // (0: the frames fit to the cells the frames before them made, and a
                                      // small systematic difference is handed on and grows: ±4 mrad and
                                      // 2 cm within one multipass pass)
  double max_residual = 0.10;         // [m] a point this far from its cell's height is not used
  int min_points = 40;                // fewer usable points: the frame is not corrected
  int stride = 1;                     // every n-th point is tried
  int max_points = 4096;              // and at most this many per frame, evenly spread (0: no cap)
  double max_sigma = 3.0;             // a correction beyond this many pose σ (any axis) is not applied
  double worked_half_width = 2.6;     // [m] cells within this of the edge line (across), ...
  double worked_behind = 1.0;         // [m] from this far behind the edge ...
  double worked_ahead = 5.0;          // [m] to this far ahead (the pile) are worked ground: never a reference
  int max_worked_cells = 1000000;     // past this many worked cells remembered, ...
  double worked_keep = 100.0;         // [m] those farther than this from the edge are forgotten (bounded memory)
};

// Noise model of a point (Kolu et al. 2015, docs/mapping.md §Measurement variance).
struct NoiseParams {
  double sigma_range = 0.015;       // [m] lidar range noise
  double sigma_angle = 0.0005;      // [rad] lidar beam direction noise, per axis
  double sigma_calib_angle = 0.002; // [rad] uncertainty of the R_VS calibration, per axis
  Eigen::Vector3d sigma_calib_pos = Eigen::Vector3d::Constant(0.005);  // [m] of p_VS_V, per axis
  double variance_max = 0.0025;     // [m²] points with a larger elevation variance are dropped ((5 cm)²)
};

// An axis-aligned box [min, max] [m] in the frame its list names.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
};

struct FilterParams {
  double range_min = 0.5;   // [m] range gate
  double range_max = 30.0;  // [m]
  // Adjacent-point outlier rejection in scan order (paper §III.B): a point whose range differs
  // from both its neighbours' ranges, in the same direction, by more than
  // max(outlier_jump, outlier_jump_rel · r) is dropped (dust, rain, a bird).
  double outlier_jump = 0.3;      // [m]
  double outlier_jump_rel = 0.05; // [1]
  // Self filter: points inside any box are the machine (body, push arms, cab) or, for boxes_E,
  // the blade and its masts, which move with the lift (frame e from VehicleState.pose_IE).
  // The machine description's self_filter (mapping::apply), not keys of `mapping:`.
  std::vector<Box> boxes_V;
  std::vector<Box> boxes_E;
};

// Lidar mount X_VS (p_VS_V [m], Z-Y-X rpy_VS [rad], X_VS()): the machine description's
// mounts.lidar (mapping::apply, machine_model.hpp), not a key of `mapping:`.
using MountParams = machine::LidarMount;

struct ObstacleParams {
  bool enabled = true;
  double height_above_ground = 0.6;  // [m] points this far above an observed cell are obstacles,
                                     // not terrain (they go to the OctoMap, not the elevation map)
  double max_range = 15.0;           // [m] rays longer than this are not inserted
  double clear_stride = 4;           // every n-th ground point clears its ray (clear_cell = 0)
  // [m] > 0: instead of the stride, the first ground point of each clear_cell × clear_cell
  // column (in I) clears its ray, once per frame: a dense lidar's clearing rays downsampled to
  // a fixed spatial density (a 128-beam lidar puts tens of points in one 0.2 m cell near the
  // machine, whose rays are nearly the same). 0: off (every clear_stride-th ground point).
  double clear_cell = 0.0;
  double prob_hit = 0.6;
  double prob_miss = 0.4;
  double occupancy_threshold = 0.7;  // a voxel needs repeated hits (dust does not persist)
  double corridor_half_width = 2.0;  // [m] blade half width 1.6 m + margin
  double corridor_height = 3.0;      // [m] above the blade edge
  // [m] the obstacle signal to control starts this far ahead of e: nearer voxels are the blade's
  // own end plates and masts (points just outside the self filter's boxes_E); within 2 m ahead
  // and ±1.9 m the self filter hides everything anyway
  double corridor_start = 0.5;
  // Terrain, not obstacle (docs/mapping.md "Soil the machine moved"): a column of occupied voxels
  // whose top rises from a neighbouring column's surface (the map's cell, or a column already
  // taken as terrain) by at most terrain_slope · (the columns' distance) + terrain_step is a
  // surface soil can form, and is left out of the corridor report; columns are taken from the
  // observed ground outwards. A person or a machine (near-vertical faces ≥ height_above_ground
  // high) never qualifies. terrain_slope 0: off (every occupied voxel is an obstacle).
  double terrain_slope = 0.8;  // [m/m] ≥ tan(angle of repose) of loose soil (30–40°: 0.58–0.84)
  double terrain_step = 0.25;  // [m] one voxel (its centre vs the surface) plus the map's noise
};

// Nominal path (paper §III.C, eq. 5–6).
struct PathParams {
  double period = 1.0;             // [s] fit interval
  double d_L = 8.0;                // [m] length ahead of frame e
  double step = 0.2;               // [m] spacing of the fitted points (one cell)
  int neighbours = 13;             // N: cells averaged along the direction of motion per point (2.6 m)
  // [m] the window also spans ±this across the motion (cells whose centre offset ≤ it), so a
  // point is the mean of a strip of the blade's width instead of one line of cells: a sparse
  // scanner (the YVT-35LX's 70 columns) leaves lines of unobserved cells between its columns.
  // 0: the paper's single line.
  double lateral_half_width = 0.6;
  // [m] a window cell farther than this from the window's median elevation is left out of the
  // point's mean: a cell whose only return came from dust or a falling clod (first hit, so the
  // map's own gate had nothing to compare it with; with a sparse scanner it may never be hit
  // again) would otherwise lift the whole point, e.g. one cell at +1.9 m among 15 lifts it by
  // 12 cm and the feedforward cuts a hump into the load. 0: plain mean.
  double outlier_tolerance = 0.1;
  // [1] curved ground (docs/mapping.md "Curved ground"): > 0, a point moves from its window's
  // mean towards the centre value of the window's local quadratic (least squares through the
  // rows along the motion) as the quadratic's curvature rises from curvature_t to 2·curvature_t
  // standard errors (from the rows' residual scatter, at least the cells' variance): the mean of
  // N = 13 cells keeps 15 % of a 3 m wave's amplitude, the quadratic 86 %, while on flat ground
  // the mean stays. 0: the window mean (the paper's averaging).
  double curvature_t = 0.0;
  // Occlusion (docs/mapping.md "Occlusion"): of the points the path passes through within
  // min_length of e, at least this fraction must be observed (not interpolated or held); below:
  // invalid.
  double min_coverage = 0.6;
  // [m] an unobserved run between two known points up to this long is filled by a monotone cubic
  // between them; a longer one is held from the previous path or ends the path. Also the longest
  // stretch from e to the first known point (longer: invalid).
  double max_gap = 1.0;
  // [m] a path that ends (nothing known beyond) nearer than this to e is invalid: the blade
  // uses ∂z_G/∂s over its slope window around e for one period, ≈ 2 m at 0.7 m/s.
  double min_length = 3.0;
  double interpolated_weight = 0.5;  // [0, 1] an interpolated point's share in the confidence
  double held_weight = 0.5;          // [0, 1] a held point's share in the confidence
  // [m²] confidence = (observed + weighted interpolated and held points) / points ·
  // v_ref / (v_ref + mean variance)
  double variance_ref = 0.0025;
  // [s] previous path older than this: natural start, nothing held from it
  double clamp_max_age = 3.0;
  // [rad] heading change beyond which the start is natural and nothing is held
  double clamp_max_heading = 0.3;
  // [m] with a clamped start, points in (0, clamp_blend) are left out, so one cubic blends the
  // previous path's z and slope at s = 0 into the map data: an interpolating spline held to a
  // slope that disagrees with the next point 0.2 m away overshoots, and the next path, clamped
  // inside that overshoot, carries it along with the machine. 0: every point is used.
  double clamp_blend = 1.0;
  // [m] the blend's end stays where it is in the world while e travels up to this far into it;
  // only then does a fit start a new blend clamp_blend ahead (docs/performance.md "Path
  // latency"). Measured in travel, not per fit: at 20 Hz e moves 2.25 cm between fits, and a new
  // blend at every fit would keep e in the first centimetres of a blend that relaxes the clamped
  // slope towards the map's only over ~0.25 m of travel, so the slope lagged the 1 Hz one.
  // 0 (shipped): a new blend at every fit; above clamp_blend it counts as clamp_blend. 0.3 at
  // 20 Hz removed the lag on a static map but not the closed-loop loss (docs/performance.md).
  double clamp_blend_hold = 0.0;
  // [m] incremental refit (docs/mapping.md "Nominal path", docs/performance.md "Path latency"):
  // when the start may be clamped, the new path keeps the path in use unchanged (its segments,
  // re-based to the new start) from keep_behind behind e to the join keep_ahead ahead of it, and
  // only the part beyond the join is fitted from the map, clamped C1 to the path in use at the
  // join (paper §III.C: each new curve takes the previous curve's elevation and gradient where
  // they meet). With keep_ahead ≥ half of control's slope window plus the travel until the path
  // is in use, a handover changes nothing the blade's secant sees: no step to fade. The join
  // snaps to a kept knot less than step/2 below it, so kept knots stay ≥ step/2 apart.
  // 0 (off): the whole path is refitted, clamped at e.
  double keep_ahead = 0.0;
  // [m] how far behind e the kept part reaches (≥ half the slope window: the secant around e
  // looks back as far as ahead).
  double keep_behind = 1.5;
  // [m] the clamp is dropped (natural start) when the previous path's z at the new start differs
  // from the first observed point within clamp_blend by more than this; a held run is dropped
  // when the previous path differs by more than this from the observed point next to it
  double clamp_tolerance = 0.03;
  // Confirmation (docs/mapping.md "Confirmed paths", docs/performance.md "Path latency"): with
  // confirm_tolerance > 0, a valid fit whose z stays within confirm_tolerance of the path in use
  // everywhere from e to confirm_ahead ahead of it, with the same obstacle verdict, does not
  // replace the path in use while that path is younger than confirm_max_age: the path in use is
  // sent again unchanged (same fit time, start and curve, a new seq) as confirmed by the frames
  // the fit read. So at path.period 0.05 every frame is checked against the path in use within a
  // frame period, while the blade's path changes only when the map says it must (or once a
  // confirm_max_age), and control sees no handover for a confirmation. 0: off (every fit is sent).
  double confirm_tolerance = 0.0;  // [m]
  double confirm_ahead = 3.0;      // [m] from e along the heading
  double confirm_max_age = 1.0;    // [s] a path in use older than this is replaced by the fit
  // [s] the path is invalid when the newest lidar frame integrated is older than this at the fit
  // (a dead lidar leaves a map that no longer shows what the blade has moved). 0: not checked.
  double max_data_age = 1.0;
};

// The pose gate (docs/mapping.md "Pose gate"): which vehicle states may place lidar points.
// Only a state with localization LOC_OK (or LOC_DEAD_RECKONING, when dead_reckoning), a finite
// pose within max_position of the worksite origin, a finite covariance whose diagonal is within the bounds below and a stamp not ahead of
// the receiver's clock by more than max_future enters the pose history; the history never
// interpolates across a gap longer than max_gap (a stretch of refused states between two good
// ones places no point). Frame I: x, y horizontal, z up.
struct PoseParams {
  // Dead reckoning (no usable GNSS fix: lost, or RTK float, which dozer-control does not fuse)
  // keeps the height within centimetres for about ten seconds while the along-track position
  // σ grows by decimetres (forward speed is unobserved). Those states place points: a point's
  // height error is its own σ_z plus the slope times the horizontal error.
  bool dead_reckoning = true;
  double max_position_sigma = 1.0;   // [m] largest 1σ of x and y (√ of the covariance diagonal)
  double max_height_sigma = 0.05;    // [m] largest 1σ of z
  double max_attitude_sigma = 0.05;  // [rad] largest 1σ of rx, ry, rz
  double max_future = 0.5;           // [s] a stamp this far ahead of the receiver's clock is refused
  double max_gap = 0.25;             // [s] poses farther apart are not interpolated between
  // [m] largest |x|, |y|, |z| of the vehicle's and the blade edge's position in I. The map places
  // points in float (1 mm steps out to 16 km, 2 mm to 32 km) and indexes cells in int32: a pose
  // beyond any worksite (a forged or corrupt state) is refused, not fused.
  double max_position = 20000.0;
  // [m] largest distance of the blade edge from the vehicle's origin V (a dozer's blade is a few
  // metres ahead of V: 3.4 m on the DH13K): a state whose edge lies farther is refused.
  double max_edge_distance = 10.0;
};

struct MappingParams {
  PoseParams pose;
  GridParams grid;
  ForgetParams forget;
  RegistrationParams registration;
  NoiseParams noise;
  FilterParams filter;
  MountParams mount;
  ObstacleParams obstacle;
  PathParams path;
};

// Empty when valid, else "<key> = <value>: <what>" for the first violated constraint.
std::string validate(const MappingParams& p);

}  // namespace dozer::mapping
