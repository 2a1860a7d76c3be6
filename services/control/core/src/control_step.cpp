#include "dozer/control/control_step.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::control {

ControlStep::ControlStep(const ControlParams& params)
    : p_(params),
      loc_(params.localization),
      traction_(params.drive, params.load_filter, params.slip),
      blade_(params.blade),
      position_(params.linkage, params.valve, params.position),
      modes_(params.modes) {}

const ControlOutputs& ControlStep::step(const ControlInputs& in) {
  const double dt = last_t_ ? std::max(0.0, in.t - *last_t_) : p_.period;
  last_t_ = in.t;

  // 1. Localization: predict per IMU sample, then the GNSS epoch of this cycle.
  const int n_imu = std::clamp(in.imu_count, 0, ControlInputs::kMaxImu);
  for (int k = 0; k < n_imu; ++k) {
    const ImuSample& s = in.imu[static_cast<std::size_t>(k)];
    const double dt_imu = last_imu_t_ ? s.t - *last_imu_t_ : 0.0;
    const double a = last_imu_t_ ? 1.0 - std::exp(-std::max(0.0, dt_imu) / p_.init_accel_tau) : 1.0;
    if (s.m.f_V.allFinite()) f_lp_ += a * (s.m.f_V - f_lp_);
    if (last_imu_t_ && dt_imu > 0.0 && dt_imu < 0.1) {
      loc_.predict(s.m, dt_imu);
      if (++imu_samples_ % static_cast<std::uint64_t>(p_.nhc_every) == 0)
        loc_.update_nonholonomic();
    }
    last_imu_t_ = s.t;
  }
  const bool usable_fix = in.gnss_new && (in.gnss.quality == FixQuality::kRtkFixed ||
                                          in.gnss.quality == FixQuality::kRtkFloat);
  if (!loc_.initialized()) {
    if (usable_fix && in.heading_new && last_imu_t_) {
      const Eigen::Vector3d b = p_.localization.baseline_V.normalized();
      // The heading is the baseline's yaw; the body yaw differs by the baseline's yaw in V.
      loc_.initialize_from(f_lp_, in.heading.yaw_I - std::atan2(b.y(), b.x()), in.gnss.p_IA_I,
                           true);
    }
  } else {
    if (in.gnss_new) loc_.update_gnss(in.gnss);
    if (in.heading_new) loc_.update_heading(in.heading);
  }
  const Localization::State& x = loc_.state();
  const Eigen::Matrix3d R_IV = x.q_IV.toRotationMatrix();
  const Eigen::Vector3d w_V = loc_.w_IV_V();

  // 2. Edge forward kinematics in I and its velocity, from the filtered lift angle.
  if (std::isfinite(in.can.beta) && std::isfinite(in.can.beta_rate) &&
      in.can.t_lift != beta_hat_t_) {
    const double dtb = in.can.t_lift - beta_hat_t_;
    if (dtb > 0.0 && dtb < 0.1) {
      const double predicted = beta_hat_ + in.can.beta_rate * dtb;
      beta_hat_ = predicted + p_.position.beta_filter_gain * (in.can.beta - predicted);
    } else {
      beta_hat_ = in.can.beta;  // first sample or after a gap
    }
    beta_hat_t_ = in.can.t_lift;
  }
  const double beta = std::isfinite(in.can.beta) ? beta_hat_ : in.can.beta;
  const Eigen::Vector3d e_V = p_.linkage.edge_V(beta);
  const Eigen::Vector3d p_IE_I = x.p_IV_I + R_IV * e_V;
  const Eigen::Vector3d v_IE_I =
      x.v_IV_I + R_IV * (w_V.cross(e_V) + p_.linkage.edge_V_dbeta(beta) * in.can.beta_rate);

  // 3. Traction (eq. 12–15).
  TractionInput ti;
  ti.dp_left = in.can.dp_left;
  ti.dp_right = in.can.dp_right;
  ti.omega_left = in.can.omega_left;
  ti.omega_right = in.can.omega_right;
  ti.v_V = R_IV.transpose() * x.v_IV_I;
  ti.w_V = w_V;
  ti.a_ext = loc_.a_ext();
  const TractionOutput& tr = traction_.step(ti, dt);

  // 4. Modes.
  ModeInputs mi;
  mi.age_imu = age(in.t, last_imu_t_.value_or(kNever));
  mi.age_can = age(in.t, std::min({in.can.t_lift, in.can.t_hst, in.can.t_rpm}));
  if (in.path.curve != nullptr) mi.age_path = age(in.t, in.path.t_fit);
  mi.path_valid = in.path.valid && in.path.curve != nullptr && !in.path.curve->empty();
  mi.path_rejected = in.path.rejected;
  mi.localization = loc_.status();
  mi.sensors.w_V = n_imu > 0 ? in.imu[static_cast<std::size_t>(n_imu - 1)].m.w_V : loc_.w_IV_V();
  mi.sensors.f_V = n_imu > 0 ? in.imu[static_cast<std::size_t>(n_imu - 1)].m.f_V : loc_.f_IV_V();
  mi.sensors.beta = in.can.beta;
  mi.sensors.beta_rate = in.can.beta_rate;
  mi.sensors.t_beta = in.can.t_lift;
  mi.sensors.dp_left = in.can.dp_left;
  mi.sensors.dp_right = in.can.dp_right;
  mi.sensors.omega_left = in.can.omega_left;
  mi.sensors.omega_right = in.can.omega_right;
  mi.sensors.joystick = in.can.joystick;
  mi.engage = in.op.engage;
  mi.carrying = blade_.output().subtask == Subtask::kCarrying;
  mi.loop_overrun = in.loop_overrun;
  const ModeOutputs& mo = modes_.step(mi, dt);
  if (mo.engaged_now) {
    blade_.engage(p_IE_I);
    position_.reset();
    traction_.reset(tr.c_L_filtered);
  }
  if (mo.disengaged_now || !mo.auto_active) blade_.disengage();

  // 5. Blade law (eq. 7–11).
  const double c_Ld = std::clamp(in.op.c_Ld, 0.0, p_.c_Ld_max);
  BladeLawInput bi;
  bi.p_IE_I = p_IE_I;
  bi.v_IE_I = v_IE_I;
  bi.v_track = tr.v_track;
  bi.c_L_hat = tr.c_L_filtered;
  bi.c_Ld = c_Ld;
  bi.slip_left = tr.slip_left;
  bi.slip_right = tr.slip_right;
  bi.slip_rate_left = tr.slip_rate_left;
  bi.slip_rate_right = tr.slip_rate_right;
  bi.feedforward = in.op.feedforward;
  bi.path.curve = in.path.curve;
  bi.path.start_I = in.path.start_I;
  bi.path.heading = in.path.heading;
  bi.path.t_fit = in.path.t_fit;
  bi.path.usable = mo.feedforward_allowed;
  const BladeLawOutput& bo = blade_.step(bi, dt);

  // 6. Blade position control.
  double u = 0.0;
  double z_edge = p_IE_I.z();
  if (mo.auto_active) {
    // Reference anti-windup: z_d may lead the edge by at most max_reference_lead (e.g. the
    // edge resting on frozen ground while the law asks for more depth).
    const double lead = bo.z_d - z_edge;
    if (std::abs(lead) > p_.max_reference_lead) {
      blade_.hold_reference(z_edge + std::copysign(p_.max_reference_lead, lead));
    }
    PositionControlInput pi;
    pi.z_d = blade_.output().z_d;
    pi.zdot_d = bo.zdot_d;
    pi.beta = beta;
    pi.q_IV = x.q_IV;
    pi.p_IV_I = x.p_IV_I;
    pi.v_IV_I = x.v_IV_I;
    pi.w_IV_V = w_V;
    const PositionControlOutput& po = position_.step(pi, dt);
    u = po.u;
    z_edge = po.z_edge;
  }

  // 7. Outputs.
  out_.send_valve = mo.send_valve;
  out_.valve = mo.auto_active ? u : 0.0;
  out_.mode = mo.mode;
  out_.subtask = blade_.output().subtask;
  out_.fault_flags = mo.fault_flags;
  out_.c_L_raw = tr.c_L;
  out_.c_L_filtered = tr.c_L_filtered;
  out_.alpha = tr.alpha;
  out_.c_Ld = c_Ld;
  out_.slip_left = tr.slip_left;
  out_.slip_right = tr.slip_right;
  out_.distance = bo.distance;
  out_.z_d = blade_.output().z_d;
  out_.zdot_d = bo.zdot_d;
  out_.z_G = bo.z_G;
  out_.dzG_ds = bo.dzG_ds;
  out_.z_edge = z_edge;
  out_.feedforward_enabled = in.op.feedforward;
  out_.feedforward_active = bo.feedforward_active && mo.auto_active;
  out_.q_IV = x.q_IV;
  out_.p_IV_I = x.p_IV_I;
  out_.v_IV_I = x.v_IV_I;
  out_.w_IV_V = w_V;
  out_.a_IV_V = loc_.a_IV_V();
  out_.pose_covariance = loc_.pose_covariance_I();
  out_.p_IE_I = p_IE_I;
  out_.q_IE = x.q_IV * Eigen::Quaterniond(Eigen::AngleAxisd(-beta, Eigen::Vector3d::UnitY()));
  out_.speed_V = ti.v_V.x();
  out_.gnss_quality = loc_.last_quality();
  out_.localization = loc_.status();
  return out_;
}

}  // namespace dozer::control
