// Modes and safety logic of dozer-control (DESIGN §7) as a pure state machine.
//
//   OFF ──(localization initialized and CAN sensors fresh)──▶ STANDBY
//   STANDBY ──(a fresh engage edge pending, operator live, localization OK, no fault)──▶ AUTO_LOADING
//   AUTO_LOADING ──(blade law: ĉ_L ≥ c_Ld or slip ≥ s_0)──▶ AUTO_CARRYING
//   AUTO_* ──(disengage, or joystick on the blade: at once, in the same cycle)──▶ STANDBY
//   STANDBY / AUTO_* ──(stale IMU/localization or CAN, localization failed, implausible input,
//                       dead reckoning too long, the intake's sensor_faults: a stale signal,
//                       stale joystick, valve driver feedback)──▶ FAULT (latched)
//   AUTO_* ──(obstacle within obstacle_stop_distance ahead of the edge, or the obstacle signal
//             older than obstacle_max_blind once one was seen: at once, disarms)──▶ STANDBY
//             with FAULT_OBSTACLE latched until the next engage (docs/control.md §Obstacle rule)
//   AUTO_* ──(edge_sigmas > 0 and edge_sigmas × the filter's 1σ of the edge height above
//             max_edge_error: at once, disarms)──▶ STANDBY with FAULT_EDGE_UNCERTAIN latched
//             until the next engage; no engage while it is above (off by default; docs/control.md
//             "The edge height bound")
//   AUTO_* ──(operator heartbeat older than operator_timeout)──▶ FAULT (FAULT_OPERATOR_LOST)
//   AUTO_* ──(trip(): a non-finite reference or valve command in the step)──▶ FAULT (FAULT_NONFINITE)
//   FAULT ──(conditions clear for fault_clear_time, the operator live again if it was lost,
//            and disengaged)──▶ STANDBY
//
// Engage is an edge, not a level (docs/control.md "Operator contract"): the operator intake
// (control_intake::OperatorGate) counts the false → true edges of the pinned operator station's
// commands stamped after the service started, and hands the count on (ModeInputs::engage_edges)
// with the level. AUTO starts only on an edge this logic has not used yet; entering AUTO uses
// it, and every disarm (a fault, a disengage, the joystick on the blade, OFF) drops the edges
// seen so far, so after any of them only a new edge engages. The state starts disarmed: a
// command from before the start (transient-local history) never engages.
// A stale or invalid nominal path is not a fault: the feedforward is dropped (FAULT_STALE_PATH /
// FAULT_PATH_REJECTED in the flags) and reactive control continues. Valve: OFF sends nothing;
// STANDBY and FAULT send neutral.
// Real-time safe (no allocation, lock or exception); explicit dt; ages are computed by the caller.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>

#include "dozer/control/localization.hpp"
#include "dozer/machine/machine.hpp"

