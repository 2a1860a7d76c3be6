#include "dozer/control/control_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dozer::control {

ControlStep::ControlStep(const ControlParams& params)
    : p_(params),
      loc_(params.localization),
      traction_(params.drive, params.load_filter, params.slip),
      blade_(params.blade),
      position_(params.linkage, params.valve, params.position),
      modes_(params.modes),
      design_(params.design, params.blade) {}

const ControlOutputs& ControlStep::step(const ControlInputs& in) {
  const double dt = last_t_ ? std::max(0.0, in.t - *last_t_) : p_.period;
  last_t_ = in.t;
  const int n_imu = std::clamp(in.imu_count, 0, ControlInputs::kMaxImu);

  localize(in, n_imu);  // 1.
  const Body body = body_state();
  const Edge edge = edge_kinematics(in.can, body);                              // 2.
  const TractionOutput& tr = traction_.step(traction_input(in.can, body), dt);  // 3.
  if (tr.slip_observed) slip_held_ = std::clamp(0.5 * (tr.slip_left + tr.slip_right), 0.0, 0.5);
  ModeInputs mi = mode_inputs(in, n_imu, edge);
  hold_obstacle(mi, in, edge);
  const ModeOutputs* mo = &modes_.step(mi, dt);                                  // 4.
  if (mo->engaged_now) {
    blade_.engage(edge.p_IE_I);
    position_.reset();
    traction_.reset(tr.c_L_filtered);
  }
  if (mo->disengaged_now || !mo->auto_active) blade_.disengage();
  const double c_Ld = std::clamp(in.op.c_Ld, 0.0, p_.c_Ld_max);
  const BladeLawOutput& bo =
      blade_.step(blade_input(in, body, edge, tr, c_Ld, mo->feedforward_allowed), dt);   // 5.
  const double zdot_d = follow_design(in, edge, body, tr, c_Ld, mo->auto_active, bo, dt);  // 5b.
  BladeCommand cmd = mo->auto_active ? position_control(bo, zdot_d, edge, body, dt)  // 6.
                                     : BladeCommand{0.0, edge.p_IE_I.z()};
  // A reference or command that is not a number never reaches the valve as a silent 0: FAULT.
  if (mo->auto_active && !(std::isfinite(blade_.output().z_d) && std::isfinite(bo.zdot_d) && std::isfinite(zdot_d) &&
                           std::isfinite(bo.z_G) && std::isfinite(bo.dzG_ds) && std::isfinite(cmd.u))) {
    mo = &modes_.trip(fault::kNonFinite);
    blade_.disengage();
    cmd = BladeCommand{0.0, edge.p_IE_I.z()};
  }
  write_status(in, *mo, tr, bo, c_Ld, cmd);  // 7.
  out_.zdot_d = zdot_d;
  out_.obstacle_distance = mi.obstacle_distance;
  out_.edge_sigma_z = edge.sigma_z;
  const DesignLawOutput& dz = design_.output();
  out_.design_state = dz.state;
  out_.z_design = dz.z_design;
  out_.design_clearance = dz.clearance;
  out_.design_lift = dz.lift;
  if (dz.stale) out_.fault_flags |= fault::kDesignStale;
  if (!tr.slip_observed) out_.fault_flags |= fault::kSlipUnobserved;
  write_vehicle_state(body, edge);
  return out_;
}

// 1. Localization: predict per IMU sample (the accelerometer low-passed for the levelling at
// start-up), then the GNSS epoch of this cycle: it initializes the filter from the first
// usable fix + heading, and updates it afterwards.
void ControlStep::localize(const ControlInputs& in, int n_imu) {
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
  // 1b. Dead reckoning (RTK float not fused, no fix): nothing else observes the forward speed,
  // so the sprockets' speed with the slip held from before stands in for it (and the slip is
  // then not measured: traction_input). docs/control.md "Slip under dead reckoning".
  const LocalizationParams& lp = p_.localization;
  speed_unobserved_ = loc_.initialized() && loc_.status() == LocStatus::kDeadReckoning && loc_.gnss_absent();
  const bool rpm_fresh = age(in.t, in.can.t_rpm) <= p_.modes.max_age_can;
  if (lp.track_aiding && speed_unobserved_ && rpm_fresh && in.t - last_track_aid_t_ >= lp.track_speed_period) {
    const double v_t = track_speed(in.can.omega_left, in.can.omega_right, p_.drive.wheel_radius);
    if (std::isfinite(v_t)) {
      loc_.update_track_speed(v_t * (1.0 - slip_held_), lp.track_speed_sigma_slip * std::abs(v_t) + lp.track_speed_sigma);
      last_track_aid_t_ = in.t;
    }
  }
}

