// Synthetic lidar frames for the mapping tests: a YVT-35LX-like fan of beams (210° × 40°,
// scan lines of equal elevation in firing order) cast from the mount X_VS of a vehicle state
// onto a heightfield z = f(x, y) in I by ray marching + bisection.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "dozer/mapping/integrator.hpp"
#include "dozer/mapping/pose_history.hpp"

namespace dozer::mapping::test {

using Heightfield = std::function<double(double, double)>;

struct Frame {
  std::vector<float> x, y, z, t;
  CloudView view(double stamp) const { return CloudView{stamp, x, y, z, t, {}}; }
  void push(const Eigen::Vector3d& p_s, float time) {
    x.push_back(static_cast<float>(p_s.x()));
    y.push_back(static_cast<float>(p_s.y()));
    z.push_back(static_cast<float>(p_s.z()));
    t.push_back(time);
  }
};

// First hit of the ray o + t·d (unit d) with z = f(x, y), t in (0, max_range].
inline std::optional<double> cast(const Heightfield& f, const Eigen::Vector3d& o,
                                  const Eigen::Vector3d& d, double max_range) {
  const double step = 0.05;
  double t0 = 0.0;
  for (double t = step; t <= max_range; t += step) {
    const Eigen::Vector3d p = o + t * d;
    if (p.z() <= f(p.x(), p.y())) {
      double a = t0, b = t;
      for (int i = 0; i < 40; ++i) {
        const double m = 0.5 * (a + b);
        const Eigen::Vector3d q = o + m * d;
        (q.z() <= f(q.x(), q.y()) ? b : a) = m;
      }
      return 0.5 * (a + b);
    }
    t0 = t;
  }
  return std::nullopt;
}

// One frame: `lines` scan lines × `per_line` beams over azimuth ±105°, elevation 0..−40° in s,
// fired over 50 ms; the pose of each beam comes from `pose_at(t)`. sigma_range adds noise.
inline Frame scan(const Heightfield& f, const std::function<VehicleSample(double)>& pose_at,
                  const Eigen::Isometry3d& X_VS, double stamp, int lines = 37, int per_line = 70,
                  double sigma_range = 0.0, std::mt19937* rng = nullptr, double max_range = 30.0) {
  Frame fr;
  std::normal_distribution<double> noise(0.0, sigma_range);
  const int n = lines * per_line;
  for (int l = 0; l < lines; ++l) {
    const double el = -40.0 * std::numbers::pi / 180.0 * (l + 0.5) / lines;
    for (int b = 0; b < per_line; ++b) {
      const double az = (-105.0 + 210.0 * (b + 0.5) / per_line) * std::numbers::pi / 180.0;
      const int k = l * per_line + b;
      const auto time = static_cast<float>(0.05 * k / n);
      const Eigen::Vector3d d_s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Isometry3d X_IS = pose_at(stamp + static_cast<double>(time)).X_IV() * X_VS;
      const auto hit = cast(f, X_IS.translation(), X_IS.linear() * d_s, max_range);
      if (!hit) {
        const float nan = std::numeric_limits<float>::quiet_NaN();
        fr.x.push_back(nan);
        fr.y.push_back(nan);
        fr.z.push_back(nan);
        fr.t.push_back(time);
        continue;
      }
      const double r = *hit + (rng != nullptr && sigma_range > 0.0 ? noise(*rng) : 0.0);
      fr.push(r * d_s, time);
    }
  }
  return fr;
}

inline VehicleSample still(double t, const Eigen::Vector3d& p_IV, double yaw = 0.0) {
  VehicleSample s;
  s.t = t;
  s.p_IV_I = p_IV;
  s.q_IV = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  s.p_IE_I = p_IV + s.q_IV * Eigen::Vector3d(3.0, 0.0, -1.2);
  s.q_IE = s.q_IV;
  return s;
}

}  // namespace dozer::mapping::test
