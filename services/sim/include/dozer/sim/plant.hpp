// The simulated dozer plant: terrain + soil + blade + tracks + HST + lift hydraulics, stepped
// with an explicit dt (internally in 1 ms substeps). No I/O, no clock: deterministic for a seed.
//
// Frames (DESIGN §4): I worksite ENU, V body at the cabin IMU (x fwd, y left, z up), e blade
// cutting-edge centre (x along the blade's forward direction, y left along the edge, z up the
// blade). Quaternions here are Eigen (w, x, y, z); convert to (x, y, z, w) at DDS boundaries.
// Equations: docs/simulator.md.
#pragma once

#include "dozer/sim/machine.hpp"
#include "dozer/sim/scenario.hpp"
#include "dozer/sim/terrain.hpp"
#include "dozer/time/never.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace dozer::sim {

// What the scripted operator does with the machine (OperatorScript; docs/simulator.md
// "Multi-pass operator"). A single-pass run is kForward throughout.
enum class OperatorPhase : std::uint8_t {
  kForward = 0,    // driving the pass (engaged from engage_distance on)
  kStopping = 1,   // pass over: tracks stopped, automatic control disengaged
  kLifting = 2,    // pile left ahead of the blade, blade lifted by lift_clearance
  kReversing = 3,  // backing up to the start of the next pass
  kLowering = 4,   // stopped at the start, blade lowered to initial_beta
  kDone = 5,       // the last pass's return is over
};
class RouteFollower;

// True state of the plant after a step. Everything a sensor model or the ground-truth log needs.
struct PlantState {
  double t = 0.0;                         // simulated time since start [s]
  // Body pose X_IV and motion.
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();            // [m]
  Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();    // R_IV (Eigen w,x,y,z)
  Eigen::Vector3d v_IV_I = Eigen::Vector3d::Zero();            // [m/s]
  Eigen::Vector3d w_IV_V = Eigen::Vector3d::Zero();            // [rad/s]
  Eigen::Vector3d a_IV_V = Eigen::Vector3d::Zero();   // kinematic acceleration, in V [m/s²]
  Eigen::Vector3d f_IV_V = Eigen::Vector3d::Zero();   // specific force R_VI(a − g), what an
                                                      // accelerometer at V reads [m/s²]
  double yaw = 0.0, pitch = 0.0, roll = 0.0;  // Z-Y-X Euler of R_IV, pitch > 0 nose down [rad]
  double distance = 0.0;                  // travelled ground distance along the path [m]
                                          // (odometer: backing up adds to it too)
  int pass = 0;                           // the current pass, from 0 [-]
  double pass_distance = 0.0;             // distance travelled forward in this pass [m]
  OperatorPhase phase = OperatorPhase::kForward;
  // Blade.
  Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();            // cutting-edge centre [m]
  Eigen::Quaterniond q_IE = Eigen::Quaterniond::Identity();    // R_IE
  double beta = 0.0;                      // lift joint angle, > 0 raises the edge [rad]
  double beta_rate = 0.0;                 // [rad/s]
  double cylinder_length = 0.0;           // C–D distance [m]
  double cylinder_speed = 0.0;            // [m/s], < 0 retracting (raising)
  double spool = 0.0;                     // valve spool position after lag [-1, 1]
  double spool_command = 0.0;             // command in force (0 after a timeout) [-1, 1]
  bool valve_timed_out = true;            // no command within the timeout
  bool frozen_contact = false;            // edge wedged on the frozen layer (cylinder stalled)
  double cut_depth = 0.0;                 // mean depth of the edge below the surface [m]
  double soil_hardness = 1.0;             // hardness factor of the soil at the edge (soil_zones)
  // Soil.
  double pile_volume = 0.0;               // loose m³ in front of the blade
  double pile_height = 0.0;               // height of the pile's triangular section [m]
  double pile_length = 0.0;               // its length ahead of the blade [m]
  double cut_bank_volume = 0.0;           // bank m³ cut since start
  double spilled_loose_volume = 0.0;      // loose m³ spilled to the sides since start
  double leaked_loose_volume = 0.0;       // loose m³ left under/behind the edge since start
  double released_loose_volume = 0.0;     // loose m³ of piles left as heaps at pass ends
  // Forces [N] (positive resisting forward motion).
  double force_cut = 0.0, force_pile = 0.0, force_frozen = 0.0;
  double force_rolling = 0.0, force_grade = 0.0, force_inertia = 0.0;
  double turning_moment = 0.0;            // skid-steer resistance moment [N m]
  double external_load = 0.0;             // cut + pile + frozen + rolling + grade [N] (no dynamics)
  double load_force = 0.0;                // F_L = |F_track,L| + |F_track,R| [N]; what eq. 12 gives
                                          // from the two motors' pressures in steady state
  double traction_limit = 0.0;            // F_max of the whole machine (Mohr–Coulomb) [N]
  // Tracks, left [0] and right [1].
  std::array<double, 2> track_speed{0.0, 0.0};    // sprocket surface speed r_w·ω_w [m/s]
  std::array<double, 2> ground_speed{0.0, 0.0};   // track longitudinal ground speed v_i [m/s]
  std::array<double, 2> wheel_rpm{0.0, 0.0};      // sprocket [rev/min]
  std::array<double, 2> slip{0.0, 0.0};           // eq. 15 convention [-1, 1]
  std::array<double, 2> track_force{0.0, 0.0};    // tractive force of each track [N]
  std::array<double, 2> hst_pressure{0.0, 0.0};   // Δp_m across each travel motor [Pa] (signed)
  double hst_pressure_mean = 0.0;         // mean of |Δp_L|, |Δp_R| [Pa]; F_L(eq. 12) uses it ×2
  // Operator script: the engage button held (engage_distance travelled, or a route's work
  // section).
  bool operator_engage = false;
};

