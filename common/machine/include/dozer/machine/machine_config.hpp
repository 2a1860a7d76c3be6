// Reading the machine description from YAML (library dozer::machine_config, uses dozer::config).
// Key names equal the member names in machine.hpp; unknown keys are errors, every key is optional
// (defaults in machine.hpp), errors name file, line, key and value.
//
// A machine file (config/machine/dh13k.yaml) is named by a scenario's `machine:` key (the plant)
// and by the `machine:` key of config/control.yaml and config/mapping.yaml (the services' model
// of the machine). Relative names are resolved by the caller (the services use
// dozer::service::find_data_file, docs/operations.md "Machine description").
//
// Override: a config section with the machine file's schema, every key optional, applied on top
// of a loaded description — the explicit way for a study to give the controller (or the mapper) a
// model that differs from the plant, e.g. a mis-calibrated linkage:
//   machine_override:            # in config/control.yaml
//     linkage: {r_PE: [2.9, -0.4]}
// Its keys, types and ranges are checked when the config file is read (errors name that file).
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>

#include "dozer/config/config.hpp"
#include "dozer/machine/machine.hpp"

namespace dozer::machine {

// A partial machine description (see above). Empty: no override.
struct Override {
  YAML::Node node;     // the section as written (null when absent)
  std::string source;  // "<file>: <section>", for messages
  bool empty() const { return !node || node.IsNull() || (node.IsMap() && node.size() == 0); }
};

// Loads a machine file and applies `override` (if any). Throws dozer::config::Error
// (file:line:col: key = value: expected) for a missing file and bad keys or values, and
// std::invalid_argument (validate(), the file name prepended) for cross-field violations.
MachineDescription load_machine(const std::filesystem::path& file, const Override& override = {});

// `m` with the override's keys replaced. Throws like load_machine.
MachineDescription with_override(MachineDescription m, const Override& override);

// The `section:` of a config file (e.g. config/control.yaml `machine_override:`) as an Override,
// checked as above; empty when the section is absent. Throws dozer::config::Error.
Override load_override(const std::filesystem::path& config_file,
                       const std::string& section = "machine_override");

// dozer::config read functions (found by ADL).
void read(const config::Node& n, Body& b);
void read(const config::Node& n, Track& t);
void read(const config::Node& n, Linkage& l);
void read(const config::Node& n, Valve& v);
void read(const config::Node& n, Hst& h);
void read(const config::Node& n, Blade& b);
void read(const config::Node& n, LidarMount& l);
void read(const config::Node& n, GnssMount& g);
void read(const config::Node& n, Mounts& m);
void read(const config::Node& n, Box& b);
void read(const config::Node& n, SelfFilter& s);
void read(const config::Node& n, MachineDescription& m);

}  // namespace dozer::machine

namespace dozer::geometry {
// `origin: {lat_deg, lon_deg, h}` [deg, deg, m].
void read(const config::Node& n, GeodeticOrigin& o);
}  // namespace dozer::geometry

namespace dozer::config::detail {
// An Override is kept as YAML; decoding checks it against the machine schema at once.
template <>
struct Codec<dozer::machine::Override> {
  static void decode(const Value& v, dozer::machine::Override& out);
  static YAML::Node encode(const dozer::machine::Override& o);
};
}  // namespace dozer::config::detail
