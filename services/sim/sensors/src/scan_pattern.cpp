#include "dozer/sim/sensors/scan_pattern.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace dozer::sim::sensors {

Eigen::Vector3d beam_direction(double azimuth, double elevation) {
  const double c = std::cos(elevation);
  return {c * std::cos(azimuth), c * std::sin(azimuth), std::sin(elevation)};
}

ScanPatternParams spinning_pattern() {
  ScanPatternParams p;
  p.model = ScanModel::kSpinning;
  p.h_fov = 2.0 * 3.14159265358979323846;
  p.v_min = -0.392699081698724;  // -22.5°
  p.v_max = 0.392699081698724;
  p.lines = 1024;
  p.points_per_line = 128;
  p.frame_period = 0.1;
  p.interlace = 1;
  return p;
}

namespace {

// Columns of all channels at once, column-major, channels top down (scan_pattern.hpp).
std::vector<Beam> spinning_beams(const ScanPatternParams& p) {
  const int n = p.lines * p.points_per_line;
  const double dt = p.frame_period / p.lines;  // per column
  const double spacing = p.h_fov / p.lines;
  const double dv = (p.v_max - p.v_min) / (p.points_per_line - 1);
  std::vector<Beam> beams;
  beams.reserve(static_cast<std::size_t>(n));
  for (int col = 0; col < p.lines; ++col) {
    const double az = -0.5 * p.h_fov + (col + 0.5) * spacing;
    for (int ch = 0; ch < p.points_per_line; ++ch) {
      const double el = p.v_max - ch * dv;
      Beam b;
      b.d_s = beam_direction(az, el);
      b.azimuth = az;
      b.elevation = el;
      b.t = col * dt;
      beams.push_back(b);
    }
  }
  return beams;
}

}  // namespace

std::vector<Beam> make_scan_pattern(const ScanPatternParams& p, std::int64_t frame_index) {
  if (p.lines < 1 || p.points_per_line < 2 || p.interlace < 1) {
    throw std::invalid_argument("scan pattern: lines >= 1, points_per_line >= 2 and interlace >= 1 required, got " +
                                std::to_string(p.lines) + ", " + std::to_string(p.points_per_line) + ", " +
                                std::to_string(p.interlace));
  }
  if (!(p.frame_period > 0.0) || !(p.h_fov > 0.0) || !(p.v_max > p.v_min)) {
    throw std::invalid_argument("scan pattern: frame_period > 0, h_fov > 0 and v_max > v_min required");
  }
  if (p.model == ScanModel::kSpinning) return spinning_beams(p);
  const int n = p.lines * p.points_per_line;
  const double dt = p.frame_period / n;
  const double line_spacing = p.h_fov / p.lines;
  const double shift = static_cast<double>(frame_index % p.interlace) / p.interlace * line_spacing;
  // Azimuth sweeps from the right edge (-h_fov/2) to the left; the line centre sits half a
  // spacing in, so the first and last lines are symmetric about +x_s.
  const double az0 = -0.5 * p.h_fov + 0.5 * line_spacing + shift;
  const double dv = (p.v_max - p.v_min) / (p.points_per_line - 1);

  std::vector<Beam> beams;
  beams.reserve(static_cast<std::size_t>(n));
  for (int line = 0; line < p.lines; ++line) {
    for (int k = 0; k < p.points_per_line; ++k) {
      const int i = line * p.points_per_line + k;
      // Within a line the azimuth advances by one spacing in total (continuous slow axis),
      // centred on the line's nominal azimuth.
      const double frac = (static_cast<double>(k) + 0.5) / p.points_per_line - 0.5;
      double az = az0 + line * line_spacing + frac * line_spacing;
      // Wrap into the field for the interlace shift of the last line.
      if (az > 0.5 * p.h_fov) {
        az -= p.h_fov;
      }
      const int kv = (line % 2 == 0) ? k : p.points_per_line - 1 - k;  // up, then down
      const double el = p.v_min + kv * dv;
      Beam b;
      b.d_s = beam_direction(az, el);
      b.azimuth = az;
      b.elevation = el;
      b.t = i * dt;
      beams.push_back(b);
    }
  }
  return beams;
}

}  // namespace dozer::sim::sensors