// Primitive shapes of the machine in I that a lidar can see (blade, masts, push arms, pile).
struct Quad {
  Eigen::Vector3d corner;   // one corner [m]
  Eigen::Vector3d edge_u;   // first side from the corner [m]
  Eigen::Vector3d edge_v;   // second side from the corner [m]
};
struct Capsule {
  Eigen::Vector3d a, b;     // segment end points [m]
  double radius = 0.0;      // [m]
};
struct MachineSilhouette {
  Quad blade;                     // mouldboard as a flat plate from the edge to the top
  std::array<Capsule, 2> masts;   // left, right
  std::array<Capsule, 2> arms;    // left, right push arms (pivot to blade back)
  Quad pile_face;                 // sloping front face of the pile (zero area when empty)
  Quad pile_top;                  // unused when the pile is a triangle: zero area
};
MachineSilhouette machine_silhouette(const PlantState& s, const MachineParams& m);

class Plant {
 public:
  static constexpr double kInternalStep = 1e-3;  // [s]
  static constexpr int kSoilEvery = 10;          // soil interaction every 10 substeps (10 ms)

  // Builds the terrain from the scenario (seeded roughness) and places the machine at its start,
  // resting on the ground. Throws std::invalid_argument on invalid parameters.
  Plant(const MachineParams& machine, const Scenario& scenario, std::uint64_t seed);
  ~Plant();
  Plant(Plant&&) noexcept;
  Plant& operator=(Plant&&) noexcept;

  // Advances by dt [s] (any dt > 0; split into ≤ 1 ms substeps). Real-time safe: no allocation,
  // except on a worksite window's move (terrain.window > 0: every few tens of metres).
  void step(double dt);

  // Valve spool command u in [-1, 1] (> 0 raises) received at plant time t [s]. The spool goes to
  // neutral when no command arrived for longer than valve.command_timeout. NaN is ignored.
  void set_valve_command(double u, double t);
  // Track speed commands [m/s] (left, right). By default the scenario's operator script sets them
  // every substep; calling this switches the script's speed/steering off for good.
  void set_track_speed_command(double left, double right);

  const PlantState& state() const { return state_; }
  const Terrain& terrain() const { return terrain_; }
  Terrain& terrain_mut() { return terrain_; }
  const Terrain& initial_terrain() const { return initial_terrain_; }
  // The nodes whose surface step() may have changed since the last call (cutting, leak, spill:
  // the strip behind the edge), as one inclusive box of node indices; empty (lo > hi) when none.
  // Changes through terrain_mut() are not tracked. A terrain copy that takes these boxes after
  // every step stays equal to terrain() (the threaded lidar's snapshot, sim::Runner).
  struct NodeBox {
    NodeIndex lo{0, 0};
    NodeIndex hi{-1, -1};
    bool empty() const { return hi.ix < lo.ix || hi.iy < lo.iy; }
  };
  NodeBox take_changed_nodes() {
    const NodeBox b = changed_;
    changed_ = NodeBox{};
    return b;
  }
  const MachineParams& machine() const { return machine_; }
  const Scenario& scenario() const { return scenario_; }