ControlStep::Body ControlStep::body_state() const {
  const Localization::State& x = loc_.state();
  Body b;
  b.q_IV = x.q_IV;
  b.R_IV = x.q_IV.toRotationMatrix();
  b.p_IV_I = x.p_IV_I;
  b.v_IV_I = x.v_IV_I;
  b.v_IV_V = b.R_IV.transpose() * x.v_IV_I;
  b.w_IV_V = loc_.w_IV_V();
  return b;
}

// 2. The edge in I and its velocity, from the lift angle low-passed against its own rate
// (position.beta_filter_gain); a non-finite angle passes through for the mode logic to reject.
ControlStep::Edge ControlStep::edge_kinematics(const CanValues& can, const Body& b) {
  if (std::isfinite(can.beta) && std::isfinite(can.beta_rate) && can.t_lift != beta_hat_t_) {
    const double dtb = can.t_lift - beta_hat_t_;
    if (dtb > 0.0 && dtb < 0.1) {
      const double predicted = beta_hat_ + can.beta_rate * dtb;
      beta_hat_ = predicted + p_.position.beta_filter_gain * (can.beta - predicted);
    } else {
      beta_hat_ = can.beta;  // first sample or after a gap
    }
    beta_hat_t_ = can.t_lift;
  }
  Edge e;
  e.beta = std::isfinite(can.beta) ? beta_hat_ : can.beta;
  const Eigen::Vector3d e_V = p_.linkage.edge_V(e.beta);
  e.p_IE_I = b.p_IV_I + b.R_IV * e_V;
  e.v_IE_I =
      b.v_IV_I + b.R_IV * (b.w_IV_V.cross(e_V) + p_.linkage.edge_V_dbeta(e.beta) * can.beta_rate);
  // The localization's share of the edge height's uncertainty (the lift angle's is the same
  // under fixed and float, so it is left out: the mode logic bounds the drift from the GNSS).
  e.sigma_z = std::sqrt(loc_.height_variance(e_V));
  return e;
}

// 3. Traction (eq. 12–15): HST pressures and sprocket speeds against the filter's motion.
TractionInput ControlStep::traction_input(const CanValues& can, const Body& b) const {
  TractionInput ti;
  ti.dp_left = can.dp_left;
  ti.dp_right = can.dp_right;
  ti.omega_left = can.omega_left;
  ti.omega_right = can.omega_right;
  ti.v_V = b.v_IV_V;
  ti.w_V = b.w_IV_V;
  ti.a_ext = loc_.a_ext();
  // A speed nothing measures (or that the tracks stand in for) is no measure of their slip.
  ti.speed_sigma = speed_unobserved_ ? std::numeric_limits<double>::infinity() : std::sqrt(loc_.forward_speed_variance());
  return ti;
}

// 4b. The near obstacle hold: an obstacle reported within obstacle_hold_distance in AUTO stays
// at its place until AUTO is left (distance along the reporting path's heading ≤ 0 is
// "reached", which the mode logic stops for). Allocation-free.
void ControlStep::hold_obstacle(ModeInputs& mi, const ControlInputs& in, const Edge& e) {
  const Mode m = modes_.output().mode;
  const bool auto_mode = m == Mode::kAutoLoading || m == Mode::kAutoCarrying;
  const double hold = p_.modes.obstacle_hold_distance;
  if (!auto_mode || hold <= 0.0) {
    held_.active = false;
    return;
  }
  if (in.path.obstacle && mi.obstacle_distance <= hold) {
    const PathView& path = in.path.view;
    const Eigen::Vector2d dir(std::cos(path.heading), std::sin(path.heading));
    const Eigen::Vector2d p = path.start_I + dir * in.path.obstacle_s;
    if (p.allFinite() && dir.allFinite()) {
      // The nearest one reported is the one held.
      const bool nearer = !held_.active || (p - e.p_IE_I.head<2>()).dot(dir) <
                                               (held_.p_I - e.p_IE_I.head<2>()).dot(held_.dir_I);
      if (nearer) held_ = {true, p, dir};
    }
  }
  if (!held_.active) return;
  // The hold ends only with AUTO: in AUTO the edge stops obstacle_stop_distance short of it.
  const double d = (held_.p_I - e.p_IE_I.head<2>()).dot(held_.dir_I);
  mi.obstacle_distance = std::min(mi.obstacle_distance, std::max(0.0, d));
}

