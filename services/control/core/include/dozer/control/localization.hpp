// RTK-GNSS + IMU localization of the vehicle body V in the worksite frame I (paper §III.A).
//
// Nominal state (eq. 1, 16 elements): q_IV (rotation V→I, unit quaternion), b_g (gyro bias,
// [rad/s], in V), p_IV_I ([m]), v_IV_I ([m/s]), b_a (accelerometer bias, [m/s²], in V).
// An error-state EKF runs over the 15-dim error δx = [δθ, δb_g, δp, δv, δb_a] with the attitude
// error on the right: R_IV = R̂_IV Exp(δθ) (δθ in V).
//
// Prediction from the IMU (gyro w_V [rad/s], specific force f_V [m/s²], both in V):
//   R ← R Exp((w − b_g) dt);  a_I = R (f − b_a) + g_I;  p ← p + v dt + ½ a_I dt²;  v ← v + a_I dt
// with the accelerometer process noise adapted online (eq. 2–4): U_k = A_k U, where the
// accelerometer entries of A_k are 1 + k_adapt (â_ext − a_0) when â_ext > a_0, else 1, and
// â_ext = (1/L) Σ | ‖f_k‖ − ‖g‖ | over the last L samples.
// Updates: GNSS position of the main antenna (lever arm r_VA_V), dual-antenna heading (yaw in I of
// a baseline fixed in V), and nonholonomic pseudo-measurements (no lateral / vertical velocity
// of the track contact centre in V). GNSS and heading innovations are Mahalanobis-gated.
//
// Real-time contract: every method after construction is allocation-, lock- and exception-free
// (fixed-size Eigen). No clock reads: dt is explicit. WGS84 → I conversion happens outside
// (dozer::geometry::WorksiteFrame, common/geometry).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dozer/machine/machine.hpp"

#include <array>
#include <cstdint>
#include <limits>

