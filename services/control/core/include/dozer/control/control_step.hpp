// One 5 ms cycle of dozer-control (DESIGN §7), composing the cores:
//   EKF predict per IMU sample (+ nonholonomic every nhc_every samples) → GNSS position and
//   heading updates when an epoch arrived → forward kinematics of the edge in I → traction
//   (eq. 12–15) → mode logic → blade law (eq. 7–11) → blade position control (IK, pitch
//   compensation, deadband, anti-windup) → valve command and status. In AUTO, a non-finite
//   z_d, ż_d, z_G, ∂z_G/∂s or valve command is a FAULT (FAULT_NONFINITE, ModeLogic::trip) in
//   the same cycle with the valve neutral — never a silent 0 while the mode says AUTO.
// The filter initializes itself from the first usable GNSS fix + heading (levelled by the low-
// passed accelerometer). Inputs are values with their stamps [s] on the caller's monotonic
// clock; the caller decodes CAN/NMEA and converts WGS84 → I beforehand (dozer::geometry::WorksiteFrame).
//
// Real-time contract: step() does not allocate, lock, throw or format; all memory is inside the
// object (construct it at start-up). Not thread-safe: one thread owns it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "dozer/control/blade_law.hpp"
#include "dozer/control/blade_position.hpp"
#include "dozer/control/design_law.hpp"
#include "dozer/control/localization.hpp"
#include "dozer/control/modes.hpp"
#include "dozer/control/params.hpp"
#include "dozer/control/traction.hpp"
#include "dozer/time/never.hpp"

namespace dozer::control {

struct ImuSample {
  double t = 0.0;  // [s] sample time
  ImuInput m;
};

struct CanValues {
  double t_lift = kNever, t_hst = kNever, t_rpm = kNever;  // [s] stamps of the newest frames
  double beta = 0.0, beta_rate = 0.0;                // [rad], [rad/s] lift joint
  double dp_left = 0.0, dp_right = 0.0;              // [Pa] HST motor pressures
  double omega_left = 0.0, omega_right = 0.0;        // [rad/s] sprocket speeds
  double joystick = 0.0;                             // [-1, 1] operator's blade lever
};

// The operator's command as the intake accepted it (control_intake::OperatorGate).
struct OperatorInput {
  bool engage = false;      // level: automatic control requested
  double c_Ld = 0.55;       // [-] clamped to c_Ld_max
  bool feedforward = true;
  std::uint64_t engage_edges = 0;  // fresh engage edges (false → true) counted since the start
  double t_stamp = kNever;  // [s] the newest accepted command's stamp on the caller's clock
  bool operator==(const OperatorInput&) const = default;
};

// The nominal path as the shell hands it over: the non-owning view the blade law reads (its
// `usable` is the step's to decide: fresh, valid and not rejected) and the shell's verdicts.
struct PathInput {
  PathView view;
  bool valid = false;     // the path says valid and its curve converted
  bool rejected = false;  // failed the check against the map mirror
  // The obstacle signal the path carries (NominalPath.obstacle/obstacle_s), valid or not;
  // view.start/heading/t_fit place it. obstacle_s [m] along the heading from view.start.
  bool obstacle = false;
  double obstacle_s = 0.0;
};

// The design surface the loop holds (design::DesignExchange::acquire(); docs/design.md): a
// non-owning pointer valid for this cycle, nullptr without a design.
struct DesignInput {
  const design::DesignGrid* grid = nullptr;
  double t_confirmed = kNever;  // [s] its source last confirmed it (the caller's clock)
};

struct ControlInputs {
  double t = 0.0;  // [s] cycle time
  static constexpr int kMaxImu = 8;
  std::array<ImuSample, kMaxImu> imu{};
  int imu_count = 0;  // new IMU samples since the last cycle, oldest first
  bool gnss_new = false;
  GnssFix gnss;
  bool heading_new = false;
  HeadingFix heading;
  CanValues can;
  OperatorInput op;
  PathInput path;
  DesignInput design;
  bool loop_overrun = false;  // the previous cycle overran (from the RT shell)
  std::uint32_t sensor_faults = 0;  // fault:: bits from the intake's freshness and feedback checks
};

struct ControlOutputs {
  // Valve.
  bool send_valve = false;   // false in OFF: no frames at all
  double valve = 0.0;        // spool command [-1, 1], 0 = neutral
  // Status (ControlStatus).
  Mode mode = Mode::kOff;
  Subtask subtask = Subtask::kNone;
  std::uint32_t fault_flags = 0;
  double c_L_raw = 0.0, c_L_filtered = 0.0, alpha = 0.0, c_Ld = 0.0;
  double slip_left = 0.0, slip_right = 0.0;
  // The slip's ground speed is observed: the EKF's forward-speed 1σ is at most
  // slip.max_speed_sigma (false while it dead-reckons the speed: then the slip is not measured
  // and the law takes none; the low-passed slips decay to 0). TractionOutput::slip_observed.
  bool slip_observed = true;
  double distance = 0.0, z_d = 0.0, zdot_d = 0.0, z_G = 0.0, dzG_ds = 0.0, z_edge = 0.0;
  // [m] 1σ of the edge height in I from the filter's covariance (what modes.max_edge_error bounds)
  double edge_sigma_z = 0.0;
  bool feedforward_enabled = false, feedforward_active = false;
  double obstacle_distance = ModeInputs::kNoSample;  // [m] edge to the reported obstacle ahead, +inf: none
  // The design (docs/design.md): state, design under the edge centre [m] and the edge points'
  // lowest height above it [m] (NaN: no design there), finishing's lift above it [m].
  DesignState design_state = DesignState::kNone;
  double z_design = DesignLawOutput::kNaN, design_clearance = DesignLawOutput::kNaN;
  double design_lift = 0.0;
  // Vehicle state (VehicleState).
  Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_IV_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_IV_V = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_IV_V = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_IE = Eigen::Quaterniond::Identity();
  double speed_V = 0.0;
  FixQuality gnss_quality = FixQuality::kNone;
  LocStatus localization = LocStatus::kUninitialized;
};

class ControlStep {
 public:
  explicit ControlStep(const ControlParams& params = {});
  const ControlOutputs& step(const ControlInputs& in);
  const ControlOutputs& output() const { return out_; }
  const Localization& localization() const { return loc_; }
  Localization& localization() { return loc_; }
  const ControlParams& params() const { return p_; }

