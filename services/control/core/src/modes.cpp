#include "dozer/control/modes.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::control {
namespace {
// [rad] a lift-joint step the sensor's noise and quantization can make on its own
// (simulated sensor: 1.5 mrad noise; 0.01 rad is more than 6 sigma of a difference).
constexpr double kBetaStepNoise = 0.01;

bool finite(const SensorValues& s) {
  return s.w_V.allFinite() && s.f_V.allFinite() && std::isfinite(s.beta) &&
         std::isfinite(s.beta_rate) && std::isfinite(s.dp_left) && std::isfinite(s.dp_right) &&
         std::isfinite(s.omega_left) && std::isfinite(s.omega_right) && std::isfinite(s.joystick);
}
}  // namespace

bool plausible(const SensorValues& s, const SensorValues& prev, double dt, const ModeParams& p) {
  if (!finite(s)) return false;
  if (std::abs(s.dp_left) > p.max_abs_pressure || std::abs(s.dp_right) > p.max_abs_pressure) return false;
  if (std::abs(s.omega_left) > p.max_abs_wheel_speed || std::abs(s.omega_right) > p.max_abs_wheel_speed) return false;
  if (s.beta < p.beta_min - p.beta_margin || s.beta > p.beta_max + p.beta_margin) return false;
  if (std::abs(s.beta_rate) > p.max_beta_rate) return false;
  // Rate of change between two lift-joint readings, over the time between them (the sensor
  // reports slower than the 5 ms loop), with one reading's worth of noise allowed.
  if (dt > 0.0 && s.t_beta > prev.t_beta) {
    const double dt_beta = s.t_beta - prev.t_beta;
    if (std::abs(s.beta - prev.beta) > p.max_beta_rate * dt_beta + kBetaStepNoise) return false;
  }
  if (s.w_V.cwiseAbs().maxCoeff() > p.max_abs_gyro || s.f_V.cwiseAbs().maxCoeff() > p.max_abs_accel) return false;
  if (std::abs(s.joystick) > 1.0 + 1e-9) return false;
  return true;
}

ModeLogic::ModeLogic(const ModeParams& p) : p_(p) {}

