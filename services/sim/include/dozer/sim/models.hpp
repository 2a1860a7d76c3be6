// The plant's component models as plain functions, so each can be tested by itself.
// SI units; equations and sources in docs/simulator.md.
#pragma once

#include "dozer/sim/machine.hpp"

#include <Eigen/Core>

namespace dozer::sim {

// --- Traction -----------------------------------------------------------------------------
// Mohr–Coulomb shear strength of a track–soil contact: F_max = A·c + N·tan(phi) [N].
double traction_limit(double contact_area, double cohesion, double normal_load,
                      double friction_angle);
// Janosi–Hanamoto: F = F_max·(1 − exp(−j/K)) with shear displacement j = |s|·L; odd in s.
double janosi_hanamoto_force(double slip, double f_max, double track_length, double k);
// Inverse for 0 <= force: the slip that develops `force`; 1 (full slip) when
// force >= janosi_hanamoto_force(1, ...).
double janosi_hanamoto_slip(double force, double f_max, double track_length, double k);
// Slip ratio of eq. 15 from track ground speed v and sprocket surface speed r_w·ω_w.
double slip_ratio(double v_ground, double v_track);

// --- Body on the ground ---------------------------------------------------------------------
// The line z = height + slope·x on which one track rests, from ground heights z[k] sampled at
// x[k] along the track (x = 0 under the track's share of the weight, at its contact centre) [m].
// Each sample is a soil spring that only pushes (unilateral contact); all springs together
// sink `sinkage` under the weight, and a spring compressed beyond `sinkage_max` becomes 100×
// stiffer (the ground gives no more: a ledge's lip, a stone). The line minimises the springs'
// energy plus the weight's potential, so the forces balance the weight and its moment about
// x = 0. While every sample is in contact and within sinkage_max this is exactly the
// least-squares line through the samples; off a ledge or a crest the track rests on what
// carries it, and tips when the weight passes the lip. n in [2, kMaxTrackSamples]; the x
// need not be symmetric. No allocation.
struct TrackSupport {
  double height = 0.0;  // the line at x = 0 [m]
  double slope = 0.0;   // dz/dx [-]
  int contacts = 0;     // samples pressing on the ground [-]
};
inline constexpr int kMaxTrackSamples = 50;
TrackSupport track_support(const double* x, const double* z, int n, double sinkage,
                           double sinkage_max);

// --- HST (eq. 12) ------------------------------------------------------------------------
// k_12 = i_G·eps_m·V_g,m·eta_m,hm / (d_t·pi) [m²]: eq. 12 reads F = k_12·Δp_m.
double eq12_gain(const HstParams& hst, double wheel_radius);
inline double eq12_force(double dp_motor, const HstParams& hst, double wheel_radius) {
  return eq12_gain(hst, wheel_radius) * dp_motor;
}
inline double eq12_pressure(double force, const HstParams& hst, double wheel_radius) {
  return force / eq12_gain(hst, wheel_radius);
}

// --- Valve and cylinder --------------------------------------------------------------------
// Spool with first-order lag toward the command, a deadband (spool overlap) and flow saturation.
struct ValveModel {
  // Advances the spool toward u_cmd (clamped to [-1, 1]) over dt; returns the spool position.
  static double step_spool(double spool, double u_cmd, double dt, const ValveParams& v);
  // Normalised opening after the deadband: 0 inside it, ±1 at full spool.
  static double opening(double spool, const ValveParams& v);
  // Flow to the cylinders [m³/s] (> 0 raising): rated_flow·opening, saturated at max_flow.
  static double flow(double spool, const ValveParams& v);
  // Cylinder rod speed [m/s] from that flow: raising retracts through the annulus side,
  // lowering extends through the piston side (speed < 0 retracting).
  static double cylinder_speed(double flow, const ValveParams& v);
};

// --- Lift linkage --------------------------------------------------------------------------
// Planar (x, z in V) kinematics of the push arm as a function of the joint angle beta.
struct LiftLinkage {
  static Eigen::Vector2d edge_V(double beta, const LinkageParams& l);           // E (x, z) [m]
  static Eigen::Vector2d edge_V_dbeta(double beta, const LinkageParams& l);     // dE/dbeta [m]
  static double cylinder_length(double beta, const LinkageParams& l);           // |C D| [m]
  static double cylinder_length_dbeta(double beta, const LinkageParams& l);     // [m/rad]
};

}  // namespace dozer::sim
