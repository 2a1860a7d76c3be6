// YAML reading of the mapping core's parameters (config/mapping.yaml, section `mapping:`),
// through dozer::config: unknown keys are errors, every key optional with the defaults of
// params.hpp. Kept apart from the core so the core needs no YAML. The lidar mount and the
// self-filter boxes are not keys here: they are the machine description's (mapping::apply).
#pragma once

#include "dozer/config/config.hpp"
#include "dozer/mapping/params.hpp"

namespace dozer::mapping {

void read(const config::Node& n, PoseParams& c);
void read(const config::Node& n, GridParams& c);
void read(const config::Node& n, ForgetParams& c);
void read(const config::Node& n, RegistrationParams& c);
void read(const config::Node& n, NoiseParams& c);
void read(const config::Node& n, FilterParams& c);
void read(const config::Node& n, ObstacleParams& c);
void read(const config::Node& n, PathParams& c);
void read(const config::Node& n, MappingParams& c);

}  // namespace dozer::mapping
