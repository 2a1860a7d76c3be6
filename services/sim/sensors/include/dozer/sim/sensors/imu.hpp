// Simulated cabin IMU at V (200 Hz): a 3-axis gyro and a 3-axis accelerometer in frame V.
//   w_meas = w_IV_V + b_g + n_g + n_vib,g
//   f_meas = f_IV_V + b_a + n_a + n_vib,a,   f_IV_V = R_VI (a_IV_I - g_I)  (specific force:
//            +9.81 m/s² on z_V at rest on level ground, what an accelerometer reads)
// b: bias with a random walk, n: white noise (VectorNoise). Vibration: an engine harmonic
// (sinusoid at engine_hz, mostly vertical) plus track-induced white vibration whose standard
// deviation grows with ground speed. Samples at the 200 Hz instants carry the state of the
// step that reached them (at most one simulation step late).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/noise.hpp"

namespace dozer::sim::sensors {

struct ImuParams {
  double rate_hz = 200.0;
  VectorNoiseParams gyro{Eigen::Vector3d::Zero(), 2e-5, 1.5e-3};  // [rad/s], [rad/s/√s], [rad/s]
  VectorNoiseParams accel{Eigen::Vector3d::Zero(), 2e-4, 0.02};   // [m/s²], [m/s²/√s], [m/s²]
  double engine_amplitude = 0.3;   // [m/s²] amplitude of the engine harmonic on z_V (x_V: 1/3)
  double engine_hz = 107.5;        // [Hz] firing frequency of a 6-cylinder engine at 2150 rpm
  double track_accel_per_speed = 0.4;   // [m/s² per m/s] std of track vibration per ground speed
  double track_gyro_per_speed = 0.01;   // [rad/s per m/s]
  std::vector<Outage> outages;
};

struct ImuSample {
  double t = 0.0;                                  // [s] sample instant
  Eigen::Vector3d w_IV_V = Eigen::Vector3d::Zero();  // [rad/s] measured angular rate
  Eigen::Vector3d f_V = Eigen::Vector3d::Zero();     // [m/s²] measured specific force
};

class Imu {
 public:
  Imu(const ImuParams& params, Rng rng);
  // Appends the samples that fell due up to state.t.
  void step(const PlantState& state, std::vector<ImuSample>& out);
  const Eigen::Vector3d& gyro_bias() const { return gyro_.bias(); }
  const Eigen::Vector3d& accel_bias() const { return accel_.bias(); }

 private:
  ImuParams params_;
  Rng rng_;
  RateClock clock_;
  VectorNoise gyro_;
  VectorNoise accel_;
};

}  // namespace dozer::sim::sensors
