// All simulated sensors of the machine, stepped together from the true plant state. The
// dozer-sim process encodes the outputs into CAN frames and NMEA sentences and the lidar frame
// into a PointCloud2; the in-process harness hands them to the cores directly.
//
// Determinism: each sensor draws from its own std::mt19937_64 stream, seeded from the scenario
// seed and a fixed per-sensor stream id, so the same seed gives the same samples.
#pragma once

#include <cstdint>
#include <vector>

#include "dozer/sim/machine.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/gnss.hpp"
#include "dozer/sim/sensors/imu.hpp"
#include "dozer/sim/sensors/lidar.hpp"
#include "dozer/sim/sensors/machine_sensors.hpp"
#include "dozer/sim/terrain.hpp"

namespace dozer::sim::sensors {

// The scenario's `sensors:` section (read by dozer::sim_sensors_config; docs/simulator.md).
struct SensorsConfig {
  ImuParams imu;
  LiftJointParams lift_joint;
  TrackRpmParams track_rpm;
  HstPressureParams hst_pressure;
  JoystickParams joystick;
  GnssParams gnss;
  bool lidar_enabled = true;
  LidarParams lidar;
};

// Per-sensor stream ids for make_rng (stable: changing them changes every recorded run).
enum class Stream : std::uint64_t {
  kImu = 1, kLiftJoint = 2, kTrackRpm = 3, kHstPressure = 4, kJoystick = 5, kGnss = 6, kLidar = 7
};

// What the sensors produced in one step (vectors keep their capacity between steps).
struct SensorOutputs {
  std::vector<ImuSample> imu;
  std::vector<LiftJointSample> lift_joint;
  std::vector<TrackRpmSample> track_rpm;
  std::vector<HstPressureSample> hst_pressure;
  std::vector<JoystickSample> joystick;
  std::vector<GnssSample> gnss;       // epochs delivered in this step (after the latency)
  bool lidar_ready = false;           // `lidar` holds a frame completed in this step
  LidarFrame lidar;
  void clear();
};

class SensorSuite {
 public:
  SensorSuite(const SensorsConfig& config, const MachineParams& machine, std::uint64_t seed);

  // Call once per simulation step after the plant stepped; clears `out` then fills it.
  void step(const PlantState& state, const Terrain& terrain, const OperatorInput& input, SensorOutputs& out);

  const SensorsConfig& config() const { return config_; }
  const Gnss& gnss() const { return gnss_; }
  const Lidar& lidar() const { return lidar_; }
  Lidar& lidar() { return lidar_; }  // set_objects before stepping

 private:
  SensorsConfig config_;
  Imu imu_;
  LiftJointSensor lift_joint_;
  TrackRpmSensor track_rpm_;
  HstPressureSensor hst_pressure_;
  Joystick joystick_;
  Gnss gnss_;
  Lidar lidar_;
};

}  // namespace dozer::sim::sensors