// 4. What the mode logic judges: the inputs' ages, the path's state, the newest raw sensor
// values (plausibility) and the operator. Called before this cycle's blade law step.
ModeInputs ControlStep::mode_inputs(const ControlInputs& in, int n_imu, const Edge& e) const {
  ModeInputs mi;
  mi.age_imu = age(in.t, last_imu_t_.value_or(kNever));
  mi.age_can = age(in.t, std::min({in.can.t_lift, in.can.t_hst, in.can.t_rpm}));
  const PathView& path = in.path.view;
  if (path.curve != nullptr) mi.age_path = age(in.t, path.t_fit);
  mi.path_valid = in.path.valid && path.curve != nullptr && !path.curve->empty();
  mi.path_rejected = in.path.rejected;
  // The obstacle: its s on the path minus the edge's s now (the machine moved since the fit).
  // Non-finite is "reached" (0), never "clear".
  mi.age_obstacle = age(in.t, path.t_fit);
  if (in.path.obstacle) {
    const Eigen::Vector2d dir(std::cos(path.heading), std::sin(path.heading));
    const double d = in.path.obstacle_s - (e.p_IE_I.head<2>() - path.start_I).dot(dir);
    mi.obstacle_distance = std::isfinite(d) ? std::max(0.0, d) : 0.0;
  }
  mi.localization = loc_.status();
  mi.edge_sigma_z = e.sigma_z;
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
  mi.engage_edges = in.op.engage_edges;
  mi.age_operator = age(in.t, in.op.t_stamp);
  mi.carrying = blade_.output().subtask == Subtask::kCarrying;
  mi.loop_overrun = in.loop_overrun;
  mi.sensor_faults = in.sensor_faults;
  return mi;
}

// 5. Blade law (eq. 7–11) input: the edge, traction, target and the path (feedforward only
// when the mode logic allows it).
BladeLawInput ControlStep::blade_input(const ControlInputs& in,
                                       const Body& b,
                                       const Edge& e,
                                       const TractionOutput& tr,
                                       double c_Ld,
                                       bool path_usable) const {
  BladeLawInput bi;
  bi.p_IE_I = e.p_IE_I;
  bi.v_IE_I = e.v_IE_I;
  bi.v_track = tr.v_track;
  bi.c_L_hat = tr.c_L_filtered;
  bi.c_Ld = c_Ld;
  bi.slip_left = tr.slip_left;
  bi.slip_right = tr.slip_right;
  bi.slip_rate_left = tr.slip_rate_left;
  bi.slip_rate_right = tr.slip_rate_right;
  bi.feedforward = in.op.feedforward;
  bi.path = in.path.view;
  bi.path.usable = path_usable;
  // Grade prediction: the tracks' contact middle, behind the edge along the body's heading.
  const Eigen::Vector3d p_IT_I = b.p_IV_I + b.R_IV * p_.drive.r_VT_V;
  const Eigen::Vector2d fwd = b.R_IV.col(0).head<2>();
  const double n = fwd.norm();
  bi.track_behind_edge = n > 1e-6 ? (e.p_IE_I - p_IT_I).head<2>().dot(fwd / n) : 0.0;
  bi.track_length = p_.drive.track_length;
  return bi;
}

