// YAML reading for the simulator (library dozer::sim_config, uses dozer::config): scenarios
// (config/scenarios/*.yaml) and, through dozer::machine_config, the machine description
// (config/machine/*.yaml). The plant core (dozer::sim_plant) does no file I/O; this is its
// boundary. Key names equal the struct member names in scenario.hpp and
// common/machine/include/dozer/machine/machine.hpp; unknown keys are errors.
#pragma once

#include "dozer/config/config.hpp"
#include "dozer/design/load.hpp"
#include "dozer/machine/machine_config.hpp"
#include "dozer/sim/machine.hpp"
#include "dozer/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>

namespace dozer::sim {

// A YAML subtree kept as it is (the scenario's `sensors:` section, read by the sensor models'
// own config reader, dozer::sim_sensors_config).
struct RawYaml {
  YAML::Node node;
};

struct ScenarioFile {
  Scenario scenario;
  std::string machine = "config/machine/dh13k.yaml";  // machine file, relative to the repo root
  RawYaml sensors;                                     // `sensors:` untouched (null if absent)
  // `design:` the site's design surface for this scenario (docs/design.md, docs/simulator.md
  // "Design scenarios"): the keys of config/mapping.yaml `design:` (file, surface, coordinates,
  // local_origin, utm_zone, northern, geoid_separation); file empty: no design. The in-process
  // run hands it to mapping and control as a deployment's mapping.yaml does; the live run's
  // dozer-mapping gets it with --set (tests/demo/run-demo.sh). frame.origin is not read here: the
  // machine's (load_runner_inputs).
  design::DesignFileConfig design;
};

// Throw dozer::config::Error (file:line:col: key = value: expected) or std::invalid_argument
// (cross-field checks of validate()). load_machine is dozer::machine::load_machine.
// `overrides` (files merged, then key.path=value assignments such as "driver.speed=0.3") apply
// to the scenario document before it is read, the `sensors:` section included; their errors
// name the assignment (config::Overrides).
using machine::load_machine;
ScenarioFile load_scenario(const std::filesystem::path& file, const dozer::config::Overrides& overrides = {});
ScenarioFile load_scenario_string(const std::string& yaml, const std::string& name = "<string>");

// dozer::config read functions (found by ADL).
void read(const dozer::config::Node& n, ScenarioFile& s);

}  // namespace dozer::sim
