#include "dozer/sim/models.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dozer::sim {

double traction_limit(double contact_area, double cohesion, double normal_load,
                      double friction_angle) {
  return contact_area * cohesion + std::max(0.0, normal_load) * std::tan(friction_angle);
}

double janosi_hanamoto_force(double slip, double f_max, double track_length, double k) {
  const double j = std::abs(slip) * track_length;
  const double f = f_max * (1.0 - std::exp(-j / k));
  return slip < 0.0 ? -f : f;
}

double janosi_hanamoto_slip(double force, double f_max, double track_length, double k) {
  if (force <= 0.0) return 0.0;
  const double f_full = janosi_hanamoto_force(1.0, f_max, track_length, k);
  if (force >= f_full) return 1.0;
  return -k / track_length * std::log(1.0 - force / f_max);
}

TrackSupport track_support(const double* x, const double* z, int n, double sinkage,
                           double sinkage_max) {
  // In units of one spring's stiffness: compression p_k = z_k + sinkage − (a + b·x_k), spring
  // force f(p) = p on (0, p_max], p_max + K·(p − p_max) beyond, weight W = n·sinkage acting at
  // x = 0 (so on level ground the line is the ground itself).
  constexpr double kStiff = 100.0;
  const double p_max = sinkage_max;
  const double nn = static_cast<double>(n);
  const double W = nn * sinkage;
  auto compression = [&](double a, double b, int k) { return z[k] + sinkage - (a + b * x[k]); };
  auto energy = [&](double a, double b) {
    double e = W * a;
    for (int k = 0; k < n; ++k) {
      const double p = compression(a, b, k);
      if (p <= 0.0) continue;
      e += p <= p_max ? 0.5 * p * p
                      : 0.5 * p_max * p_max + p_max * (p - p_max) +
                            0.5 * kStiff * (p - p_max) * (p - p_max);
    }
    return e;
  };
  // Every spring linear and in contact: Σp = W and Σx·p = 0, i.e. n·a + Σx·b = Σz and
  // Σx·a + Σx²·b = Σxz + sinkage·Σx (least squares when the samples are centred on x = 0).
  double sx = 0.0, sz = 0.0, sxx = 0.0, sxz = 0.0;
  for (int k = 0; k < n; ++k) {
    sx += x[k];
    sz += z[k];
    sxx += x[k] * x[k];
    sxz += x[k] * z[k];
  }
  const double r1 = sxz + sinkage * sx;
  const double det0 = nn * sxx - sx * sx;
  double a = (sz * sxx - sx * r1) / det0;
  double b = (nn * r1 - sx * sz) / det0;
  bool linear_contact = true;
  for (int k = 0; k < n && linear_contact; ++k) {
    const double p = compression(a, b, k);
    linear_contact = p > 0.0 && p <= p_max;
  }
  if (!linear_contact) {
    // Newton on the convex, piecewise-quadratic energy, steps capped and backtracked.
    for (int it = 0; it < 100; ++it) {
      double g0 = W, g1 = 0.0, h00 = 0.0, h01 = 0.0, h11 = 0.0;
      for (int k = 0; k < n; ++k) {
        const double p = compression(a, b, k);
        if (p <= 0.0) continue;
        const double f = p <= p_max ? p : p_max + kStiff * (p - p_max);
        const double df = p <= p_max ? 1.0 : kStiff;
        g0 -= f;
        g1 -= x[k] * f;
        h00 += df;
        h01 += df * x[k];
        h11 += df * x[k] * x[k];
      }
      // A little damping keeps the step defined with fewer than two contacts (no contact: the
      // line drops; one contact: it turns about it).
      const double mu = 1e-3;
      h00 += mu;
      h11 += mu;
      const double det = h00 * h11 - h01 * h01;
      double da = -(g0 * h11 - h01 * g1) / det;
      double db = -(h00 * g1 - h01 * g0) / det;
      const double cap = std::max(std::abs(da) / 0.2, std::abs(db) / 0.2);
      if (cap > 1.0) {
        da /= cap;
        db /= cap;
      }
      const double e0 = energy(a, b);
      double t = 1.0;
      while (t > 1e-6 && energy(a + t * da, b + t * db) > e0 + 0.25 * t * (g0 * da + g1 * db)) {
        t *= 0.5;
      }
      a += t * da;
      b += t * db;
      if (std::abs(t * da) < 1e-10 && std::abs(t * db) < 1e-10) break;
    }
  }
  TrackSupport out{a, b, 0};
  for (int k = 0; k < n; ++k) out.contacts += compression(a, b, k) > 0.0 ? 1 : 0;
  return out;
}

double slip_ratio(double v_ground, double v_track) {
  const double av = std::abs(v_ground);
  const double at = std::abs(v_track);
  if (av <= at) return at > 0.0 ? 1.0 - av / at : 0.0;
  return -1.0 + at / av;
}

double eq12_gain(const HstParams& hst, double wheel_radius) {
  return hst.gear_ratio * hst.relative_displacement * hst.max_displacement *
         hst.hydromech_efficiency / (2.0 * wheel_radius * std::numbers::pi);
}

double ValveModel::step_spool(double spool, double u_cmd, double dt, const ValveParams& v) {
  const double u = std::clamp(u_cmd, -1.0, 1.0);
  return u + (spool - u) * std::exp(-dt / v.lag);
}

double ValveModel::opening(double spool, const ValveParams& v) {
  const double a = std::abs(spool);
  if (a <= v.deadband) return 0.0;
  const double o = std::min(1.0, (a - v.deadband) / (1.0 - v.deadband));
  return spool < 0.0 ? -o : o;
}

double ValveModel::flow(double spool, const ValveParams& v) {
  const double q = v.rated_flow * opening(spool, v);
  return std::clamp(q, -v.max_flow, v.max_flow);
}

double ValveModel::cylinder_speed(double flow, const ValveParams& v) {
  const double n = static_cast<double>(v.cylinders);
  return flow > 0.0 ? -flow / (n * v.annulus_area) : -flow / (n * v.piston_area);
}

namespace {
Eigen::Vector2d rotate(double beta, const Eigen::Vector2d& r) {
  const double c = std::cos(beta);
  const double s = std::sin(beta);
  return {c * r.x() - s * r.y(), s * r.x() + c * r.y()};
}
Eigen::Vector2d rotate_dbeta(double beta, const Eigen::Vector2d& r) {
  const double c = std::cos(beta);
  const double s = std::sin(beta);
  return {-s * r.x() - c * r.y(), c * r.x() - s * r.y()};
}
}  // namespace

Eigen::Vector2d LiftLinkage::edge_V(double beta, const LinkageParams& l) {
  return l.p_VP + rotate(beta, l.r_PE);
}
Eigen::Vector2d LiftLinkage::edge_V_dbeta(double beta, const LinkageParams& l) {
  return rotate_dbeta(beta, l.r_PE);
}
double LiftLinkage::cylinder_length(double beta, const LinkageParams& l) {
  return (l.p_VP + rotate(beta, l.r_PD) - l.p_VC).norm();
}
double LiftLinkage::cylinder_length_dbeta(double beta, const LinkageParams& l) {
  const Eigen::Vector2d cd = l.p_VP + rotate(beta, l.r_PD) - l.p_VC;
  return cd.dot(rotate_dbeta(beta, l.r_PD)) / cd.norm();
}

}  // namespace dozer::sim