namespace dozer::control {

enum class Mode : std::uint8_t { kOff = 0, kStandby = 1, kAutoLoading = 2, kAutoCarrying = 3, kFault = 4 };

// Fault flag bits (as ControlStatus_Constants FAULT_*).
namespace fault {
constexpr std::uint32_t kStaleLocalization = 1;
constexpr std::uint32_t kStaleCan = 2;
constexpr std::uint32_t kImplausibleInput = 4;
constexpr std::uint32_t kStalePath = 8;
constexpr std::uint32_t kPathRejected = 16;
constexpr std::uint32_t kOperatorOverride = 32;
constexpr std::uint32_t kLoopOverrun = 64;
constexpr std::uint32_t kValveFeedback = 128;
constexpr std::uint32_t kOperatorLost = 256;  // operator heartbeat older than operator_timeout in AUTO
constexpr std::uint32_t kNonFinite = 512;     // non-finite reference or valve command in AUTO
constexpr std::uint32_t kObstacle = 1024;     // obstacle near, or its signal lost, in AUTO
constexpr std::uint32_t kStaleJoystick = 2048;  // OPERATOR_JOYSTICK not accepted within its timeout
constexpr std::uint32_t kDesignStale = 4096;    // design not confirmed within design.max_age (still followed; not a FAULT)
// edge_sigmas × the edge height's 1σ above max_edge_error: AUTO left for STANDBY (not a FAULT)
constexpr std::uint32_t kEdgeUncertain = 8192;
// Information, not a FAULT: the EKF's forward speed is not observed (dead reckoning: its 1σ above
// slip.max_speed_sigma), so eq. 15's slip is not measured and eq. 10 takes no slip term.
constexpr std::uint32_t kSlipUnobserved = 16384;
}  // namespace fault

struct ModeParams {
  double max_age_imu = 0.05;     // [s] IMU (and so the EKF prediction) older than this: fault
  double max_age_can = 0.1;      // [s] lift joint, HST pressure, track rpm
  double max_age_path = 1.5;     // [s] nominal path (the topic's deadline): feedforward dropped
  // [s] in AUTO without a fused GNSS fix (quality 0, or RTK float: LocalizationParams::use_float)
  // longer than this: fault. The outer limit; inside it, the edge height's own uncertainty
  // decides (max_edge_error). 12 s rides through the typical 10 s float episode under trees or
  // beside a wall (docs/control.md "RTK float").
  double max_dead_reckoning = 12.0;
  // [m] how far the edge height may be off where a fixed solution would put it (issue 15: 5 cm).
  // With edge_sigmas > 0, in AUTO edge_sigmas × ModeInputs::edge_sigma_z above this leaves AUTO
  // for STANDBY with FAULT_EDGE_UNCERTAIN latched until the next engage; in STANDBY it holds an
  // engage back. During dead reckoning (RTK float, no fix) that σ grows with the filter's P; a
  // fused fix shrinks it again.
  double max_edge_error = 0.05;
  // [-] the bound is this many 1σ (2: two-sided 95 %); 0: the bound is off (the default: the
  // EKF's dead-reckoning σ overstates the edge's drift about 3×, so 2σ passes 5 cm after 2.5 s
  // of every float episode while the true edge is within 2 cm; docs/control.md "The edge
  // height bound").
  double edge_sigmas = 0.0;
  double joystick_threshold = 0.1;  // |blade joystick| [-1, 1] above this is an operator override
  double fault_clear_time = 0.5;    // [s] conditions must be clear this long to leave FAULT
  // [m] an obstacle nearer than this ahead of the edge leaves AUTO: v·(t_detect + t_react) +
  // v²/(2·a) with v = 1 m/s, t_detect = 0.5 s, t_react = 1.5 s, a = 1 m/s² (docs/control.md).
  double obstacle_stop_distance = 3.0;
  // [s] once an obstacle signal (a nominal path) was seen, none newer than this is "obstacle
  // unknown" and leaves AUTO like an obstacle: above a 2 s link cut plus the 1 s fit period and
  // the reliable writer's resend (the matrix's DDS link case keeps AUTO), 2 m at 0.4 m/s.
  double obstacle_max_blind = 5.0;
  // [m] an obstacle reported this near ahead of the edge in AUTO is held at its place in I
  // (ControlStep): a later path that no longer reports it does not clear it until AUTO is
  // left. The lidar loses a person close in front of the blade (below its field of view, or
  // among the blade's own points) a few decimetres inside the stop distance;
  // without the hold, a path fitted in that window said "clear" and the machine drove through
  // (obstacle.yaml seed 2). 0: no hold.
  double obstacle_hold_distance = 6.0;
  // Operator liveness (the HMI re-publishes its command with seq + 1 at ≥ 10 Hz).
  double operator_timeout = 0.5;    // [s] newest accepted command older than this: operator lost
  double operator_future_tolerance = 0.1;  // [s] a command stamped further ahead is rejected
  double operator_takeover = 1.0;   // [s] pinned operator station silent this long: another may pin
  // Plausibility.
  double max_abs_pressure = 50e6;   // [Pa]
  double max_abs_wheel_speed = 20.0;  // [rad/s]
  double beta_margin = 0.05;        // [rad] outside the joint limits by more: implausible
  double max_beta_rate = 1.0;       // [rad/s] |measured β̇| and |Δβ / dt| above this: implausible
  double max_abs_gyro = 3.0;        // [rad/s] (a dozer turns and pitches < 1 rad/s; ARI's full scale is 4.4)
  double max_abs_accel = 60.0;      // [m/s²]
  double beta_min = machine::Linkage{}.beta_min;  // [rad] joint limits (the machine's linkage: apply)
  double beta_max = machine::Linkage{}.beta_max;  // [rad]
};

// The CAN and IMU values of this cycle, for the plausibility checks.
struct SensorValues {
  Eigen::Vector3d w_V = Eigen::Vector3d::Zero();  // [rad/s]
  Eigen::Vector3d f_V = Eigen::Vector3d::Zero();  // [m/s²]
  double beta = 0.0, beta_rate = 0.0;             // [rad], [rad/s]
  double t_beta = 0.0;                            // [s] stamp of the lift-joint reading
  double dp_left = 0.0, dp_right = 0.0;           // [Pa]
  double omega_left = 0.0, omega_right = 0.0;     // [rad/s]
  double joystick = 0.0;                          // [-1, 1]
};

struct ModeInputs {
  static constexpr double kNoSample = std::numeric_limits<double>::infinity();  // age of none yet
  double age_imu = kNoSample;   // [s] since the newest IMU sample
  double age_can = kNoSample;   // [s] since the oldest of the newest lift/HST/rpm samples
  double age_path = kNoSample;  // [s] since the nominal path in use was fitted
  bool path_valid = false; // the path says valid and passed the map check
  bool path_rejected = false;  // the map check rejected it
  LocStatus localization = LocStatus::kUninitialized;
  SensorValues sensors;
  bool engage = false;     // operator: automatic control requested (level)
  std::uint64_t engage_edges = 0;  // fresh engage edges counted by the operator intake
  double age_operator = kNoSample;  // [s] since the stamp of the newest accepted command
  bool carrying = false;   // blade law switched to carrying
  bool loop_overrun = false;
  // [m] from the edge along the path heading to the nearest obstacle the newest path reports
  // (0 when already reached; kNoSample: none reported).
  double obstacle_distance = kNoSample;
  double age_obstacle = kNoSample;  // [s] since the newest obstacle signal (path message)
  // [m] 1σ of the edge height in I from the filter's covariance (Localization::height_variance
  // at the edge; NaN reads as uncertain).
  double edge_sigma_z = 0.0;
  // Faults the intake found this cycle (fault:: bits: a stale or refused signal, the valve
  // driver's feedback; control_intake::ControlIntake::end_cycle): each one trips FAULT.
  std::uint32_t sensor_faults = 0;
};

struct ModeOutputs {
  Mode mode = Mode::kOff;
  std::uint32_t fault_flags = 0;  // conditions of this cycle | latched fault cause
  bool send_valve = false;     // valve frames go out (neutral unless auto)
  bool auto_active = false;    // the blade law drives the valve
  bool feedforward_allowed = false;  // path fresh and valid
  bool engaged_now = false;    // entered AUTO_LOADING this cycle (blade law engage)
  bool disengaged_now = false; // left AUTO this cycle
  bool armed = false;          // an unused fresh engage edge is pending
};

// Implausible values: any NaN/Inf, out of range, or β changing faster than max_beta_rate.
bool plausible(const SensorValues& now, const SensorValues& previous, double dt, const ModeParams& p);

class ModeLogic {
 public:
  explicit ModeLogic(const ModeParams& p = {});
  const ModeOutputs& step(const ModeInputs& in, double dt);
  // After step(), in the same cycle: the control step found a non-finite value (`cause`,
  // fault::kNonFinite) on its way to the valve. AUTO → FAULT (latched, disarmed); the outputs
  // say so at once (auto_active false, disengaged_now). Outside AUTO only the flag is set.
  const ModeOutputs& trip(std::uint32_t cause);
  const ModeOutputs& output() const { return out_; }

 private:
  ModeParams p_;
  ModeOutputs out_;
  SensorValues previous_;
  bool have_previous_ = false;
  std::uint32_t latched_ = 0;
  double clear_for_ = 0.0;
  double dead_reckoning_ = 0.0;
  bool obstacle_signal_seen_ = false;
  std::uint64_t edges_used_ = 0;  // engage edges consumed or dropped (disarm)
  std::uint64_t last_edges_ = 0;  // ModeInputs::engage_edges of the last step
  bool operator_lost_ = false;    // the latched fault was the operator's
};

}  // namespace dozer::control
