// Tractive performance from the drive train (paper §IV.C): external load force from HST
// pressure (eq. 12), the load coefficient c_L = F_L / W_v, its adaptive EWMA filter (eq. 13–14)
// and the track slip ratios (eq. 15), low-passed.
//
// Inputs per cycle: HST pressures across the left/right travel motors Δp_m [Pa], track wheel
// speeds ω_w [rad/s] (sprocket, from rpm), and from the localization: velocity of V in V [m/s],
// bias-corrected angular rate in V [rad/s], â_ext (eq. 4) [m/s²].
// Real-time safe: no allocation, lock or exception; explicit dt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dozer/machine/machine.hpp"

namespace dozer::control {

// Drive-train parameters (eq. 12, 15); defaults match config/machine/dh13k.yaml.
// The machine values (defaults: dozer::machine's, set from the machine file by control::apply).
struct DriveParams {
  double gear_ratio = machine::Hst{}.gear_ratio;                        // i_G, motor to sprocket [-]
  double relative_displacement = machine::Hst{}.relative_displacement;  // ε_m [-]
  double max_displacement = machine::Hst{}.max_displacement;            // V_g,m [m³/rev]
  double hydromech_efficiency = machine::Hst{}.hydromech_efficiency;    // η_m,hm [-]
  double wheel_radius = machine::Track{}.wheel_radius;  // r_w [m]; d_t = 2 r_w
  double gauge = machine::Track{}.gauge;                // B, track centre distance [m]
  Eigen::Vector3d r_VT_V = machine::Track{}.p_VT_V();   // [m] IMU → middle of the track contact, centre line
  double track_length = machine::Track{}.length_on_ground;  // [m] contact length (grade prediction)
  double mass = machine::Body{}.mass;                   // [kg], W_v = mass · g
  double gravity = 9.81;               // [m/s²] (config key drive.gravity)
  double weight() const { return mass * gravity; }  // W_v [N]
};

// Eq. 13–14 parameters: α = κ_φ̇ κ_φ̈ κ_Δω κ_aext α_0, κ_i = u_thr,i / max(u_thr,i, |u_i|).
struct LoadFilterParams {
  double alpha0 = 0.02;              // nominal EWMA weight per 5 ms cycle [-]
  double thr_pitch_rate = 0.02;      // u_thr for φ̇ [rad/s]
  double thr_pitch_accel = 0.2;      // u_thr for φ̈ [rad/s²]
  double thr_track_diff = 0.5;       // u_thr for Δω = |ω_wL − ω_wR| [rad/s]
  double thr_a_ext = 0.3;            // u_thr for â_ext [m/s²]
  double pitch_accel_tau = 0.05;     // low-pass of the differentiated pitch rate [s]
};

struct SlipParams {
  // [s] first-order low-pass of the slip ratios. The EKF's ground speed carries ≈ 2 cm/s of
  // error at 0.2–1 Hz (GNSS 1.5 cm at 10 Hz against 0.03 m/s²/√Hz of accelerometer noise), ≈ 0.04
  // in slip at 0.45 m/s: 0.6 s halves it; a full-slip episode builds over seconds.
  double tau = 0.6;
  double min_wheel_speed = 0.05;  // below r_w |ω_w| [m/s] and |v| the slip is 0 (standing still)
  // [m/s] the ground speed is observed while its 1σ (TractionInput::speed_sigma) is at most
  // this. ControlStep gives +∞ while the filter dead-reckons (RTK float not fused, no fix: nothing
  // measures the speed, the accelerometer's bias error integrates into it and the track-speed
  // aiding stands in for it), else the EKF's own 1σ; then eq. 15 is not evaluated: the slip is
  // not measured, the low-passed slips decay to 0 and eq. 10 takes no slip term. With fixes the
  // EKF's 1σ is only a sanity bound: eq. 3–4's adaptation inflates the accelerometer noise while
  // the blade pushes hard, so the filter's 1σ can pass 0.05 m/s in full slip while the GNSS still
  // observes the speed (a 0.05 bound set the slip aside on uphill, ledge_up and periodic_3m and
  // doubled ledge_up's reactive-only FAULTs, 6 → 11 of 20).
  double max_speed_sigma = 0.25;
};

// Eq. 12: F_L = i_G ε_m V_g,m / (d_t π) Δp_m η_m,hm, per motor [N]; the machine's is the sum.
double eq12_force(double dp_m, const DriveParams& p);
// Eq. 14.
double eq14_kappa(double u, double u_thr);
// Eq. 15 for one track: ground speed v [m/s], wheel speed ω_w [rad/s].
double eq15_slip(double v, double omega_w, double wheel_radius);
// Track speed v_t = r_w (ω_L + ω_R) / 2 [m/s] of the sprockets [rad/s] (eq. 7; the contact
// centre's speed without slip).
inline double track_speed(double omega_left, double omega_right, double wheel_radius) {
  return wheel_radius * 0.5 * (omega_left + omega_right);
}

struct TractionInput {
  double dp_left = 0.0;       // [Pa] pressure across the left travel motor (+ drives forward)
  double dp_right = 0.0;      // [Pa]
  double omega_left = 0.0;    // [rad/s] left sprocket speed (+ forward)
  double omega_right = 0.0;   // [rad/s]
  Eigen::Vector3d v_V = Eigen::Vector3d::Zero();  // [m/s] velocity of V in V (from the EKF)
  Eigen::Vector3d w_V = Eigen::Vector3d::Zero();  // [rad/s] bias-corrected rate in V
  double a_ext = 0.0;         // [m/s²] eq. 4
  double speed_sigma = 0.0;   // [m/s] 1σ of v_V's forward component (SlipParams::max_speed_sigma)
};

struct TractionOutput {
  double force = 0.0;       // F_L [N]
  double c_L = 0.0;         // raw F_L / W_v [-]
  double c_L_filtered = 0.0;  // ĉ_L, eq. 13 EWMA [-]
  double alpha = 0.0;       // eq. 13 weight used this cycle [-]
  double slip_left = 0.0;   // eq. 15, low-passed [-]
  double slip_right = 0.0;
  bool slip_observed = true;     // the ground speed was observed this cycle (max_speed_sigma)
  double slip_rate_left = 0.0;   // [1/s] rate of the low-passed slip
  double slip_rate_right = 0.0;
  double v_track = 0.0;     // v_t = r_w (ω_L + ω_R) / 2 [m/s] (eq. 7)
  double pitch_accel = 0.0; // φ̈ used in eq. 13 [rad/s²]
};

class TractionEstimator {
 public:
  TractionEstimator(const DriveParams& drive = {}, const LoadFilterParams& filter = {},
                    const SlipParams& slip = {});
  // Seeds ĉ_L (e.g. with the raw value at engage).
  void reset(double c_L_filtered = 0.0);
  const TractionOutput& step(const TractionInput& in, double dt);
  const TractionOutput& output() const { return out_; }

 private:
  DriveParams drive_;
  LoadFilterParams filter_;
  SlipParams slip_;
  TractionOutput out_;
  bool first_ = true;
  double last_pitch_rate_ = 0.0;
};

}  // namespace dozer::control
