// The machine's CAN sensors at 100 Hz, each measured value = quantize(truth + bias + noise):
//   lift joint:   beta [rad] and beta_rate [rad/s] (angle encoder / IMU pair on the push arm);
//   track wheels: sprocket speed left/right [rev/min] (from the plant's track speed / r_w);
//   HST pressure: Δp_m across each travel motor [Pa], through a first-order sensor lag;
//   joystick:     operator blade lever [-1, 1] and the engage button, from the scenario script.
// Each has its own noise, quantization, rate and outage windows; samples carry their instant.
#pragma once

#include <array>
#include <vector>

#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/noise.hpp"

namespace dozer::sim::sensors {

struct LiftJointParams {
  double rate_hz = 100.0;
  ScalarNoiseParams angle{0.0, 0.0, 0.0015};  // [rad] bias, [rad/√s] walk, [rad] white
  ScalarNoiseParams rate{0.0, 0.0, 0.004};    // [rad/s], [rad/s/√s], [rad/s]
  double angle_step = 3.835e-4;               // [rad] quantization (14-bit over a turn)
  double rate_step = 1e-3;                    // [rad/s]
  std::vector<Outage> outages;
};
struct LiftJointSample {
  double t = 0.0;          // [s]
  double beta = 0.0;       // [rad] lift joint angle, > 0 raises the edge
  double beta_rate = 0.0;  // [rad/s]
};

struct TrackRpmParams {
  double rate_hz = 100.0;
  ScalarNoiseParams noise{0.0, 0.0, 0.15};  // [rpm] per side
  double step = 0.125;                      // [rpm] quantization (J1939 speed resolution)
  std::vector<Outage> outages;
};
struct TrackRpmSample {
  double t = 0.0;                       // [s]
  std::array<double, 2> rpm{0.0, 0.0};  // [rev/min] left, right sprocket
};

struct HstPressureParams {
  double rate_hz = 100.0;
  double lag = 0.01;                      // [s] sensor time constant
  ScalarNoiseParams noise{0.0, 0.0, 2e4};  // [Pa] per side (0.2 bar)
  double step = 1e4;                       // [Pa] quantization (0.1 bar)
  std::vector<Outage> outages;
};
struct HstPressureSample {
  double t = 0.0;                            // [s]
  std::array<double, 2> dp{0.0, 0.0};        // [Pa] Δp_m left, right (signed)
};

// What the operator does with the controls, produced by the scenario script.
struct OperatorInput {
  double lever = 0.0;   // blade lever [-1, 1], > 0 raises
  bool engage = false;  // engage button held / latched on
};
// The scripted operator: hands off the lever, engages once the engage distance is driven.
OperatorInput scripted_operator(const PlantState& state, const Scenario& scenario);

struct JoystickParams {
  double rate_hz = 50.0;
  double sigma = 0.002;   // [-] lever potentiometer noise
  double step = 1.0 / 1000.0;  // [-] quantization of the lever
  std::vector<Outage> outages;
};
struct JoystickSample {
  double t = 0.0;       // [s]
  double lever = 0.0;   // [-1, 1]
  bool engage = false;
};

class LiftJointSensor {
 public:
  LiftJointSensor(const LiftJointParams& params, Rng rng);
  void step(const PlantState& state, std::vector<LiftJointSample>& out);

 private:
  LiftJointParams params_;
  Rng rng_;
  RateClock clock_;
  ScalarNoise angle_, rate_;
};

class TrackRpmSensor {
 public:
  TrackRpmSensor(const TrackRpmParams& params, Rng rng);
  void step(const PlantState& state, std::vector<TrackRpmSample>& out);

 private:
  TrackRpmParams params_;
  Rng rng_;
  RateClock clock_;
  std::array<ScalarNoise, 2> noise_;
};

class HstPressureSensor {
 public:
  HstPressureSensor(const HstPressureParams& params, Rng rng);
  void step(const PlantState& state, std::vector<HstPressureSample>& out);

 private:
  HstPressureParams params_;
  Rng rng_;
  RateClock clock_;
  std::array<ScalarNoise, 2> noise_;
  std::array<FirstOrderLag, 2> lag_;
};

class Joystick {
 public:
  Joystick(const JoystickParams& params, Rng rng);
  void step(double t, const OperatorInput& input, std::vector<JoystickSample>& out);

 private:
  JoystickParams params_;
  Rng rng_;
  RateClock clock_;
};

}  // namespace dozer::sim::sensors
