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