const ModeOutputs& ModeLogic::step(const ModeInputs& in, double dt) {
  const Mode before = out_.mode;
  out_.engaged_now = false;
  out_.disengaged_now = false;

  // Conditions of this cycle.
  std::uint32_t now = 0;
  const bool loc_alive = in.localization != LocStatus::kUninitialized;
  if (in.age_imu > p_.max_age_imu || in.localization == LocStatus::kFailed) now |= fault::kStaleLocalization;
  if (in.localization == LocStatus::kDeadReckoning) {
    dead_reckoning_ += dt;
  } else {
    dead_reckoning_ = 0.0;
  }
  const bool auto_mode = before == Mode::kAutoLoading || before == Mode::kAutoCarrying;
  if (auto_mode && dead_reckoning_ > p_.max_dead_reckoning) now |= fault::kStaleLocalization;
  if (in.age_can > p_.max_age_can) now |= fault::kStaleCan;
  now |= in.sensor_faults;
  // The rate-of-change check compares with the previous cycle only when both were fresh.
  const bool can_fresh = in.age_can <= p_.max_age_can;
  const bool rate_check = have_previous_ && can_fresh;
  const bool ok_values = plausible(in.sensors, rate_check ? previous_ : in.sensors, rate_check ? dt : 0.0, p_);
  if (!ok_values) now |= fault::kImplausibleInput;
  previous_ = in.sensors;
  have_previous_ = can_fresh;
  const bool path_fresh = in.age_path <= p_.max_age_path;
  out_.feedforward_allowed = path_fresh && in.path_valid && !in.path_rejected;
  std::uint32_t info = 0;
  if (!path_fresh || !in.path_valid) info |= fault::kStalePath;
  if (in.path_rejected) info |= fault::kPathRejected;
  if (in.loop_overrun) info |= fault::kLoopOverrun;
  // Obstacle rule: near, or the signal lost after it was once there (blind is not clear).
  obstacle_signal_seen_ = obstacle_signal_seen_ || std::isfinite(in.age_obstacle);
  const bool obstacle = in.obstacle_distance <= p_.obstacle_stop_distance ||
                        (obstacle_signal_seen_ && !(in.age_obstacle <= p_.obstacle_max_blind));
  if (obstacle) info |= fault::kObstacle;
  // The edge height bound (docs/control.md "The edge height bound"): when on, once the filter runs.
  const bool edge_uncertain =
      p_.edge_sigmas > 0.0 && loc_alive && !(p_.edge_sigmas * in.edge_sigma_z <= p_.max_edge_error);
  if (edge_uncertain) info |= fault::kEdgeUncertain;
  const std::uint32_t tripping = now & (fault::kStaleLocalization | fault::kStaleCan | fault::kImplausibleInput |
                                        fault::kStaleJoystick | fault::kValveFeedback);
  const bool joystick = std::abs(in.sensors.joystick) > p_.joystick_threshold;
  // The operator: live while its newest accepted command is younger than the timeout (and not
  // stamped ahead beyond the tolerance); a lost operator's engage counts as a disengage.
  const bool op_live =
      in.age_operator <= p_.operator_timeout && in.age_operator >= -p_.operator_future_tolerance;
  const bool engage = in.engage && op_live;
  const bool fresh_edge = in.engage_edges > edges_used_;
  const auto disarm = [&] { edges_used_ = in.engage_edges; };

  Mode mode = before;
  switch (before) {
    case Mode::kOff:
      disarm();  // an engage before control had its sensors is not taken later
      if (loc_alive && (now & (fault::kStaleCan | fault::kImplausibleInput | fault::kStaleJoystick)) == 0 &&
          in.age_imu <= p_.max_age_imu) {
        mode = Mode::kStandby;
      }
      break;
    case Mode::kStandby:
    case Mode::kAutoLoading:
    case Mode::kAutoCarrying:
      if (tripping != 0) {
        mode = Mode::kFault;
        latched_ = tripping;
        operator_lost_ = false;
        clear_for_ = 0.0;
        disarm();
      } else if (before != Mode::kStandby && !op_live) {
        mode = Mode::kFault;  // the operator station went silent: hold the blade
        latched_ = fault::kOperatorLost;
        operator_lost_ = true;
        clear_for_ = 0.0;
        disarm();
      } else if (before != Mode::kStandby && (joystick || !engage || obstacle || edge_uncertain)) {
        mode = Mode::kStandby;
        latched_ = joystick ? fault::kOperatorOverride
                            : (obstacle ? fault::kObstacle : (edge_uncertain ? fault::kEdgeUncertain : 0));
        disarm();
      } else if (before == Mode::kStandby) {
        if (joystick || !engage || obstacle) {
          // The operator holds the blade, is not asking, or something is ahead: no engage
          // pending; after it, only a new edge engages.
          disarm();
        } else if (fresh_edge && in.localization == LocStatus::kOk && !edge_uncertain) {
          mode = Mode::kAutoLoading;
          latched_ = 0;
          disarm();  // this edge is used
        }
      } else if (before == Mode::kAutoLoading && in.carrying) {
        mode = Mode::kAutoCarrying;
      }
      break;
    case Mode::kFault:
      disarm();
      // Quiet time counts from the operator's disengage on (and, after an operator loss, from
      // its return).
      clear_for_ = (tripping == 0 && !engage && (!operator_lost_ || op_live)) ? clear_for_ + dt : 0.0;
      if (clear_for_ >= p_.fault_clear_time) {
        mode = Mode::kStandby;
        latched_ = 0;
        operator_lost_ = false;
      }
      break;
  }
  out_.armed = in.engage_edges > edges_used_;
  last_edges_ = in.engage_edges;

  const bool was_auto = before == Mode::kAutoLoading || before == Mode::kAutoCarrying;
  const bool is_auto = mode == Mode::kAutoLoading || mode == Mode::kAutoCarrying;
  out_.engaged_now = !was_auto && is_auto;
  out_.disengaged_now = was_auto && !is_auto;
  out_.mode = mode;
  out_.auto_active = is_auto;
  out_.send_valve = mode != Mode::kOff;
  out_.fault_flags = now | info | latched_;
  return out_;
}

const ModeOutputs& ModeLogic::trip(std::uint32_t cause) {
  out_.fault_flags |= cause;
  if (!out_.auto_active) return out_;
  out_.mode = Mode::kFault;
  latched_ = cause;
  operator_lost_ = false;
  clear_for_ = 0.0;
  out_.auto_active = false;
  out_.feedforward_allowed = false;
  out_.disengaged_now = true;
  out_.engaged_now = false;
  out_.armed = false;
  edges_used_ = std::max(edges_used_, last_edges_);
  return out_;
}

}  // namespace dozer::control
