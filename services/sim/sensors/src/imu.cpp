#include "dozer/sim/sensors/imu.hpp"

#include <cmath>
#include <numbers>

namespace dozer::sim::sensors {

Imu::Imu(const ImuParams& params, Rng rng)
    : params_(params), rng_(std::move(rng)), clock_(params.rate_hz), gyro_(params.gyro), accel_(params.accel) {}

void Imu::step(const PlantState& state, std::vector<ImuSample>& out) {
  while (clock_.due(state.t)) {
    const double t = clock_.last_instant();
    // Biases walk whether or not the sensor is heard.
    const Eigen::Vector3d e_g = gyro_.sample(rng_, clock_.period());
    const Eigen::Vector3d e_a = accel_.sample(rng_, clock_.period());
    const double speed = 0.5 * (std::abs(state.ground_speed[0]) + std::abs(state.ground_speed[1]));
    const double engine = params_.engine_amplitude * std::sin(2.0 * std::numbers::pi * params_.engine_hz * t);
    Eigen::Vector3d vib_a(engine / 3.0, 0.0, engine);
    Eigen::Vector3d vib_g = Eigen::Vector3d::Zero();
    if (speed > 0.0) {
      for (int i = 0; i < 3; ++i) {
        vib_a[i] += params_.track_accel_per_speed * speed * std_normal(rng_);
        vib_g[i] += params_.track_gyro_per_speed * speed * std_normal(rng_);
      }
    }
    if (in_outage(params_.outages, t)) {
      continue;
    }
    ImuSample s;
    s.t = t;
    s.w_IV_V = state.w_IV_V + e_g + vib_g;
    s.f_V = state.f_IV_V + e_a + vib_a;
    out.push_back(s);
  }
}

}  // namespace dozer::sim::sensors