namespace dozer::control {

// GGA fix quality indicator (values as in NMEA and VehicleState GNSS_*).
enum class FixQuality : std::uint8_t { kNone = 0, kSingle = 1, kDgps = 2, kRtkFixed = 4, kRtkFloat = 5 };

// Localization status (values as in VehicleState LOC_*).
enum class LocStatus : std::uint8_t {
  kUninitialized = 0,
  kConverging = 1,
  kOk = 2,
  kDeadReckoning = 3,  // no GNSS for longer than gnss_timeout: IMU + nonholonomic only
  kFailed = 4,         // non-finite state or covariance, or dead reckoning for too long
};

struct ImuInput {
  Eigen::Vector3d w_V = Eigen::Vector3d::Zero();  // [rad/s] measured angular rate in V
  Eigen::Vector3d f_V = Eigen::Vector3d::Zero();  // [m/s²] measured specific force in V
};

// A GNSS position epoch already expressed in I (see WorksiteFrame).
struct GnssFix {
  Eigen::Vector3d p_IA_I = Eigen::Vector3d::Zero();  // [m] main antenna position in I
  Eigen::Vector3d sigma_enu = Eigen::Vector3d::Zero();  // [m] GST 1σ east, north, up (0: unknown)
  FixQuality quality = FixQuality::kNone;
};

// Dual-antenna heading converted to a yaw in I (ENU: 0 = east, counter-clockwise positive).
struct HeadingFix {
  double yaw_I = 0.0;  // [rad] yaw of the antenna baseline in I
  double sigma = 0.0;  // [rad] 1σ (0: use the parameter default)
};

struct LocalizationParams {
  // Process noise (nominal U): white-noise densities and bias random walks.
  double gyro_noise = 5e-4;        // [rad/s/√Hz]
  double accel_noise = 0.03;       // [m/s²/√Hz]
  double gyro_bias_walk = 2e-5;    // [rad/s/√s]
  double accel_bias_walk = 2e-4;   // [m/s²/√s]
  double gravity = 9.81;           // [m/s²] ‖g‖, g_I = (0, 0, −gravity)
  // Eq. 3–4 adaptation.
  double k_adapt = 20.0;           // [1/(m/s²)] adaptation gain
  double a0 = 0.1;                 // [m/s²] external-acceleration threshold
  int adapt_window = 40;           // L, samples in the â_ext mean (1..256)
  // Geometry (in V).
  // Machine values (defaults: dozer::machine's; set from the machine file by control::apply).
  Eigen::Vector3d r_VA_V = machine::GnssMount{}.p_VA_V;          // [m] IMU → main GNSS antenna lever arm
  Eigen::Vector3d baseline_V = machine::GnssMount{}.baseline_V;  // direction of the heading baseline (unit)
  Eigen::Vector3d r_VN_V = machine::Track{}.p_VT_V();  // [m] IMU → track contact centre (nonholonomic point)
  // Measurement noise.
  double nhc_sigma_lateral = 0.05;   // [m/s] allowed lateral velocity of the contact centre
  double nhc_sigma_vertical = 0.05;  // [m/s] allowed vertical velocity
  double heading_sigma = 0.003;      // [rad] default heading 1σ when HDT comes without one
  // The constraint is linearized in the attitude: it waits until the yaw is known this well
  // (with a 30° yaw error it would otherwise pull the velocity instead of the heading).
  double nhc_max_yaw_sigma = 0.1;    // [rad]
  // GST sigmas are floored per fix quality (a receiver's own sigmas are often optimistic).
  double sigma_floor_rtk_fixed = 0.01;  // [m]
  double sigma_floor_rtk_float = 0.15;  // [m]
  double sigma_floor_dgps = 0.5;        // [m]
  double sigma_floor_single = 2.0;      // [m]
  bool use_single = false;              // use non-RTK fixes at all
  // RTK float: its error wanders by decimetres within seconds (vertical worst), far beyond what
  // the blade needs. false: float fixes are not fused (counted in gnss_skipped) and the filter
  // dead-reckons on the IMU and the nonholonomic constraint, which keeps the height within a
  // few centimetres for about 10 s; the mode logic bounds how long (ModeParams).
  bool use_float = false;
  // Track-speed aiding under dead reckoning (ControlStep, docs/control.md "Slip under dead
  // reckoning"): without a fused fix nothing observes the forward speed and its error grows
  // without bound (σ 0.5 m/s after 10 s of float), and on a grade the height follows it. The
  // sprockets' speed r_w (ω_L + ω_R)/2 with the slip held from before is then a measurement of
  // the contact centre's forward speed, 1σ track_speed_sigma_slip · |v_t| + track_speed_sigma,
  // at most every track_speed_period, gated at gate_track_speed (a stall is not a speed).
  bool track_aiding = true;
  double track_speed_sigma_slip = 0.1;  // [1] the slip's uncertainty while it is not measured
  double track_speed_sigma = 0.02;      // [m/s] plus this
  double track_speed_period = 0.1;      // [s]
  double gate_track_speed = 16.0;       // 1 dof (4σ)
  // Gating (chi-square thresholds) and recovery.
  double gate_gnss = 16.27;     // 3 dof, 99.9 %
  double gate_heading = 10.83;  // 1 dof, 99.9 %
  int gate_max_rejects = 20;    // consecutive GNSS rejections before the filter re-anchors
  // Initial uncertainty (1σ).
  double init_sigma_attitude = 0.02;  // [rad] roll / pitch
  double init_sigma_yaw = 0.6;        // [rad] when no heading was used to initialize
  double init_sigma_position = 0.05;  // [m]
  double init_sigma_velocity = 0.1;   // [m/s]
  double init_sigma_gyro_bias = 2e-3; // [rad/s]
  // [m/s²] residual turn-on bias after the IMU's factory calibration (≈ 1 mg). Roll and pitch
  // cannot be told from a horizontal accelerometer bias while the machine drives straight, so
  // this bounds their σ to about init_sigma_accel_bias / g (1 mrad); the map's point variance
  // grows with range × that σ (docs/control.md).
  double init_sigma_accel_bias = 0.01;
  // Status.
  double ok_sigma_position = 0.10;  // [m] horizontal 1σ below which the filter is OK
  double ok_sigma_yaw = 0.02;       // [rad] yaw 1σ below which the filter is OK
  double gnss_timeout = 0.5;        // [s] no accepted GNSS → dead reckoning
  // [s] how old a GNSS position is when update_gnss gets it: the receiver's output latency
  // (measurement epoch → sentence → this loop). The fix is compared with where the filter had
  // the antenna that long ago: the innovation adds the antenna's propagated motion over the
  // latency (antenna_motion_since), and an HDT heading with the heading that long ago
  // (heading_change_since). 0: a fix counts as current. At most kMotionHistory prediction steps
  // back (0.64 s at 5 ms); docs/control.md "GNSS latency".
  double gnss_latency = 0.0;
  double dead_reckoning_limit = 30.0;  // [s] dead reckoning longer than this → failed
};

// Outcome of one measurement update.
enum class UpdateResult : std::uint8_t { kAccepted, kGated, kSkipped, kReanchored };

class Localization {
 public:
  static constexpr int kN = 15;
  using ErrorVector = Eigen::Matrix<double, kN, 1>;
  using Covariance = Eigen::Matrix<double, kN, kN>;
  static constexpr int kTheta = 0, kBg = 3, kP = 6, kV = 9, kBa = 12;  // error-state offsets

