// The options of an acceptance run on the shipped configuration: the scenario
// config/scenarios/<scenario>.yaml, config/control.yaml and config/mapping.yaml from the source
// tree, and the run folder <build>/<folder>/<run> (empty `run`: no run folder). Test code only;
// DOZER_SOURCE_DIR and DOZER_BINARY_DIR come from the test target (dozer_add_test).
#pragma once

#include <string>

#include "dozer/closedloop/closed_loop.hpp"

namespace dozer::closedloop {

inline ClosedLoopOptions shipped_options(const std::string& scenario, const std::string& run,
                                         const std::string& folder = "acceptance") {
  ClosedLoopOptions o;
  o.scenario = std::string(DOZER_SOURCE_DIR) + "/config/scenarios/" + scenario + ".yaml";
  o.control_config = std::string(DOZER_SOURCE_DIR) + "/config/control.yaml";
  o.mapping_config = std::string(DOZER_SOURCE_DIR) + "/config/mapping.yaml";
  if (!run.empty()) o.out = std::string(DOZER_BINARY_DIR) + "/" + folder + "/" + run;
  return o;
}

}  // namespace dozer::closedloop