 private:
  // What one cycle's steps hand on (see step()).
  struct Body {  // V after this cycle's filter updates
    Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();
    Eigen::Matrix3d R_IV = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();  // [m]
    Eigen::Vector3d v_IV_I = Eigen::Vector3d::Zero();  // [m/s]
    Eigen::Vector3d v_IV_V = Eigen::Vector3d::Zero();  // [m/s] the same, expressed in V
    Eigen::Vector3d w_IV_V = Eigen::Vector3d::Zero();  // [rad/s] bias-corrected
  };
  struct Edge {  // the blade's cutting edge e
    double beta = 0.0;                                 // [rad] filtered lift joint angle
    Eigen::Vector3d p_IE_I = Eigen::Vector3d::Zero();  // [m]
    Eigen::Vector3d v_IE_I = Eigen::Vector3d::Zero();  // [m/s]
    double sigma_z = 0.0;  // [m] 1σ of p_IE_I.z() from the filter's P (Localization::height_variance)
  };
  struct BladeCommand {
    double u = 0.0;       // [-1, 1] spool command
    double z_edge = 0.0;  // [m] edge elevation the position controller saw
  };

  // The steps of step(), in order; each touches only the members it names.
  void localize(const ControlInputs& in, int n_imu);  // loc_, f_lp_, last_imu_t_, speed_unobserved_
  Body body_state() const;
  Edge edge_kinematics(const CanValues& can, const Body& b);  // beta_hat_
  TractionInput traction_input(const CanValues& can, const Body& b) const;
  ModeInputs mode_inputs(const ControlInputs& in, int n_imu, const Edge& e) const;
  void hold_obstacle(ModeInputs& mi, const ControlInputs& in, const Edge& e);  // held_
  BladeLawInput blade_input(const ControlInputs& in,
                            const Body& b,
                            const Edge& e,
                            const TractionOutput& tr,
                            double c_Ld,
                            bool path_usable) const;
  // 5b. The design floor and finishing (design_law.hpp): returns the reference rate to follow.
  double follow_design(const ControlInputs& in,
                       const Edge& e,
                       const Body& b,
                       const TractionOutput& tr,
                       double c_Ld,
                       bool auto_active,
                       const BladeLawOutput& bo,
                       double dt);  // design_, blade_
  BladeCommand position_control(const BladeLawOutput& bo,
                                double zdot_d,
                                const Edge& e,
                                const Body& b,
                                double dt);  // blade_, position_
  void write_status(const ControlInputs& in,
                    const ModeOutputs& mo,
                    const TractionOutput& tr,
                    const BladeLawOutput& bo,
                    double c_Ld,
                    const BladeCommand& cmd);
  void write_vehicle_state(const Body& b, const Edge& e);

  ControlParams p_;
  Localization loc_;
  TractionEstimator traction_;
  BladeLaw blade_;
  BladePositionController position_;
  ModeLogic modes_;
  DesignLaw design_;
  ControlOutputs out_;
  std::optional<double> last_imu_t_;  // [s] newest IMU sample taken
  std::optional<double> last_t_;      // [s] previous cycle
  Eigen::Vector3d f_lp_ = Eigen::Vector3d(0.0, 0.0, 9.81);
  std::uint64_t imu_samples_ = 0;
  // The forward speed is not observed: the filter dead-reckons with no fix fused or offered
  // (Localization::gnss_absent). Then the slip is not measured, and with
  // LocalizationParams::track_aiding the tracks stand in for the speed; the slip they assume is
  // the mean of the two last measured (held while the slip is not measured).
  bool speed_unobserved_ = false;
  double slip_held_ = 0.0;           // [-] in [0, 0.5]
  double last_track_aid_t_ = kNever;  // [s]
  double beta_hat_ = 0.0;     // [rad] filtered lift joint angle (position.beta_filter_gain)
  double beta_hat_t_ = kNever;  // [s] instant of the last sample it took
  // The near obstacle held in AUTO (ModeParams::obstacle_hold_distance).
  struct HeldObstacle {
    bool active = false;
    Eigen::Vector2d p_I = Eigen::Vector2d::Zero();  // [m] its place on the path in I
    Eigen::Vector2d dir_I = Eigen::Vector2d::UnitX();  // heading of the path that reported it
  } held_;
};

}  // namespace dozer::control
