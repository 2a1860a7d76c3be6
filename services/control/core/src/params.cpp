#include "dozer/control/params.hpp"

#include <cmath>

#include "dozer/config/eigen.hpp"

namespace dozer::control {

using config::non_negative;
using config::positive;
using config::Check;
using config::Range;

void read(const config::Node& n, LocalizationParams& p) {
  n.get("gyro_noise", p.gyro_noise, positive());
  n.get("accel_noise", p.accel_noise, positive());
  n.get("gyro_bias_walk", p.gyro_bias_walk, non_negative());
  n.get("accel_bias_walk", p.accel_bias_walk, non_negative());
  n.get("gravity", p.gravity, Range{9.7, 9.9});
  n.get("k_adapt", p.k_adapt, non_negative());
  n.get("a0", p.a0, non_negative());
  n.get("adapt_window", p.adapt_window, Range{1, 256});
  n.get("nhc_sigma_lateral", p.nhc_sigma_lateral, positive());
  n.get("nhc_sigma_vertical", p.nhc_sigma_vertical, positive());
  n.get("nhc_max_yaw_sigma", p.nhc_max_yaw_sigma, positive());
  n.get("heading_sigma", p.heading_sigma, positive());
  n.get("sigma_floor_rtk_fixed", p.sigma_floor_rtk_fixed, positive());
  n.get("sigma_floor_rtk_float", p.sigma_floor_rtk_float, positive());
  n.get("sigma_floor_dgps", p.sigma_floor_dgps, positive());
  n.get("sigma_floor_single", p.sigma_floor_single, positive());
  n.get("use_single", p.use_single);
  n.get("use_float", p.use_float);
  n.get("track_aiding", p.track_aiding);
  n.get("track_speed_sigma_slip", p.track_speed_sigma_slip, positive());
  n.get("track_speed_sigma", p.track_speed_sigma, positive());
  n.get("track_speed_period", p.track_speed_period, positive());
  n.get("gate_track_speed", p.gate_track_speed, positive());
  n.get("gate_gnss", p.gate_gnss, positive());
  n.get("gate_heading", p.gate_heading, positive());
  n.get("gate_max_rejects", p.gate_max_rejects, Range{1, 1000});
  n.get("init_sigma_attitude", p.init_sigma_attitude, positive());
  n.get("init_sigma_yaw", p.init_sigma_yaw, positive());
  n.get("init_sigma_position", p.init_sigma_position, positive());
  n.get("init_sigma_velocity", p.init_sigma_velocity, positive());
  n.get("init_sigma_gyro_bias", p.init_sigma_gyro_bias, positive());
  n.get("init_sigma_accel_bias", p.init_sigma_accel_bias, positive());
  n.get("ok_sigma_position", p.ok_sigma_position, positive());
  n.get("ok_sigma_yaw", p.ok_sigma_yaw, positive());
  n.get("gnss_timeout", p.gnss_timeout, positive());
  n.get("gnss_latency", p.gnss_latency, Range{0.0, 0.5});
  n.get("dead_reckoning_limit", p.dead_reckoning_limit, positive());
}

// The machine's part of DriveParams comes from the machine description (control::apply).
void read(const config::Node& n, DriveParams& p) { n.get("gravity", p.gravity, Range{9.7, 9.9}); }

void read(const config::Node& n, LoadFilterParams& p) {
  n.get("alpha0", p.alpha0, Range{1e-6, 1.0});
  n.get("thr_pitch_rate", p.thr_pitch_rate, positive());
  n.get("thr_pitch_accel", p.thr_pitch_accel, positive());
  n.get("thr_track_diff", p.thr_track_diff, positive());
  n.get("thr_a_ext", p.thr_a_ext, positive());
  n.get("pitch_accel_tau", p.pitch_accel_tau, positive());
}

void read(const config::Node& n, SlipParams& p) {
  n.get("tau", p.tau, positive());
  n.get("min_wheel_speed", p.min_wheel_speed, non_negative());
  n.get("max_speed_sigma", p.max_speed_sigma, positive());
}

void read(const config::Node& n, BladeLawParams& p) {
  n.get("dig_slope", p.dig_slope, Range{-0.5, 0.0});
  n.get("ramp_distance", p.ramp_distance, non_negative());
  n.get("c_L0_ratio", p.c_L0_ratio, Range{0.0, 1.0});
  n.get("c_L1_ratio", p.c_L1_ratio, Range{0.0, 1.0});
  n.expect(p.c_L1_ratio < p.c_L0_ratio, "c_L1_ratio", "must be < c_L0_ratio");
  n.get("max_loading_distance", p.max_loading_distance, non_negative());
  n.get("k_f", p.k_f, positive());
  n.get("k_s", p.k_s, non_negative());
  n.get("s0", p.s0, Range{0.0, 1.0});
  n.get("eps_plus", p.eps_plus, positive());
  n.get("eps_minus", p.eps_minus, positive());
  n.expect(p.eps_plus < p.eps_minus, "eps_plus", "must be < eps_minus (eq. 11)");
  n.get("zdot_max", p.zdot_max, positive());
  n.get("slope_window", p.slope_window, Range{0.0, 5.0});
  n.get("slope_lag_down", p.slope_lag_down, Range{0.0, 5.0});
  n.expect(p.slope_lag_down <= p.slope_window, "slope_lag_down", "must be <= slope_window");
  n.get("slope_step_grade", p.slope_step_grade, Range{0.0, 5.0});
  n.get("slope_step_lag", p.slope_step_lag, Range{0.0, 5.0});
  n.get("slope_step_follow", p.slope_step_follow);
  n.expect(p.slope_step_grade == 0.0 || p.slope_step_lag <= p.slope_window, "slope_step_lag",
           "must be <= slope_window");
  n.expect(p.slope_step_grade == 0.0 || p.slope_lag_down == 0.0, "slope_step_grade",
           "must be 0 while slope_lag_down > 0 (alternatives)");
  n.expect(p.slope_step_grade == 0.0 || p.slope_window > 0.0, "slope_step_grade",
           "needs slope_window > 0 (it lags the window's step part)");
  n.get("slope_handover_length", p.slope_handover_length, Range{0.0, 10.0});
  n.get("slope_handover_max_up", p.slope_handover_max_up, Range{0.0, 1.0});
  n.get("slope_handover_max_down", p.slope_handover_max_down, Range{0.0, 1.0});
  n.get("slope_handover_rise_length", p.slope_handover_rise_length, Range{0.0, 10.0});
  n.get("slope_handover_rise_min", p.slope_handover_rise_min, Range{0.0, 1.0});
  n.get("grade_gain", p.grade_gain, Range{0.0, 3.0});
  n.get("grade_lookahead", p.grade_lookahead, Range{0.0, 5.0});
}

void read(const config::Node& n, PositionControlParams& p) {
  n.get("k_p", p.k_p, non_negative());
  n.get("k_i", p.k_i, non_negative());
  n.get("integral_limit", p.integral_limit, non_negative());
  n.get("deadband_zone", p.deadband_zone, Range{0.0, 0.5});
  n.get("limit_margin", p.limit_margin, non_negative());
  n.get("pitch_compensation", p.pitch_compensation);
  n.get("spool_lead", p.spool_lead, Range{0.0, 10.0});
  n.get("beta_filter_gain", p.beta_filter_gain, Range{1e-3, 1.0});
}

void read(const config::Node& n, ModeParams& p) {
  // Ages and timeouts must be finite: `.inf` would mean "never stale".
  const auto finite_positive =
      Check{[](double v) { return std::isfinite(v) && v > 0.0; }, "a timeout must be finite and > 0 [s]"};
  const auto finite_non_negative =
      Check{[](double v) { return std::isfinite(v) && v >= 0.0; }, "must be finite and >= 0 [s]"};
  n.get("max_age_imu", p.max_age_imu, finite_positive);
  n.get("max_age_can", p.max_age_can, finite_positive);
  n.get("max_age_path", p.max_age_path, finite_positive);
  n.get("max_dead_reckoning", p.max_dead_reckoning, finite_non_negative);
  n.get("max_edge_error", p.max_edge_error, Range{1e-3, 100.0});
  n.get("edge_sigmas", p.edge_sigmas, Range{0.0, 10.0});  // 0: off
  n.get("joystick_threshold", p.joystick_threshold, Range{0.0, 1.0});
  n.get("fault_clear_time", p.fault_clear_time, finite_non_negative);
  n.get("obstacle_stop_distance", p.obstacle_stop_distance, Range{0.0, 50.0});
  n.get("obstacle_max_blind", p.obstacle_max_blind, Range{0.1, 60.0});
  n.get("obstacle_hold_distance", p.obstacle_hold_distance, Range{0.0, 50.0});
  n.get("operator_timeout", p.operator_timeout, finite_positive);
  n.get("operator_future_tolerance", p.operator_future_tolerance, finite_positive);
  n.get("operator_takeover", p.operator_takeover, finite_positive);
  n.expect(p.operator_takeover >= p.operator_timeout, "operator_takeover", "must be >= operator_timeout");
  n.get("max_abs_pressure", p.max_abs_pressure, positive());
  n.get("max_abs_wheel_speed", p.max_abs_wheel_speed, positive());
  n.get("beta_margin", p.beta_margin, non_negative());
  n.get("max_beta_rate", p.max_beta_rate, positive());
  n.get("max_abs_gyro", p.max_abs_gyro, positive());
  n.get("max_abs_accel", p.max_abs_accel, positive());
}

void read(const config::Node& n, DesignLawParams& p) {
  n.get("enabled", p.enabled);
  n.get("edge_points", p.edge_points, Range{2, 33});
  n.get("finish_tolerance", p.finish_tolerance, Range{0.0, 1.0});
  n.get("finish_exit", p.finish_exit, Range{0.0, 2.0});
  n.expect(p.finish_exit >= p.finish_tolerance, "finish_exit", "must be >= finish_tolerance");
  n.get("finish_lookahead", p.finish_lookahead, Range{0.0, 20.0});
  n.get("finish_max_lift", p.finish_max_lift, Range{0.0, 2.0});
  n.get("max_age", p.max_age, Range{0.1, 86400.0});
  n.get("clearance_target", p.clearance_target, Range{0.0, 0.5});
}

void read(const config::Node& n, ControlParams& p) {
  n.get("period", p.period, Range{1e-4, 0.1});
  n.get("c_Ld_default", p.c_Ld_default, Range{0.0, 1.0});
  n.get("c_Ld_max", p.c_Ld_max, Range{0.0, 1.0});
  n.get("nhc_every", p.nhc_every, Range{1, 1000});
  n.get("init_accel_tau", p.init_accel_tau, positive());
  n.get("max_reference_lead", p.max_reference_lead, positive());
  n.get("localization", p.localization);
  n.get("drive", p.drive);
  n.get("load_filter", p.load_filter);
  n.get("slip", p.slip);
  n.get("blade", p.blade);
  n.get("position", p.position);
  n.get("modes", p.modes);
  n.get("design", p.design);
}

}  // namespace dozer::control