  struct State {  // eq. 1
    Eigen::Quaterniond q_IV = Eigen::Quaterniond::Identity();
    Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
    Eigen::Vector3d p_IV_I = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_IV_I = Eigen::Vector3d::Zero();
    Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  };

  struct Counters {
    std::uint64_t predictions = 0;
    std::uint64_t gnss_accepted = 0;
    std::uint64_t gnss_gated = 0;   // Mahalanobis-rejected GNSS epochs (jumps)
    std::uint64_t gnss_skipped = 0; // no fix / quality not used
    std::uint64_t gnss_reanchored = 0;
    std::uint64_t heading_accepted = 0;
    std::uint64_t heading_gated = 0;
    std::uint64_t nhc_updates = 0;
    std::uint64_t track_speed_accepted = 0;
    std::uint64_t track_speed_gated = 0;
  };

  explicit Localization(const LocalizationParams& params = {});

  // Starts the filter at a known state; `yaw_known` chooses the yaw 1σ (init_sigma_attitude or
  // init_sigma_yaw).
  void initialize(const State& x, bool yaw_known);
  // Starts from a static accelerometer mean (roll, pitch from gravity), a yaw in I and the antenna
  // position (the IMU position follows from the lever arm, and so does its correlation with the
  // attitude uncertainty). Zero biases.
  void initialize_from(const Eigen::Vector3d& f_V_mean, double yaw_I, const Eigen::Vector3d& p_IA_I,
                       bool yaw_known, const Eigen::Vector3d& v_IV_I = Eigen::Vector3d::Zero());
  bool initialized() const { return initialized_; }

  // IMU-driven prediction over dt [s] (> 0).
  void predict(const ImuInput& imu, double dt);
  UpdateResult update_gnss(const GnssFix& fix);
  UpdateResult update_heading(const HeadingFix& fix);
  // Lateral and vertical velocity of the contact centre are zero (uses the last gyro sample).
  UpdateResult update_nonholonomic();
  // The contact centre's forward speed in V is v [m/s] ± sigma (track-speed aiding; uses the
  // last gyro sample), gated at gate_track_speed.
  UpdateResult update_track_speed(double v, double sigma);

  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  // Row-major-ready 6×6 over (x, y, z [m], rx, ry, rz [rad]) in I (attitude error rotated to I).
  Eigen::Matrix<double, 6, 6> pose_covariance_I() const;
  // [m²] variance of the height in I (z_I) of a point fixed in V at r_VP_V [m] (e.g. the blade's
  // cutting edge), from P: J P Jᵀ with J = ∂z/∂δx = e_zᵀ [−R [r_VP_V]× on δθ, I on δp]; the
  // position-attitude correlation is kept. Allocation-free.
  double height_variance(const Eigen::Vector3d& r_VP_V) const;
  // [m²/s²] variance of the forward speed (v_IV_I along x_V) from P's velocity block (the
  // attitude's share, |v| δθ, is left out: under a metre per second it is below 1 mm/s).
  // Eq. 15's slip divides by the track speed, so its 1σ is this 1σ / |v_t|. Allocation-free.
  double forward_speed_variance() const;
  LocStatus status() const;
  const Counters& counters() const { return counters_; }
  double a_ext() const { return a_ext_; }            // eq. 4 [m/s²]
  double accel_adaptation() const { return adapt_; } // eq. 3 a_ij [-]
  // Bias-corrected angular rate [rad/s] and specific force [m/s²] of the last IMU sample, in V.
  const Eigen::Vector3d& w_IV_V() const { return w_V_; }
  const Eigen::Vector3d& f_IV_V() const { return f_V_; }
  // Acceleration of V (gravity removed) in V [m/s²].
  Eigen::Vector3d a_IV_V() const;
  double time_since_gnss() const { return since_gnss_; }
  // [m] the main antenna's displacement in I over the last `age` seconds of prediction, from the
  // IMU propagation alone (updates' corrections are not motion): the running sum at now minus
  // the sum `age` ago, linearly interpolated between prediction steps; clamped to the oldest
  // step kept. Zero before the first prediction, and always with gnss_latency 0 (the history is
  // kept only when it is used). Allocation-free.
  Eigen::Vector3d antenna_motion_since(double age) const;
  // [rad] the change of the heading (heading_model: the GNSS baseline's yaw in I) over the last
  // `age` seconds of prediction, from the same history: an HDT sentence of the epoch is as late
  // as its GGA, so update_heading compares it with the heading that long ago.
  double heading_change_since(double age) const;
  static constexpr int kMotionHistory = 128;  // prediction steps kept for it
  // No fix fused and none offered for longer than gnss_timeout: the receiver gives only fixes
  // that are not used (RTK float without use_float, no fix) or nothing. Not while fixes arrive
  // and are gated: then the fixes still measure the motion and the filter re-anchors to them
  // after gate_max_rejects (track-speed aiding and the slip's "not observed" wait for this).
  bool gnss_absent() const { return since_gnss_ > p_.gnss_timeout && since_gated_ > p_.gnss_timeout; }
  double yaw_sigma() const;  // [rad] 1σ of the yaw about z_I
  FixQuality last_quality() const { return last_quality_; }
  const LocalizationParams& params() const { return p_; }

