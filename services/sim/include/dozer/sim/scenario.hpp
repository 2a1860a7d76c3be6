// A simulator scenario: terrain, soil, operator script. Plain data (YAML in config/scenarios/,
// read by dozer::sim_config). Frame I, SI units; distances along the pass are along I x.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace dozer::sim {

// Soil of the manipulable layer (Mohr–Coulomb, Janosi–Hanamoto, cutting resistance).
struct SoilParams {
  double bank_density = 1800.0;   // in-situ density [kg/m³]
  double swell = 1.25;            // loose volume / bank volume [-]
  double cohesion = 3000.0;       // c, track–soil shear [Pa]
  double friction_angle = 0.55;   // phi, track–soil [rad]
  double shear_modulus_k = 0.1;   // K, Janosi–Hanamoto shear deformation modulus [m]
  double cutting_resistance = 120e3;  // k_c, specific cutting resistance per edge area [Pa]
  double n_gamma = 2.5;           // weight term factor of the cutting force [-]
  double pile_friction = 0.7;     // mu_p, soil–soil friction under the pushed pile [-]
  double repose_angle = 0.65;     // pile angle of repose [rad]
  double windrow_width = 0.6;     // width of the spill windrow beside each blade end [m]
  double rolling_resistance = 0.06;   // c_r, fraction of the normal load [-]
  double lateral_resistance = 0.5;    // mu_t, skid-steer lateral resistance coefficient [-]
  double steer_rate_ref = 0.05;   // yaw rate at which the turning moment is 76 % developed [rad/s]
  double frozen_contact = 0.5;    // extra resistance with the edge wedged on frozen ground [W_v]
  double frozen_release = 0.01;   // edge clearance that frees a wedged edge [m]
  double track_sinkage = 0.04;    // static sinkage of a track under half the machine's weight
                                  // (soil compliance of the body-on-ground model) [m]
  double track_sinkage_max = 0.10;  // deepest a track sinks into a point of ground, e.g. a
                                    // ledge's lip carrying the machine; stiff beyond [m]
};

// Soil that gets harder (or softer) along the pass: a hardness factor, piecewise linear in I x
// between the points and constant beyond the ends (1 everywhere when there are none). It scales
// the soil's strength: the specific cutting resistance k_c at the edge and the cohesion c under
// the tracks (docs/simulator.md §3).
struct SoilZone {
  double x = 0.0;                 // [m] along I x
  double hardness = 1.0;          // factor on the soil: section's k_c and c [-]
};

// Piecewise terrain along x (the pass direction). Across y the terrain is level.
struct TerrainSpec {
  double x_min = -10.0;           // grid extent in I [m]
  double x_max = 50.0;
  double y_min = -6.0;
  double y_max = 6.0;
  double cell_size = 0.05;        // [m]
  double z0 = 0.0;                // surface height at x = profile_start [m]
  double profile_start = 0.0;     // x where the first gradient segment begins [m]
  struct Segment {
    double length = 0.0;          // [m]
    double gradient = 0.0;        // dz/dx [-]
  };
  std::vector<Segment> segments;  // after the last segment the last gradient continues; before
                                  // profile_start the terrain is level
  struct Bump {
    double x = 0.0;               // centre [m]
    double length = 1.0;          // full length of the raised-cosine bump [m]
    double height = 0.0;          // [m], negative for a dip
  };
  std::vector<Bump> bumps;
  struct FrozenPoint {
    double x = 0.0;               // [m]
    double depth = 0.3;           // soil thickness above the frozen layer [m]
  };
  std::vector<FrozenPoint> frozen_depth;  // piecewise linear in x, constant beyond the ends
  // Periodic ground: A·e(x)·sin(2π(x − x_start)/λ + phase) on [x_start, x_end], where the
  // envelope e rises from 0 to 1 over the first quarter wavelength and falls back over the last
  // (raised cosine): the surface stays C¹ at both ends.
  struct Wave {
    double x_start = 0.0;         // [m]
    double x_end = 0.0;           // [m], x_end − x_start >= wavelength / 2
    double wavelength = 5.0;      // λ [m]
    double amplitude = 0.0;       // A [m], >= 0
    double phase = 0.0;           // [rad] at x_start
  };
  std::vector<Wave> waves;
  // A step of `height` (> 0 up, < 0 down along +x) over [x − width/2, x + width/2], shaped as a
  // half raised cosine (steepest slope π·height/(2·width) at x); the ground stays at the new
  // level after it. The frozen layer steps with the surface.
  struct Ledge {
    double x = 0.0;               // centre of the step [m]
    double height = 0.0;          // [m]
    double width = 0.15;          // [m]
  };
  std::vector<Ledge> ledges;
  // Ground samples under each track for the body pose (0: the machine's samples_per_track).
  // Ledges and short waves need one every ~0.1 m (26 over 2.5 m); a numerical choice of the
  // plant, not a property of the machine, so it lives with the terrain that needs it.
  int track_samples = 0;
  // 0: the terrain is one dense grid over [x_min, x_max] × [y_min, y_max]. > 0: that extent is
  // the worksite and the plant holds a square window of this side [m] around the machine, moved
  // by whole blocks as it drives (docs/simulator.md §1 "Worksite window"); the roughness is then
  // a hash of the lattice point, so any part of the worksite is generated alike.
  double window = 0.0;
  double roughness = 0.0;         // std-dev of seeded smooth surface noise [m]
  double roughness_length = 0.5;  // correlation length of that noise [m]
};