  // Operator script state: whether the operator has engaged automatic control (engage distance
  // of the current pass reached, or the route's engage) and the run is over (the last pass, or
  // its return, done; the route done; or the duration reached).
  bool engaged() const {
    if (route_) return state_.operator_engage;
    return state_.phase == OperatorPhase::kForward &&
           state_.pass_distance >= scenario_.driver.engage_distance;
  }
  bool finished() const;
  // Start of pass k: V's planned xy in I (start_I shifted by k·lateral_offset to the left of
  // start_yaw) [m].
  Eigen::Vector2d pass_start(int k) const;

  // Worksite window (terrain.window > 0, plant_worksite.cpp): how often terrain() (and
  // initial_terrain()) moved over the worksite so far; a terrain copy is stale after a move
  // (take_changed_nodes() tells nothing about it). 0 without a window.
  std::uint64_t terrain_moves() const;
  // Changed nodes of the worksite held outside the window (the plant remembers every cut),
  // and the memory they take [bytes]. 0 without a window.
  std::size_t nodes_held_outside() const;
  std::size_t worksite_bytes() const;
  // The operator's route (scenario `route:`), or null without one.
  const class RouteFollower* route() const { return route_.get(); }

  // Ground truth: bank m³ of soil in the terrain plus the pile (conserved quantity).
  double total_bank_volume() const;
  // Bank m³ of soil removed from the swath below the initial surface (cut minus refill).
  double soil_moved_bank() const;
  // Surface profile along the pass line (start, heading) every `step` m, before and now.
  std::vector<double> profile_before(double length, double step) const;
  std::vector<double> profile_after(double length, double step) const;

 private:
  void substep(double dt);
  void apply_operator_script();
  void update_tracks(double dt);
  void update_body(double dt, bool initialise);
  void update_blade(double dt);
  void interact_soil();
  void update_hst(double dt);
  void run_return_phases();
  bool standing() const;  // tracks and ground speed at rest
  // The operator's hand on the lift lever toward beta_target [rad] (P, at least the valve's
  // overlap); false once there (the valve then neutral).
  bool operator_lever(double beta_target);
  void release_pile();
  void grow_changed(NodeIndex lo, NodeIndex hi);
  // plant_worksite.cpp: the window that follows the machine, and the route's operator.
  void init_worksite(std::uint64_t seed);
  void move_window();
  void apply_route();
  double outside_bank_volume() const;   // [bank m³] change of the soil outside the window
  double outside_moved_volume() const;  // [bank m³] soil_moved_bank() of the nodes outside

  MachineParams machine_;
  Scenario scenario_;
  Terrain terrain_;
  Terrain initial_terrain_;
  PlantState state_;
  // Internal integrator state.
  double x_ = 0.0, y_ = 0.0, yaw_ = 0.0;     // track contact centre xy in I, heading [m, rad]
  double zc_ = 0.0, zc_rate_ = 0.0;          // height of the track contact centre and its rate
  double pitch_ = 0.0, pitch_rate_ = 0.0;
  double roll_ = 0.0, roll_rate_ = 0.0;
  double pitch_acc_ = 0.0;
  std::array<double, 2> track_cmd_{0.0, 0.0};
  bool script_drives_ = true;
  double last_command_t_ = kNever;  // [s] plant time of the newest valve command
  double command_ = 0.0;
  std::size_t valve_script_index_ = 0;
  double pass_start_distance_ = 0.0;  // odometer at the start of the current pass [m]
  int soil_counter_ = 0;
  NodeBox changed_;  // union of the node boxes interact_soil() touched since take_changed_nodes()
  Eigen::Vector3d v_prev_I_ = Eigen::Vector3d::Zero();
  bool first_step_ = true;
  // Worksite window and route (plant_worksite.cpp).
  struct Worksite;
  std::unique_ptr<Worksite> worksite_;
  std::unique_ptr<RouteFollower> route_;
  bool engage_route_ = false;  // the route's work section
  bool route_done_ = false;
  bool route_pile_left_ = false;  // at a pass's end: the pile is down, the blade lifting
};

}  // namespace dozer::sim