// 5b. The design (design_law.hpp): z_d = max(the law's z_d, the design floor at the edge), or in
// finishing the floor plus the load/slip guard's lift. The law integrates on from there.
double ControlStep::follow_design(const ControlInputs& in,
                                  const Edge& e,
                                  const Body& b,
                                  const TractionOutput& tr,
                                  double c_Ld,
                                  bool auto_active,
                                  const BladeLawOutput& bo,
                                  double dt) {
  DesignLawInput di;
  di.grid = in.design.grid;
  di.t = in.t;
  di.t_confirmed = in.design.t_confirmed;
  di.auto_active = auto_active && bo.subtask != Subtask::kNone;
  di.p_IE_I = e.p_IE_I;
  di.v_IE_I = e.v_IE_I;
  di.R_IV = b.R_IV;
  di.path = in.path.view;
  di.path.usable = bo.feedforward_active;
  di.v_track = tr.v_track;
  di.c_L_hat = tr.c_L_filtered;
  di.c_Ld = c_Ld;
  di.slip_max = std::max(tr.slip_left, tr.slip_right);
  di.slip_rate_max = std::max(tr.slip_rate_left, tr.slip_rate_right);
  di.z_d = blade_.output().z_d;
  di.zdot_d = bo.zdot_d;
  const DesignLawOutput& dz = design_.step(di, dt);
  if (dz.state == DesignState::kClamped || dz.state == DesignState::kFinishing) {
    blade_.hold_reference(dz.z_d);
    return dz.zdot_d;
  }
  return bo.zdot_d;
}

// 6. Blade position control in AUTO: reference anti-windup, then IK with pitch compensation.
ControlStep::BladeCommand ControlStep::position_control(const BladeLawOutput& bo,
                                                        double zdot_d,
                                                        const Edge& e,
                                                        const Body& b,
                                                        double dt) {
  // Reference anti-windup: z_d may lead the edge by at most max_reference_lead (e.g. the edge
  // resting on frozen ground while the law asks for more depth).
  const double z_edge = e.p_IE_I.z();
  const double lead = bo.z_d - z_edge;
  if (std::abs(lead) > p_.max_reference_lead) {
    blade_.hold_reference(z_edge + std::copysign(p_.max_reference_lead, lead));
  }
  // The design floor has the last word: nothing lowers z_d below it (design_law.hpp).
  const double floor = design_.output().z_floor;
  if (design_.output().state != DesignState::kNone && blade_.output().z_d < floor) {
    blade_.hold_reference(floor);
  }
  PositionControlInput pi;
  pi.z_d = blade_.output().z_d;
  pi.zdot_d = zdot_d;
  pi.beta = e.beta;
  pi.q_IV = b.q_IV;
  pi.p_IV_I = b.p_IV_I;
  pi.v_IV_I = b.v_IV_I;
  pi.w_IV_V = b.w_IV_V;
  const PositionControlOutput& po = position_.step(pi, dt);
  return BladeCommand{po.u, po.z_edge};
}

// 7. Outputs: valve and status (ControlStatus) ...
void ControlStep::write_status(const ControlInputs& in,
                               const ModeOutputs& mo,
                               const TractionOutput& tr,
                               const BladeLawOutput& bo,
                               double c_Ld,
                               const BladeCommand& cmd) {
  out_.send_valve = mo.send_valve;
  out_.valve = mo.auto_active ? cmd.u : 0.0;
  out_.mode = mo.mode;
  out_.subtask = blade_.output().subtask;
  out_.fault_flags = mo.fault_flags;
  out_.c_L_raw = tr.c_L;
  out_.c_L_filtered = tr.c_L_filtered;
  out_.alpha = tr.alpha;
  out_.c_Ld = c_Ld;
  out_.slip_left = tr.slip_left;
  out_.slip_observed = tr.slip_observed;
  out_.slip_right = tr.slip_right;
  out_.distance = bo.distance;
  out_.z_d = blade_.output().z_d;
  out_.zdot_d = bo.zdot_d;
  out_.z_G = bo.z_G;
  out_.dzG_ds = bo.dzG_ds;
  out_.z_edge = cmd.z_edge;
  out_.feedforward_enabled = in.op.feedforward;
  out_.feedforward_active = bo.feedforward_active && mo.auto_active;
}

// ... and the vehicle state (VehicleState).
void ControlStep::write_vehicle_state(const Body& b, const Edge& e) {
  out_.q_IV = b.q_IV;
  out_.p_IV_I = b.p_IV_I;
  out_.v_IV_I = b.v_IV_I;
  out_.w_IV_V = b.w_IV_V;
  out_.a_IV_V = loc_.a_IV_V();
  out_.pose_covariance = loc_.pose_covariance_I();
  out_.p_IE_I = e.p_IE_I;
  out_.q_IE = b.q_IV * Eigen::Quaterniond(Eigen::AngleAxisd(-e.beta, Eigen::Vector3d::UnitY()));
  out_.speed_V = b.v_IV_V.x();
  out_.gnss_quality = loc_.last_quality();
  out_.localization = loc_.status();
}

}  // namespace dozer::control
