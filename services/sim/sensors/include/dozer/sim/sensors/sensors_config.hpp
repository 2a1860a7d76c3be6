// YAML reading of the scenario's `sensors:` section into SensorsConfig (library
// dozer::sim_sensors_config, uses dozer::config; the sensor core does no file I/O). Key names
// equal the member names in imu.hpp, machine_sensors.hpp, gnss.hpp, lidar.hpp and
// scan_pattern.hpp; every key is optional (defaults in those headers, schema in
// docs/simulator.md "Sensors"); unknown keys and out-of-range values are errors. Noise, rates,
// outages and fix episodes only: sensor mounts and the origin of I are the machine
// description's (config/machine/*.yaml `mounts:`, `origin:`).
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "dozer/sim/sensors/suite.hpp"

namespace dozer::config {
class Node;
}

namespace dozer::sim::sensors {

// Reads a `sensors:` subtree (as kept by dozer::sim::ScenarioFile::sensors). A null or absent
// node gives the defaults. `name` stands for the file in error messages. Throws
// dozer::config::Error.
SensorsConfig load_sensors(const YAML::Node& sensors, const std::string& name = "<sensors>");
SensorsConfig load_sensors_string(const std::string& yaml, const std::string& name = "<string>");

// dozer::config read functions (found by ADL).
void read(const dozer::config::Node& n, ScalarNoiseParams& p);
void read(const dozer::config::Node& n, VectorNoiseParams& p);
void read(const dozer::config::Node& n, Outage& o);
void read(const dozer::config::Node& n, ImuParams& p);
void read(const dozer::config::Node& n, LiftJointParams& p);
void read(const dozer::config::Node& n, TrackRpmParams& p);
void read(const dozer::config::Node& n, HstPressureParams& p);
void read(const dozer::config::Node& n, JoystickParams& p);
void read(const dozer::config::Node& n, FixEpisode& e);
void read(const dozer::config::Node& n, FixMarkovParams& m);
void read(const dozer::config::Node& n, GnssParams& p);
void read(const dozer::config::Node& n, ScanPatternParams& p);
void read(const dozer::config::Node& n, DustParams& p);
void read(const dozer::config::Node& n, LidarParams& p);
void read(const dozer::config::Node& n, SensorsConfig& c);

}  // namespace dozer::sim::sensors
