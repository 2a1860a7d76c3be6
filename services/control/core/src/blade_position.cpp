#include "dozer/control/blade_position.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::control {
namespace {
Eigen::Vector2d rotate(double b, const Eigen::Vector2d& r) {
  const double c = std::cos(b), s = std::sin(b);
  return {c * r.x() - s * r.y(), s * r.x() + c * r.y()};
}
Eigen::Vector2d rotate_db(double b, const Eigen::Vector2d& r) {
  const double c = std::cos(b), s = std::sin(b);
  return {-s * r.x() - c * r.y(), c * r.x() - s * r.y()};
}
constexpr int kNewtonSteps = 6;
}  // namespace

Eigen::Vector3d LinkageModel::edge_V(double beta) const {
  const Eigen::Vector2d e = p_VP + rotate(beta, r_PE);
  return {e.x(), 0.0, e.y()};
}
Eigen::Vector3d LinkageModel::edge_V_dbeta(double beta) const {
  const Eigen::Vector2d d = rotate_db(beta, r_PE);
  return {d.x(), 0.0, d.y()};
}
double LinkageModel::cylinder_length(double beta) const {
  return (p_VP + rotate(beta, r_PD) - p_VC).norm();
}
double LinkageModel::cylinder_length_dbeta(double beta) const {
  const Eigen::Vector2d cd = p_VP + rotate(beta, r_PD) - p_VC;
  return cd.dot(rotate_db(beta, r_PD)) / cd.norm();
}
Eigen::Vector3d LinkageModel::edge_I(double beta, const Eigen::Quaterniond& q_IV,
                                     const Eigen::Vector3d& p_IV_I) const {
  return p_IV_I + q_IV * edge_V(beta);
}
double LinkageModel::dz_dbeta(double beta, const Eigen::Quaterniond& q_IV) const {
  return (q_IV * edge_V_dbeta(beta)).z();
}
double LinkageModel::beta_for_edge_z(double z_IE, const Eigen::Quaterniond& q_IV,
                                     const Eigen::Vector3d& p_IV_I, double beta_guess) const {
  double b = std::clamp(beta_guess, beta_min, beta_max);
  for (int i = 0; i < kNewtonSteps; ++i) {
    const double f = edge_I(b, q_IV, p_IV_I).z() - z_IE;
    const double d = dz_dbeta(b, q_IV);
    if (std::abs(d) < 1e-9) break;
    b = std::clamp(b - f / d, beta_min, beta_max);
  }
  return b;
}
double LinkageModel::beta_for_cylinder_length(double l, double beta_guess) const {
  double b = std::clamp(beta_guess, beta_min, beta_max);
  for (int i = 0; i < kNewtonSteps; ++i) {
    const double d = cylinder_length_dbeta(b);
    if (std::abs(d) < 1e-9) break;
    b = std::clamp(b - (cylinder_length(b) - l) / d, beta_min, beta_max);
  }
  return b;
}

double deadband_compensate(double o, double deadband, double zone) {
  o = std::clamp(o, -1.0, 1.0);
  const double a = std::abs(o);
  const double sign = o < 0.0 ? -1.0 : 1.0;
  if (a >= zone || zone <= 0.0) return sign * (deadband + (1.0 - deadband) * a);
  return o / zone * (deadband + (1.0 - deadband) * zone);
}

BladePositionController::BladePositionController(const LinkageModel& linkage, const ValveModel& valve,
                                                 const PositionControlParams& params)
    : linkage_(linkage), valve_(valve), p_(params) {}

void BladePositionController::reset() {
  integral_ = 0.0;
  spool_pred_ = 0.0;
  out_ = PositionControlOutput{};
}

const PositionControlOutput& BladePositionController::step(const PositionControlInput& in, double dt) {
  const Eigen::Vector3d e_V = linkage_.edge_V(in.beta);
  out_.z_edge = (in.p_IV_I + in.q_IV * e_V).z();
  out_.error = in.z_d - out_.z_edge;
  const double zdot_cmd = in.zdot_d + p_.k_p * out_.error + p_.k_i * integral_;
  // Vertical speed of the edge that the body's own motion produces (pitch compensation).
  double zdot_body = 0.0;
  if (p_.pitch_compensation) zdot_body = in.v_IV_I.z() + (in.q_IV * in.w_IV_V.cross(e_V)).z();
  const double J = linkage_.dz_dbeta(in.beta, in.q_IV);
  double beta_rate = std::abs(J) > 1e-6 ? (zdot_cmd - zdot_body) / J : 0.0;
  out_.at_limit = (beta_rate > 0.0 && in.beta >= linkage_.beta_max - p_.limit_margin) ||
                  (beta_rate < 0.0 && in.beta <= linkage_.beta_min + p_.limit_margin);
  if (out_.at_limit) beta_rate = 0.0;
  out_.beta_rate_cmd = beta_rate;

  // Cylinder speed → valve flow (u > 0: flow to the rod side, cylinders retract).
  const double ldot = linkage_.cylinder_length_dbeta(in.beta) * beta_rate;
  const double n = static_cast<double>(valve_.cylinders);
  const double flow = ldot < 0.0 ? -ldot * n * valve_.annulus_area : -ldot * n * valve_.piston_area;
  const double o_max = std::min(1.0, valve_.max_flow / valve_.rated_flow);
  const double o = flow / valve_.rated_flow;
  out_.opening = o;
  const double o_sat = std::clamp(o, -o_max, o_max);
  out_.saturated = o_sat != o || out_.at_limit;
  const double u_des = std::clamp(deadband_compensate(o_sat, valve_.deadband, p_.deadband_zone), -1.0, 1.0);
  out_.u_des = u_des;
  if (valve_.lag > 0.0 && p_.spool_lead > 0.0) {
    out_.u = std::clamp(u_des + p_.spool_lead * (u_des - spool_pred_), -1.0, 1.0);
    spool_pred_ = out_.u + (spool_pred_ - out_.u) * std::exp(-dt / valve_.lag);
  } else {
    out_.u = u_des;
  }

  // Anti-windup: integrate only when not saturated, or when the error unwinds the integral.
  const bool pushing = (out_.error > 0.0 && (o > 0.0 || out_.at_limit)) ||
                       (out_.error < 0.0 && (o < 0.0 || out_.at_limit));
  if (!(out_.saturated && pushing)) {
    integral_ = std::clamp(integral_ + out_.error * dt, -p_.integral_limit, p_.integral_limit);
  }
  return out_;
}

}  // namespace dozer::control
