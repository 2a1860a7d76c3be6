// The scenario's terrain profile and soil hardness along I x (docs/simulator.md §1, §3).
#include "dozer/sim/scenario.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::sim {
namespace {

constexpr double kPi = 3.141592653589793;

// Piecewise-constant gradients from profile_start; the last gradient continues.
double segments_height(const TerrainSpec& t, double x) {
  double z = t.z0;
  double xs = t.profile_start;
  double g = 0.0;
  if (x > xs) {
    for (const auto& seg : t.segments) {
      g = seg.gradient;
      const double run = std::min(x - xs, seg.length);
      z += g * run;
      xs += seg.length;
      if (x <= xs) return z;
    }
    z += g * (x - xs);
  }
  return z;
}

double bumps_height(const TerrainSpec& t, double x) {
  double z = 0.0;
  for (const auto& b : t.bumps) {
    const double u = (x - b.x) / b.length;
    if (std::abs(u) < 0.5) z += b.height * 0.5 * (1.0 + std::cos(2.0 * kPi * u));
  }
  return z;
}

// Raised-cosine envelope over a quarter wavelength at each end: e and de/dx are 0 at both ends,
// so A·e·sin(.) joins the ground outside with a continuous slope.
double waves_height(const TerrainSpec& t, double x) {
  double z = 0.0;
  for (const auto& w : t.waves) {
    if (x <= w.x_start || x >= w.x_end) continue;
    const double ramp = 0.25 * w.wavelength;
    const double u = std::min({(x - w.x_start) / ramp, (w.x_end - x) / ramp, 1.0});
    const double envelope = 0.5 * (1.0 - std::cos(kPi * u));
    z += w.amplitude * envelope * std::sin(2.0 * kPi * (x - w.x_start) / w.wavelength + w.phase);
  }
  return z;
}

double ledges_height(const TerrainSpec& t, double x) {
  double z = 0.0;
  for (const auto& l : t.ledges) {
    const double u = (x - (l.x - 0.5 * l.width)) / l.width;
    if (u >= 1.0) {
      z += l.height;
    } else if (u > 0.0) {
      z += l.height * 0.5 * (1.0 - std::cos(kPi * u));
    }
  }
  return z;
}

}  // namespace

double profile_height(const TerrainSpec& t, double x) {
  return segments_height(t, x) + bumps_height(t, x) + waves_height(t, x) + ledges_height(t, x);
}

double frozen_depth_at(const TerrainSpec& t, double x) {
  const auto& f = t.frozen_depth;
  if (f.empty()) return 1.0;
  if (x <= f.front().x) return f.front().depth;
  for (std::size_t i = 1; i < f.size(); ++i) {
    if (x <= f[i].x) {
      const double span = f[i].x - f[i - 1].x;
      const double a = span > 0.0 ? (x - f[i - 1].x) / span : 1.0;
      return f[i - 1].depth + a * (f[i].depth - f[i - 1].depth);
    }
  }
  return f.back().depth;
}

double soil_hardness_at(const std::vector<SoilZone>& zones, double x) {
  if (zones.empty()) return 1.0;
  if (x <= zones.front().x) return zones.front().hardness;
  for (std::size_t i = 1; i < zones.size(); ++i) {
    if (x <= zones[i].x) {
      const double a = (x - zones[i - 1].x) / (zones[i].x - zones[i - 1].x);
      return zones[i - 1].hardness + a * (zones[i].hardness - zones[i - 1].hardness);
    }
  }
  return zones.back().hardness;
}

}  // namespace dozer::sim
