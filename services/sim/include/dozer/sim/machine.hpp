// Parameters of the simulated machine (a 13–14 t hydrostatic crawler dozer, Shantui DH13K class).
// Frames: V is the vehicle body at the cabin IMU (x forward, y left, z up); e is the blade cutting
// edge centre. SI units. Defaults are estimates (config/machine/dh13k.yaml says which).
#pragma once

#include <Eigen/Core>

#include <string>

namespace dozer::sim {

struct BodyParams {
  double mass = 13500.0;          // operating mass [kg]
  double cg_height = 1.0;         // centre of gravity above the track contact plane [m]
  double yaw_inertia = 60000.0;   // about z through the CG [kg m²] (informational)
};

struct TrackParams {
  double length_on_ground = 2.5;  // L, idler to idler contact length [m]
  double width = 0.6;             // shoe width b [m]
  double gauge = 1.9;             // B, centre-to-centre of the tracks [m]
  double contact_centre_x_V = -0.3;  // x of the middle of the contact patch in V [m]
  double ground_z_V = -1.8;          // z of the contact plane in V [m] (V origin is above it)
  double wheel_radius = 0.33;     // r_w, sprocket pitch radius (eq. 15) [m]
  double speed_lag = 0.4;         // first-order lag of track speed to its command [s]
  double max_speed = 3.0;         // |track speed| limit [m/s]
  int samples_per_track = 5;      // terrain samples under each track for the body pose
  double suspension_frequency = 2.5;  // natural frequency of body settling on the ground [Hz]
  double suspension_damping = 0.8;    // damping ratio of that settling [-]
};

// Planar lift linkage in the x–z plane of V. The push arm turns about pivot P by the lift joint
// angle beta (beta > 0 raises the edge; the arm frame equals V at beta = 0). Two lift cylinders
// act between C (body) and D (arm); the edge E is fixed in the arm frame.
struct LinkageParams {
  Eigen::Vector2d p_VP{0.4, -1.4};    // pivot (x, z) in V [m]
  Eigen::Vector2d r_PE{2.95, -0.4};   // edge from pivot in the arm frame (x, z) [m]
  Eigen::Vector2d p_VC{1.4, -0.3};    // cylinder body anchor (x, z) in V [m]
  Eigen::Vector2d r_PD{2.7, 0.6};     // cylinder arm anchor from pivot in the arm frame [m]
  double arm_y = 1.05;                // |y| of the two push arms in V [m]
  double beta_min = -0.17;            // joint limits [rad]
  double beta_max = 0.38;
};

// Proportional valve and lift cylinders. Spool command u in [-1, 1], u > 0 raises the blade.
struct ValveParams {
  double deadband = 0.1;          // |spool| below this passes no flow [-]
  double lag = 0.08;              // spool first-order time constant [s]
  double rated_flow = 130.0 / 60000.0;  // valve flow at full spool, both cylinders [m³/s]
  double max_flow = 100.0 / 60000.0;    // pump flow limit (flow saturation) [m³/s]
  double piston_area = 6.36e-3;   // one cylinder, piston side [m²]
  double annulus_area = 4.40e-3;  // one cylinder, rod side [m²]
  int cylinders = 2;
  double command_timeout = 0.1;   // spool returns to neutral when no command for this long [s]
};

// Hydrostatic transmission, one pump/motor loop per track (eq. 12 parameters).
struct HstParams {
  double gear_ratio = 40.0;           // i_G, motor to sprocket [-]
  double relative_displacement = 1.0; // eps_m [-]
  double max_displacement = 110e-6;   // V_g,m per revolution [m³]
  double hydromech_efficiency = 0.92; // eta_m,hm [-]
  double pressure_lag = 0.03;         // line compliance: pressure lags the force [s]
  double relief_pressure = 45e6;      // pressure limit [Pa]
};

struct BladeParams {
  double width = 3.2;        // [m]
  double height = 1.1;       // [m]
  double capacity = 3.5;     // loose m³ the blade holds before spilling
  Eigen::Vector2d r_E_top{-0.25, 1.1};  // blade top edge from the cutting edge (x, z) in e [m]
  double mast_y = 1.3;       // |y| of the two masts on the blade top [m]
  double mast_height = 1.2;  // [m]
  double mast_radius = 0.04; // [m]
  double arm_radius = 0.12;  // push arm as a capsule [m]
  Eigen::Vector2d r_E_arm{-0.5, 0.3};   // arm attachment on the blade back (x, z) in e [m]
};

struct MachineParams {
  std::string name = "dh13k";
  BodyParams body;
  TrackParams track;
  LinkageParams linkage;
  ValveParams valve;
  HstParams hst;
  BladeParams blade;
  double weight() const { return body.mass * 9.81; }  // W_v [N]
};

// Throws std::invalid_argument naming the offending field and value.
void validate(const MachineParams& m);

}  // namespace dozer::sim