  // ---- the models, exposed for tests (finite-difference Jacobians) ----
  static State propagate(const State& x, const ImuInput& imu, double dt, double gravity);
  // F = ∂δx'/∂δx of propagate() at x.
  static Covariance transition(const State& x, const ImuInput& imu, double dt);
  static State boxplus(const State& x, const ErrorVector& dx);
  static ErrorVector boxminus(const State& a, const State& b);  // a ⊟ b
  // Measurement models h(x) with their Jacobians H = ∂h/∂δx.
  static Eigen::Vector3d gnss_model(const State& x, const Eigen::Vector3d& r_VA_V,
                                    Eigen::Matrix<double, 3, kN>* H);
  static double heading_model(const State& x, const Eigen::Vector3d& baseline_V,
                              Eigen::Matrix<double, 1, kN>* H);
  static Eigen::Vector2d nhc_model(const State& x, const Eigen::Vector3d& w_meas_V,
                                   const Eigen::Vector3d& r_VN_V, Eigen::Matrix<double, 2, kN>* H);
  // The contact centre's forward velocity in V (the row nhc_model leaves out).
  static double track_speed_model(const State& x, const Eigen::Vector3d& w_meas_V,
                                  const Eigen::Vector3d& r_VN_V, Eigen::Matrix<double, 1, kN>* H);
  // Eq. 3 for a given â_ext.
  static double adaptation(double a_ext, double k_adapt, double a0);

 private:
  // One EKF update of an M-dof measurement whose H is zero outside the error-state blocks in
  // kHBlocks (bit b: columns 3b .. 3b + 2, so kTheta is bit 0 … kBa bit 4).
  template <int M, unsigned kHBlocks>
  bool apply(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, kN>& H,
             const Eigen::Matrix<double, M, M>& R, double gate);
  void inject(const ErrorVector& dx);
  void update_adaptation(const Eigen::Vector3d& f_V);
  // antenna_motion_since's and heading_change_since's history: one prediction step's antenna
  // displacement [m, in I] and heading change [rad].
  void record_motion(const Eigen::Vector3d& d, double d_heading, double dt);
  Eigen::Vector4d motion_since(double age) const;  // (displacement, heading change) over `age`

  LocalizationParams p_;
  State x_;
  Covariance P_ = Covariance::Identity();
  bool initialized_ = false;
  bool anchored_ = false;  // a GNSS epoch was accepted since initialize()
  bool healthy_ = true;
  Counters counters_;
  Eigen::Vector3d w_meas_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_V_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_V_ = Eigen::Vector3d::Zero();
  std::array<double, 256> adapt_ring_{};
  int adapt_count_ = 0;
  int adapt_head_ = 0;
  double adapt_sum_ = 0.0;
  double a_ext_ = 0.0;
  double adapt_ = 1.0;
  double since_gnss_ = std::numeric_limits<double>::infinity();  // [s] since the last GNSS update (+∞: none yet)
  double since_gated_ = std::numeric_limits<double>::infinity();  // [s] since the last gated GNSS epoch
  double dead_reckoning_ = 0.0;
  // motion_since's history: the running sum of the antenna's propagated displacement [m, in I]
  // and of the baseline's heading change [rad] after each prediction step, and the filter time
  // [s] of that step.
  std::array<Eigen::Vector4d, kMotionHistory> motion_sum_ring_{};  // (x, y, z [m], heading [rad])
  std::array<double, kMotionHistory> motion_t_ring_{};
  int motion_head_ = 0;   // next slot to write
  int motion_count_ = 0;  // valid entries
  Eigen::Vector4d motion_sum_ = Eigen::Vector4d::Zero();
  double filter_t_ = 0.0;  // [s] sum of the prediction steps' dt
  int consecutive_rejects_ = 0;
  FixQuality last_quality_ = FixQuality::kNone;
};

}  // namespace dozer::control
