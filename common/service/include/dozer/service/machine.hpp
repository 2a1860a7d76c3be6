#pragma once
// The machine description of a service (dozer-control, dozer-mapping): the file named by the
// config's top-level `machine:` key, with its `machine_override:` section applied. One rule for
// both services: a relative path is found like a default config file (dozer/service/paths.hpp:
// working directory, the source tree of a build directory, /etc/dozer/<path without config/>,
// /usr/share/dozer/<path>), so `machine: config/machine/dh13k.yaml` is
// /etc/dozer/machine/dh13k.yaml when installed. Read once at start-up.

#include <string>

#include "dozer/machine/machine_config.hpp"

namespace dozer::service {

// Throws dozer::config::Error (exit code 2 in the shell): the machine file's own errors (file,
// line, key, value), or, for a violated cross-field rule, one located at `config_path` that
// names the machine file and the field.
machine::MachineDescription load_machine(const std::string& machine,
                                         const machine::Override& override,
                                         const std::string& config_path);

}  // namespace dozer::service