// A step change in the difference of the track speed commands (right minus left), applied by
// travelled distance along the pass; it steers the machine (left turn for > 0).
struct SteeringEvent {
  double start_distance = 0.0;    // [m] travelled
  double length = 2.0;            // distance over which it acts [m]
  double track_speed_difference = 0.0;  // v_R − v_L [m/s]
};

// One step of an open-loop valve script: from time t on, the spool command is u.
struct ValveStep {
  double t = 0.0;   // [s]
  double u = 0.0;   // [-1, 1]
};

struct OperatorScript {
  double speed = 0.45;            // track speed command [m/s]
  double start_delay = 1.0;       // standstill before driving [s]
  std::vector<SteeringEvent> steering;
  double engage_distance = 2.0;   // distance at which the operator engages automatic control [m]
  double target_c_ld = 0.55;      // target load coefficient handed to the controller [-]
  bool feedforward = true;        // nominal-path feedforward on (handed to the controller)
  double initial_beta = 0.05;     // lift joint angle at start [rad]
  std::vector<ValveStep> open_loop_valve;  // optional scripted valve commands (plant studies)
  // Several passes (docs/simulator.md "Multi-pass operator"). After a pass the operator stops,
  // disengages, leaves the pile as a heap ahead of the blade, lifts the blade by
  // lift_clearance, backs up to the start of the next pass (lateral_offset to the left of the
  // previous pass's start, along start_yaw), lowers the blade to initial_beta and drives the next
  // pass, engaging at engage_distance again. With passes = 1 and return_after_last false (the
  // defaults) the run is the single pass it always was.
  int passes = 1;                 // number of forward passes [-]
  double lateral_offset = 0.0;    // [m] start of pass k+1 relative to pass k, to the left (+y of V)
  double reverse_speed = 0.8;     // [m/s] back-up speed (> 0)
  double lift_clearance = 0.3;    // [m] edge above the ground while backing up
  bool return_after_last = false; // back up after the last pass too (the map then sees its cut)
};

// Something standing in the scene that the lidar sees and the plant does not (no collision, no
// change to the soil): a person, a post, a parked pickup. An upright box (axis-aligned in I) or
// cylinder whose base is the terrain surface at its centre, present for plant times t with
// appear <= t < leave (a person walking in, and away again).
struct SceneObject {
  enum class Shape : std::uint8_t { kBox = 0, kCylinder = 1 };
  Shape shape = Shape::kBox;
  Eigen::Vector2d centre_I{0.0, 0.0};  // [m] xy of the centre in I
  double size_x = 0.5;                 // [m] box: extent along I x
  double size_y = 0.5;                 // [m] box: extent along I y
  double radius = 0.25;                // [m] cylinder
  double height = 1.8;                 // [m] above the surface at the centre
  double appear = 0.0;                 // [s] plant time it enters the scene
  double leave = std::numeric_limits<double>::infinity();  // [s] plant time it leaves
  bool present(double t) const { return t >= appear && t < leave; }
};

// The operator's route over a worksite (scenario key `route:`, docs/simulator.md §8 "Route"): a
// lawnmower of `passes` straight passes of `length` from start_I along start_yaw, alternating
// in direction, each `spacing` to the left of the one before, joined by turns of turn_radius
// (quarter circle, straight, quarter circle). The operator steers along it (pure pursuit),
// engages AUTO work_start into each pass and disengages work_end before its end, raises the
// blade to raise_beta for the turn and lowers it to driver.initial_beta over the last
// lower_distance before the next engage. passes = 0: no route (the operator script's pass).
struct RouteSpec {
  int passes = 0;
  double length = 100.0;          // [m] straight of each pass
  double spacing = 10.0;          // [m] between pass lines, >= 2·turn_radius
  double turn_radius = 5.0;       // [m]
  double work_start = 5.0;        // [m] into a pass
  double work_end = 5.0;          // [m] before a pass ends: stop, leave the pile, lift
  double back_up = 8.0;           // [m] backed up from the pile before the turn (>= turn_radius)
  double lower_distance = 4.0;    // [m] before work_start
  double raise_beta = 0.2;        // [rad] lift joint angle in the turns
  double lookahead = 4.0;         // [m] of the operator's steering
  double max_track_difference = 0.3;  // [m/s] |v_R − v_L| the operator uses at most
};

struct Scenario {
  std::string name;
  std::uint64_t seed = 1;
  TerrainSpec terrain;
  SoilParams soil;
  OperatorScript driver;
  Eigen::Vector3d start_I{0.0, 0.0, 0.0};  // xy of V at start (body level) in I [m]; z ignored
  double start_yaw = 0.0;                   // [rad]
  double duration = 90.0;                   // [s]
  double pass_length = 35.0;                // the pass ends when this distance is travelled [m]
  std::vector<SceneObject> objects;         // seen by the lidar only
  std::vector<SoilZone> soil_zones;         // hardness along the pass (empty: 1)
  RouteSpec route;                          // passes = 0: none
};

// Throws std::invalid_argument naming the offending field and value.
void validate(const Scenario& s);

// The scenario's smooth surface height at I x [m]: z0, gradient segments, bumps, waves and
// ledges (no roughness). Level across y.
double profile_height(const TerrainSpec& t, double x);
// Soil thickness above the frozen layer at I x [m] (frozen_depth; 1 m when there is none).
double frozen_depth_at(const TerrainSpec& t, double x);
// Hardness factor at I x [-] (soil_zones; 1 when there are none).
double soil_hardness_at(const std::vector<SoilZone>& zones, double x);

}  // namespace dozer::sim
