// The machine description: one struct for everything the simulator, dozer-control and
// dozer-mapping must agree on about the machine — body, tracks, lift linkage, valve, HST, blade,
// sensor mounts, the self-filter envelope and the geodetic origin of the worksite frame I. Read
// from config/machine/*.yaml (dozer/machine/machine_config.hpp); the simulator's plant uses it as
// it is, the controller and the mapper take their model from it
// (dozer::control::apply / dozer::mapping::apply).
//
// Frames (DESIGN §4): V is the vehicle body at the IMU (x forward, y left, z up) — the IMU's mount
// is V itself, so every "in V" value below is measured from the IMU; e is the blade cutting-edge
// centre; s the lidar; a the main GNSS antenna. SI units, angles in rad. The defaults are the
// Shantui DH13K-class estimates of config/machine/dh13k.yaml (a test checks that the file and
// the defaults agree); "est." in that file marks estimated values.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "dozer/geometry/worksite_frame.hpp"

namespace dozer::machine {

struct Body {
  double mass = 13500.0;         // [kg] operating mass
  double cg_height = 1.0;        // [m] centre of gravity above the track contact plane
  double yaw_inertia = 60000.0;  // [kg m²] about z through the CG (informational)
};

struct Track {
  double length_on_ground = 2.5;      // [m] L, idler to idler contact length
  double width = 0.6;                 // [m] shoe width b
  double gauge = 1.9;                 // [m] B, centre-to-centre of the tracks
  double contact_centre_x_V = -0.3;   // [m] x of the middle of the contact patch in V
  double ground_z_V = -1.8;           // [m] z of the contact plane in V (V is above it)
  double wheel_radius = 0.33;         // [m] r_w, sprocket pitch radius (eq. 15)
  double speed_lag = 0.4;             // [s] first-order lag of track speed to its command
  double max_speed = 3.0;             // [m/s] |track speed| limit
  int samples_per_track = 5;          // terrain samples under each track for the body pose
  double suspension_frequency = 2.5;  // [Hz] natural frequency of body settling on the ground
  double suspension_damping = 0.8;    // [-] damping ratio of that settling
  // p_VT_V [m]: the middle of the track contact on the centre line (the nonholonomic point).
  Eigen::Vector3d p_VT_V() const { return {contact_centre_x_V, 0.0, ground_z_V}; }
};

// Planar lift linkage in the x–z plane of V. The push arm turns about pivot P by the lift joint
// angle β (β > 0 raises the edge; the arm frame equals V at β = 0). Two lift cylinders act
// between C (body) and D (arm); the edge E is fixed in the arm frame.
struct Linkage {
  Eigen::Vector2d p_VP{0.4, -1.4};   // [m] pivot (x, z) in V
  Eigen::Vector2d r_PE{2.95, -0.4};  // [m] edge from pivot in the arm frame (x, z)
  Eigen::Vector2d p_VC{1.4, -0.3};   // [m] cylinder body anchor (x, z) in V
  Eigen::Vector2d r_PD{2.7, 0.6};    // [m] cylinder arm anchor from pivot in the arm frame
  double arm_y = 1.05;               // [m] |y| of the two push arms in V
  double beta_min = -0.17;           // [rad] joint limits
  double beta_max = 0.38;            // [rad]
};

// Proportional valve and lift cylinders. Spool command u in [−1, 1], u > 0 raises the blade.
struct Valve {
  double deadband = 0.1;          // [-] |spool| below this passes no flow
  double lag = 0.08;              // [s] spool first-order time constant
  double rated_flow = 0.0021667;  // [m³/s] flow at full spool, both cylinders (≈ 130 L/min)
  double max_flow = 0.0016667;    // [m³/s] pump flow limit (≈ 100 L/min)
  double piston_area = 6.36e-3;   // [m²] one cylinder, piston side
  double annulus_area = 4.40e-3;  // [m²] one cylinder, rod side
  int cylinders = 2;
  double command_timeout = 0.1;  // [s] the spool returns to neutral when no command for this long
};

// Hydrostatic transmission, one pump/motor loop per track (eq. 12 parameters).
struct Hst {
  double gear_ratio = 40.0;            // [-] i_G, motor to sprocket
  double relative_displacement = 1.0;  // [-] ε_m
  double max_displacement = 110e-6;    // [m³/rev] V_g,m
  double hydromech_efficiency = 0.92;  // [-] η_m,hm
  double pressure_lag = 0.03;          // [s] line compliance: pressure lags the force
  double relief_pressure = 45e6;       // [Pa] pressure limit
};

struct Blade {
  double width = 3.2;                   // [m]
  double height = 1.1;                  // [m]
  double capacity = 3.5;                // [m³ loose] the blade holds this before spilling
  Eigen::Vector2d r_E_top{-0.25, 1.1};  // [m] blade top edge from the cutting edge (x, z) in e
  double mast_y = 1.3;                  // [m] |y| of the two masts on the blade top
  double mast_height = 1.2;             // [m]
  double mast_radius = 0.04;            // [m]
  double arm_radius = 0.12;             // [m] push arm as a capsule
  Eigen::Vector2d r_E_arm{-0.5, 0.3};   // [m] arm attachment on the blade back (x, z) in e
};

// Lidar mount X_VS: position and Z-Y-X roll, pitch, yaw (dozer/geometry/rotation.hpp).
struct LidarMount {
  Eigen::Vector3d p_VS_V{0.8, 0.0, 1.3};                // [m] on the cabin roof
  Eigen::Vector3d rpy_VS{0.0, 0.436332312998582, 0.0};  // [rad] pitched 25° down
  Eigen::Isometry3d X_VS() const;
};

// Dual-antenna GNSS: the main antenna a (position) and the direction of the heading baseline
// (the receiver's HDT is the true heading of R_IV · baseline_V).
struct GnssMount {
  Eigen::Vector3d p_VA_V{-1.0, 0.5, 2.2};     // [m] main antenna lever arm in V
  Eigen::Vector3d baseline_V{1.0, 0.0, 0.0};  // [-] unit direction, main → secondary antenna
};

struct Mounts {
  LidarMount lidar;
  GnssMount gnss;
};

// An axis-aligned box [min, max] [m] in the frame its list names.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

// Where the machine's own parts are, with a margin: lidar points inside are the machine itself
// (the mapper's self filter, DESIGN §6).
struct SelfFilter {
  // Body, cab, push arms, in V.
  std::vector<Box> boxes_V{{{-3.5, -1.6, -1.0}, {2.2, 1.6, 2.8}}};
  // Blade and masts, in e (moves with the lift).
  std::vector<Box> boxes_E{{{-0.8, -1.9, -0.15}, {2.0, 1.9, 2.8}}};
};

struct MachineDescription {
  std::string name = "dh13k";
  Body body;
  Track track;
  Linkage linkage;
  Valve valve;
  Hst hst;
  Blade blade;
  Mounts mounts;
  SelfFilter self_filter;
  geometry::GeodeticOrigin origin;  // WGS84 origin of I (the worksite this machine works on)
  double weight() const { return body.mass * 9.81; }  // W_v [N]
};

// Cross-field and range checks (positive lengths, beta_min < beta_max, deadband in [0, 1),
// non-zero baseline, boxes with min <= max, ...). Throws std::invalid_argument
// "<field> = <value>: must be <rule>".
void validate(const MachineDescription& m);

}  // namespace dozer::machine
