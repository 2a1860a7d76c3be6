// Blade position control (paper §IV.D, [16]): kinematics of the lift linkage and a Cartesian
// elevation controller for the cutting-edge centre e.
//
// Linkage (planar, in the x–z plane of V; the machine description's dozer::machine::Linkage,
// config/machine/*.yaml `linkage:`, filled by control::apply): the push arm turns about pivot P by the lift joint angle β
// (β > 0 raises the edge); the edge E is fixed in the arm frame; the lift cylinders act between
// C (body) and D (arm).
//   p_VE(β) = p_VP + Rot(β) r_PE,   l(β) = ‖p_VP + Rot(β) r_PD − p_VC‖
//   z_IE = (p_IV_I + R_IV p_VE(β)).z
// Controller, every cycle:
//   ż_cmd = ż_d + k_p (z_d − z_IE) + k_i ∫(z_d − z_IE)                (feedforward + feedback)
//   β̇_cmd = (ż_cmd − v_z − (R_IV (w_IV_V × p_VE)).z) / (∂z_IE/∂β)     (differential IK with
//                                                                       body pitch/rate cancelled)
//   l̇ = (dl/dβ) β̇_cmd → valve flow → spool u_des with deadband compensation, saturation to
//   [−1, 1] (and the pump flow limit), anti-windup by conditional integration;
//   u = u_des + k_lead (u_des − ŝ), ŝ the spool predicted by its first-order lag (spool lead:
//   the deadband sits behind the lag, so a compensated command that changes sign would leave
//   the spool inside the deadband for tens of ms; measured, the loop limit-cycled at 1.1–1.3 Hz).
// Spool u > 0 raises the blade (cylinders retract: flow to the rod side). Units SI, angles rad.
// Real-time safe (no allocation, lock or exception); explicit dt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dozer/machine/machine.hpp"

namespace dozer::control {

// The machine's linkage (p_VP, r_PE, p_VC, r_PD [m], beta_min/max [rad]: machine.hpp) with its
// kinematics.
struct LinkageModel : machine::Linkage {
  Eigen::Vector3d edge_V(double beta) const;        // p_VE [m], y = 0 (edge centre)
  Eigen::Vector3d edge_V_dbeta(double beta) const;  // ∂p_VE/∂β [m/rad]
  double cylinder_length(double beta) const;        // l [m]
  double cylinder_length_dbeta(double beta) const;  // dl/dβ [m/rad]
  // Forward kinematics in I.
  Eigen::Vector3d edge_I(double beta, const Eigen::Quaterniond& q_IV, const Eigen::Vector3d& p_IV_I) const;
  // ∂z_IE/∂β [m/rad].
  double dz_dbeta(double beta, const Eigen::Quaterniond& q_IV) const;
  // Inverse kinematics: the β that puts the edge at elevation z_IE (Newton from `beta_guess`,
  // a fixed number of steps, clamped to the joint limits).
  double beta_for_edge_z(double z_IE, const Eigen::Quaterniond& q_IV, const Eigen::Vector3d& p_IV_I,
                         double beta_guess = 0.0) const;
  // Inverse of cylinder_length (Newton; clamped to the joint limits).
  double beta_for_cylinder_length(double l, double beta_guess = 0.0) const;
};

// The machine's valve and cylinders (deadband [-], lag [s], rated/max flow [m³/s], piston/annulus
// area [m²], cylinders: machine.hpp).
using ValveModel = machine::Valve;

struct PositionControlParams {
  double k_p = 1.0;             // position feedback [1/s]
  double k_i = 0.5;             // integral feedback [1/s²]
  double integral_limit = 0.05; // |∫e| clamp [m s]
  double deadband_zone = 0.02;  // opening below which the deadband jump is ramped in [-]
  double limit_margin = 0.005;  // [rad] stop commanding into a joint limit this close to it
  bool pitch_compensation = true;  // cancel body pitch rate and vertical speed
  // k_lead of the spool lead: u = u_des + k_lead (u_des − ŝ), ŝ the spool the valve's lag
  // predicts from the commands sent; 0: u = u_des. 1 moves the spool through the deadband about
  // twice as fast. The lead makes the command's sign flicker more, but the spool reverses the
  // oil flow less often (no limit cycle): 14 flow reversals per 10 m on gentle against 23 at
  // 0.5 and 35 without (docs/control.md).
  double spool_lead = 1.0;
  // Complementary filter of the lift joint angle used for the edge's kinematics (ControlStep):
  // per sample β̂ ← β̂ + β̇_meas·Δt + g·(β_meas − β̂ − β̇_meas·Δt). The encoder's white noise
  // (1.5 mrad ≈ 4.5 mm at the edge) drops by √(g/(2−g)) without lag (the rate carries the
  // motion). 1: the raw angle.
  double beta_filter_gain = 0.1;
};

struct PositionControlInput {
  double z_d = 0.0;      // [m] reference elevation of e in I
  double zdot_d = 0.0;   // [m/s] its rate (feedforward)
  double beta = 0.0;     // [rad] measured lift joint angle
  Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_IV_I = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d w_IV_V = Eigen::Vector3d::Zero();  // [rad/s]
};

struct PositionControlOutput {
  double u = 0.0;           // spool command [-1, 1], + raises
  double u_des = 0.0;       // the spool position wanted (before the spool lead) [-1, 1]
  double z_edge = 0.0;      // [m] measured edge elevation (FK)
  double error = 0.0;       // z_d − z_edge [m]
  double beta_rate_cmd = 0.0;   // [rad/s]
  double opening = 0.0;     // requested valve opening before deadband compensation [-]
  bool saturated = false;
  bool at_limit = false;    // commanded into a joint limit: held at 0
};

// Deadband compensation: opening o ∈ [−1, 1] → spool u. |o| ≥ zone: u = sign(o)(d + (1−d)|o|);
// below the zone a straight line through 0 (no chatter across the deadband).
double deadband_compensate(double opening, double deadband, double zone);

class BladePositionController {
 public:
  BladePositionController(const LinkageModel& linkage = {}, const ValveModel& valve = {},
                          const PositionControlParams& params = {});
  void reset();
  const PositionControlOutput& step(const PositionControlInput& in, double dt);
  const LinkageModel& linkage() const { return linkage_; }

 private:
  LinkageModel linkage_;
  ValveModel valve_;
  PositionControlParams p_;
  PositionControlOutput out_;
  double integral_ = 0.0;
  double spool_pred_ = 0.0;  // ŝ, the predicted spool position [-1, 1]
};

}  // namespace dozer::control
