#include "dozer/control/traction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dozer::control {

double eq12_force(double dp_m, const DriveParams& p) {
  const double d_t = 2.0 * p.wheel_radius;
  return p.gear_ratio * p.relative_displacement * p.max_displacement / (d_t * std::numbers::pi) *
         dp_m * p.hydromech_efficiency;
}

double eq14_kappa(double u, double u_thr) { return u_thr / std::max(u_thr, std::abs(u)); }

double eq15_slip(double v, double omega_w, double wheel_radius) {
  const double av = std::abs(v);
  const double aw = wheel_radius * std::abs(omega_w);
  if (av <= aw) return aw > 0.0 ? 1.0 - av / aw : 0.0;
  return -1.0 + aw / av;
}

TractionEstimator::TractionEstimator(const DriveParams& drive, const LoadFilterParams& filter,
                                     const SlipParams& slip)
    : drive_(drive), filter_(filter), slip_(slip) {}

void TractionEstimator::reset(double c_L_filtered) {
  out_.c_L_filtered = c_L_filtered;
  first_ = false;
}

const TractionOutput& TractionEstimator::step(const TractionInput& in, double dt) {
  // Eq. 12 and c_L.
  out_.force = eq12_force(in.dp_left, drive_) + eq12_force(in.dp_right, drive_);
  out_.c_L = out_.force / drive_.weight();

  // Pitch acceleration: differentiated pitch rate, low-passed.
  const double pitch_rate = in.w_V.y();
  if (!first_ && dt > 0.0) {
    const double raw = (pitch_rate - last_pitch_rate_) / dt;
    const double a = dt / (filter_.pitch_accel_tau + dt);
    out_.pitch_accel += a * (raw - out_.pitch_accel);
  }
  last_pitch_rate_ = pitch_rate;

  // Eq. 13–14.
  const double d_omega = std::abs(in.omega_left - in.omega_right);
  out_.alpha = eq14_kappa(pitch_rate, filter_.thr_pitch_rate) *
               eq14_kappa(out_.pitch_accel, filter_.thr_pitch_accel) *
               eq14_kappa(d_omega, filter_.thr_track_diff) *
               eq14_kappa(in.a_ext, filter_.thr_a_ext) * filter_.alpha0;
  if (first_) {
    out_.c_L_filtered = out_.c_L;
  } else {
    out_.c_L_filtered = (1.0 - out_.alpha) * out_.c_L_filtered + out_.alpha * out_.c_L;
  }

  // Eq. 15: each track's ground speed from the body velocity and rate at the track's contact
  // centre line (y = ±B/2), against the sprocket's r_w ω_w.
  const double half = 0.5 * drive_.gauge;
  const Eigen::Vector3d r_L = drive_.r_VT_V + Eigen::Vector3d(0.0, half, 0.0);
  const Eigen::Vector3d r_R = drive_.r_VT_V - Eigen::Vector3d(0.0, half, 0.0);
  const double v_L = (in.v_V + in.w_V.cross(r_L)).x();
  const double v_R = (in.v_V + in.w_V.cross(r_R)).x();
  auto slip = [&](double v, double w) {
    if (std::abs(v) < slip_.min_wheel_speed && drive_.wheel_radius * std::abs(w) < slip_.min_wheel_speed) return 0.0;
    return eq15_slip(v, w, drive_.wheel_radius);
  };
  // A speed nothing observes (dead reckoning) measures no slip: the low-passed slips decay to 0.
  out_.slip_observed = in.speed_sigma <= slip_.max_speed_sigma;  // NaN: not observed
  const double s_L = out_.slip_observed ? slip(v_L, in.omega_left) : 0.0;
  const double s_R = out_.slip_observed ? slip(v_R, in.omega_right) : 0.0;
  const double prev_L = out_.slip_left, prev_R = out_.slip_right;
  if (first_ || dt <= 0.0) {
    out_.slip_left = s_L;
    out_.slip_right = s_R;
    out_.slip_rate_left = out_.slip_rate_right = 0.0;
  } else {
    const double a = 1.0 - std::exp(-dt / slip_.tau);
    out_.slip_left += a * (s_L - out_.slip_left);
    out_.slip_right += a * (s_R - out_.slip_right);
    out_.slip_rate_left = (out_.slip_left - prev_L) / dt;
    out_.slip_rate_right = (out_.slip_right - prev_R) / dt;
  }
  out_.v_track = track_speed(in.omega_left, in.omega_right, drive_.wheel_radius);
  first_ = false;
  return out_;
}

}  // namespace dozer::control
