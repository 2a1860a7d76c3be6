#include "dozer/sim/sensors/suite.hpp"

#include "dozer/geometry/rotation.hpp"

namespace dozer::sim::sensors {

namespace {
Rng stream(std::uint64_t seed, Stream s) { return make_rng(seed, static_cast<std::uint64_t>(s)); }
}  // namespace

void SensorOutputs::clear() {
  imu.clear();
  lift_joint.clear();
  track_rpm.clear();
  hst_pressure.clear();
  joystick.clear();
  gnss.clear();
  lidar_ready = false;
}

SensorSuite::SensorSuite(const SensorsConfig& config, const MachineParams& machine, std::uint64_t seed)
    : config_(config),
      imu_(config.imu, stream(seed, Stream::kImu)),
      lift_joint_(config.lift_joint, stream(seed, Stream::kLiftJoint)),
      track_rpm_(config.track_rpm, stream(seed, Stream::kTrackRpm)),
      hst_pressure_(config.hst_pressure, stream(seed, Stream::kHstPressure)),
      joystick_(config.joystick, stream(seed, Stream::kJoystick)),
      gnss_(config.gnss, machine, stream(seed, Stream::kGnss)),
      lidar_(config.lidar, machine, stream(seed, Stream::kLidar)) {}

void SensorSuite::step(const PlantState& state, const Terrain& terrain, const OperatorInput& input,
                       SensorOutputs& out) {
  out.clear();
  imu_.step(state, out.imu);
  lift_joint_.step(state, out.lift_joint);
  track_rpm_.step(state, out.track_rpm);
  hst_pressure_.step(state, out.hst_pressure);
  joystick_.step(state.t, input, out.joystick);
  gnss_.step(state.t, geometry::make_pose(state.p_IV_I, state.q_IV));
  while (auto g = gnss_.pop_delivered(state.t)) {
    out.gnss.push_back(*g);
  }
  if (config_.lidar_enabled) {
    out.lidar_ready = lidar_.step(state, terrain, out.lidar);
  }
}

}  // namespace dozer::sim::sensors
