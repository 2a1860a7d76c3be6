#include "dozer/sim/sensors/machine_sensors.hpp"

#include <algorithm>

namespace dozer::sim::sensors {

OperatorInput scripted_operator(const PlantState& state, const Scenario& scenario) {
  return {0.0, state.phase == OperatorPhase::kForward &&
                   state.pass_distance >= scenario.driver.engage_distance};
}

LiftJointSensor::LiftJointSensor(const LiftJointParams& params, Rng rng)
    : params_(params), rng_(std::move(rng)), clock_(params.rate_hz), angle_(params.angle), rate_(params.rate) {}

void LiftJointSensor::step(const PlantState& state, std::vector<LiftJointSample>& out) {
  while (clock_.due(state.t)) {
    const double t = clock_.last_instant();
    const double e_angle = angle_.sample(rng_, clock_.period());
    const double e_rate = rate_.sample(rng_, clock_.period());
    if (in_outage(params_.outages, t)) {
      continue;
    }
    out.push_back({t, quantize(state.beta + e_angle, params_.angle_step),
                   quantize(state.beta_rate + e_rate, params_.rate_step)});
  }
}

TrackRpmSensor::TrackRpmSensor(const TrackRpmParams& params, Rng rng)
    : params_(params), rng_(std::move(rng)), clock_(params.rate_hz), noise_{ScalarNoise(params.noise),
                                                                            ScalarNoise(params.noise)} {}

void TrackRpmSensor::step(const PlantState& state, std::vector<TrackRpmSample>& out) {
  while (clock_.due(state.t)) {
    const double t = clock_.last_instant();
    TrackRpmSample s;
    s.t = t;
    for (std::size_t i = 0; i < 2; ++i) {
      s.rpm[i] = quantize(state.wheel_rpm[i] + noise_[i].sample(rng_, clock_.period()), params_.step);
    }
    if (!in_outage(params_.outages, t)) {
      out.push_back(s);
    }
  }
}

HstPressureSensor::HstPressureSensor(const HstPressureParams& params, Rng rng)
    : params_(params),
      rng_(std::move(rng)),
      clock_(params.rate_hz),
      noise_{ScalarNoise(params.noise), ScalarNoise(params.noise)},
      lag_{FirstOrderLag(params.lag), FirstOrderLag(params.lag)} {}

void HstPressureSensor::step(const PlantState& state, std::vector<HstPressureSample>& out) {
  while (clock_.due(state.t)) {
    const double t = clock_.last_instant();
    HstPressureSample s;
    s.t = t;
    for (std::size_t i = 0; i < 2; ++i) {
      const double lagged = lag_[i].update(state.hst_pressure[i], clock_.period());
      s.dp[i] = quantize(lagged + noise_[i].sample(rng_, clock_.period()), params_.step);
    }
    if (!in_outage(params_.outages, t)) {
      out.push_back(s);
    }
  }
}

Joystick::Joystick(const JoystickParams& params, Rng rng)
    : params_(params), rng_(std::move(rng)), clock_(params.rate_hz) {}

void Joystick::step(double t_now, const OperatorInput& input, std::vector<JoystickSample>& out) {
  while (clock_.due(t_now)) {
    const double t = clock_.last_instant();
    const double lever = input.lever + params_.sigma * std_normal(rng_);
    if (in_outage(params_.outages, t)) {
      continue;
    }
    out.push_back({t, std::clamp(quantize(lever, params_.step), -1.0, 1.0), input.engage});
  }
}

}  // namespace dozer::sim::sensors
