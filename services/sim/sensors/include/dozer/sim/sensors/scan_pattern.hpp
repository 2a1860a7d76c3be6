// Beam directions and firing times of the simulated lidar, in the lidar frame s (x forward,
// y left, z up, origin at the optical centre). Two scan models (ScanModel):
//
// kZigzag — a Hokuyo YVT-35LX-like 3D scanner (the default). The YVT-35LX covers 210° horizontally × 40° vertically with 2590 points per frame at 20 Hz
// (interlace off). We model it as a fast vertical sweep (a triangle wave in elevation: up,
// down, up, ...) carried slowly across the horizontal field, so a frame is `lines` nearly
// vertical zig-zag scan lines of `points_per_line` points, 37 × 70 = 2590 by default. Points
// fire at a uniform rate over the frame period; the azimuth advances continuously, so each
// line is slightly slanted. With interlace n > 1, frame k shifts every line by (k mod n)/n of
// the line spacing, so n consecutive frames fill the gaps (the sensor's interlace mode).
//
// kSpinning — a multi-beam spinning lidar (Ouster OS1-128 class: 128 channels × 1024 columns
// per revolution at 10 Hz, 360° × 45°, 1.31 M points/s). `lines` is then the number of columns
// (azimuth steps per revolution) and `points_per_line` the number of channels, at elevations
// spaced evenly from v_max down to v_min. All channels of a column fire at the column's time
// (columns at a uniform rate over the frame); the azimuth of column c is
// −h_fov/2 + (c + ½)·h_fov/lines, so with h_fov = 360° a frame starts behind the sensor and
// looks forward (+x_s) at its middle. Firing order is column-major (channel 0..n−1 within a
// column, top down): neighbours in the cloud are vertically adjacent beams, which is what
// the mapper's adjacent-point outlier test compares. spinning_pattern() gives the defaults.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace dozer::sim::sensors {

enum class ScanModel : std::uint8_t { kZigzag, kSpinning };

struct ScanPatternParams {
  ScanModel model = ScanModel::kZigzag;
  double h_fov = 3.66519142918809;   // [rad] horizontal field of view (210°), centred on +x_s
  double v_min = -0.349065850398866; // [rad] lowest elevation (-20°)
  double v_max = 0.349065850398866;  // [rad] highest elevation (+20°); v_max - v_min = 40°
  int lines = 37;                    // vertical scan lines per frame
  int points_per_line = 70;          // points per line; lines × points_per_line per frame
  double frame_period = 0.05;        // [s] (20 Hz)
  int interlace = 1;                 // frames per interlace cycle (1: off; kZigzag only)
};

// The kSpinning defaults: 1024 columns × 128 channels, 360° × 45° (±22.5°), 10 Hz.
ScanPatternParams spinning_pattern();

struct Beam {
  Eigen::Vector3d d_s = Eigen::Vector3d::UnitX();  // unit direction in s
  double azimuth = 0.0;    // [rad] about z_s, 0 along +x_s, positive to the left
  double elevation = 0.0;  // [rad] above the x_s–y_s plane
  double t = 0.0;          // [s] firing time relative to the frame start, in [0, frame_period)
};

// Azimuth [rad] and elevation [rad] to a unit direction in s.
Eigen::Vector3d beam_direction(double azimuth, double elevation);

// The beams of frame number frame_index (only frame_index mod interlace matters), in firing
// order. Throws std::invalid_argument on a non-positive size, period or field of view.
std::vector<Beam> make_scan_pattern(const ScanPatternParams& params, std::int64_t frame_index = 0);

}  // namespace dozer::sim::sensors
