#include "dozer/sim/sensors/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace dozer::sim::sensors {

std::optional<RayHit> intersect(const Quad& q, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_min) {
  // Möller–Trumbore on the parallelogram: o + t d = corner + a u + b v.
  const Eigen::Vector3d pvec = d.cross(q.edge_v);
  const double det = q.edge_u.dot(pvec);
  const double area2 = q.edge_u.cross(q.edge_v).squaredNorm();
  if (area2 < 1e-12 || std::abs(det) < 1e-12) {
    return std::nullopt;
  }
  const double inv = 1.0 / det;
  const Eigen::Vector3d tvec = o - q.corner;
  const double a = tvec.dot(pvec) * inv;
  if (a < 0.0 || a > 1.0) {
    return std::nullopt;
  }
  const Eigen::Vector3d qvec = tvec.cross(q.edge_u);
  const double b = d.dot(qvec) * inv;
  if (b < 0.0 || b > 1.0) {
    return std::nullopt;
  }
  const double t = q.edge_v.dot(qvec) * inv;
  if (t <= t_min) {
    return std::nullopt;
  }
  return RayHit{t, q.edge_u.cross(q.edge_v).normalized()};
}

namespace {

// Smallest root t > t_min of |o + t d - c|² = r² (unit d).
std::optional<double> sphere_t(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& o,
                               const Eigen::Vector3d& d, double t_min) {
  const Eigen::Vector3d m = o - c;
  const double b = m.dot(d);
  const double cc = m.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0.0) {
    return std::nullopt;
  }
  const double s = std::sqrt(disc);
  if (-b - s > t_min) {
    return -b - s;
  }
  if (-b + s > t_min) {
    return -b + s;
  }
  return std::nullopt;
}

}  // namespace

std::optional<RayHit> intersect(const Capsule& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_min) {
  const Eigen::Vector3d ba = c.b - c.a;
  const double len2 = ba.squaredNorm();
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  if (len2 > 1e-18) {
    // Infinite cylinder around the axis, then keep hits between the end caps.
    const Eigen::Vector3d axis = ba / std::sqrt(len2);
    const Eigen::Vector3d m = o - c.a;
    const Eigen::Vector3d d_perp = d - d.dot(axis) * axis;
    const Eigen::Vector3d m_perp = m - m.dot(axis) * axis;
    const double qa = d_perp.squaredNorm();
    const double qb = m_perp.dot(d_perp);
    const double qc = m_perp.squaredNorm() - c.radius * c.radius;
    const double disc = qb * qb - qa * qc;
    if (qa > 1e-18 && disc >= 0.0) {
      const double s = std::sqrt(disc);
      for (const double t : {(-qb - s) / qa, (-qb + s) / qa}) {
        if (t <= t_min) {
          continue;
        }
        const double h = (m + t * d).dot(axis);
        if (h >= 0.0 && h * h <= len2 && t < best) {
          best = t;
          const Eigen::Vector3d p = m + t * d;
          best_n = (p - p.dot(axis) * axis).normalized();
        }
        break;  // the nearer valid root of the infinite cylinder decides
      }
    }
  }
  for (const Eigen::Vector3d* end : {&c.a, &c.b}) {
    if (auto t = sphere_t(*end, c.radius, o, d, t_min); t && *t < best) {
      best = *t;
      best_n = (o + *t * d - *end).normalized();
    }
  }
  if (!std::isfinite(best)) {
    return std::nullopt;
  }
  return RayHit{best, best_n};
}

std::optional<Interval> intersect_box(const Eigen::Isometry3d& X_IB, const Eigen::Vector3d& half_extent,
                                      const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  // Slab test in the box frame.
  const Eigen::Matrix3d R_BI = X_IB.linear().transpose();
  const Eigen::Vector3d o_B = R_BI * (o - X_IB.translation());
  const Eigen::Vector3d d_B = R_BI * d;
  double t0 = 0.0;
  double t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d_B[i]) < 1e-15) {
      if (std::abs(o_B[i]) > half_extent[i]) {
        return std::nullopt;
      }
      continue;
    }
    double ta = (-half_extent[i] - o_B[i]) / d_B[i];
    double tb = (half_extent[i] - o_B[i]) / d_B[i];
    if (ta > tb) {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) {
      return std::nullopt;
    }
  }
  return Interval{t0, t1};
}

}  // namespace dozer::sim::sensors
